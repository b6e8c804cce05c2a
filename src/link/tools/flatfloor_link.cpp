// flatfloor-link: the link protocol's generator (encode), dissector (decode), and a minimal end
// point on a real device (send, receive) for tests with independent peers such as can-utils.

#include <poll.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "flatfloor/cli.hpp"
#include "flatfloor/log/output.hpp"

#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/link/config.hpp"
#include "flatfloor/link/dissector.hpp"
#include "flatfloor/link/isotp.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/serial_port.hpp"

namespace {

using namespace flatfloor::link;

struct Options {
  std::string config;
  std::string transport = "serial";
  std::string type;
  int seq = 0;
  std::string words;
  std::string interface;
  std::string device;
  std::string role = "mainframe";
  std::string file;
  bool hex = false;
  int count = 0;
  double timeout = 5.0;
};

LinkConfig load(const Options& o) {
  LinkConfig c = o.config.empty() ? LinkConfig{} : load_link_config(o.config);
  if (!o.interface.empty()) c.can.interface = o.interface;
  if (!o.device.empty()) c.serial.device = o.device;
  return c;
}

Role role_of(const Options& o) { return o.role == "tom-b" ? Role::tom_b : Role::mainframe; }

Frame frame_of(const Options& o) {
  return raw_frame(parse_type(o.type), static_cast<std::uint16_t>(o.seq), parse_words(o.words));
}

std::vector<std::uint8_t> frame_bytes(const Frame& frame) {
  std::array<std::uint8_t, max_frame_bytes> out{};
  return {out.begin(), out.begin() + static_cast<long>(encode_frame(frame, out))};
}

// Uplink types go on the uplink identifier, the rest (telemetry) on the downlink one; hello goes
// the way the role sends.
std::uint32_t can_id_for(const Frame& frame, const LinkConfig& c, Role role) {
  if (frame.type == MessageType::hello) {
    return role == Role::mainframe ? c.can.uplink_id : c.can.downlink_id;
  }
  return travels(Direction::uplink, frame.type) ? c.can.uplink_id : c.can.downlink_id;
}

int encode(const Options& o) {
  const LinkConfig c = load(o);
  const Frame frame = frame_of(o);
  if (o.transport == "serial") {
    std::array<std::uint8_t, max_serial_bytes> out{};
    const std::size_t n = encode_serial(frame, out);
    std::cout << hex_bytes(std::span<const std::uint8_t>(out.data(), n)) << '\n';
  } else if (o.transport == "isotp") {
    std::cout << hex_bytes(frame_bytes(frame)) << '\n';
  } else {
    const std::vector<std::uint8_t> pdu = frame_bytes(frame);
    flatfloor::can::Frame can_frame;
    can_frame.id = can_id_for(frame, c, role_of(o));
    can_frame.extended = c.can.extended;
    for (std::size_t k = 0; k < isotp_frame_count(pdu.size()); ++k) {
      std::array<std::uint8_t, 8> payload{};
      can_frame.dlc = static_cast<std::uint8_t>(isotp_frame(pdu, k, payload));
      can_frame.data = payload;
      std::cout << candump_line(can_frame, c.can.interface, 0.0) << '\n';
    }
  }
  return 0;
}

void print(const std::vector<Frame>& frames) {
  for (const Frame& f : frames) std::cout << frame_json(f) << '\n';
  std::cout.flush();
}

int decode(const Options& o) {
  const LinkConfig c = load(o);
  std::ifstream file;
  if (!o.file.empty()) {
    file.open(o.file, std::ios::binary);
    if (!file) {
      std::cerr << "flatfloor-link decode: cannot read " << o.file << '\n';
      return 1;
    }
  }
  std::istream& in = o.file.empty() ? std::cin : file;
  Dissector dissector(c.format, c.can.uplink_id, c.can.downlink_id);
  std::vector<Frame> accepted;
  if (o.transport == "serial" && !o.hex) {
    std::array<char, 4096> buffer{};
    while (in.read(buffer.data(), buffer.size()) || in.gcount() > 0) {
      dissector.feed_serial(std::span<const std::uint8_t>(
                                reinterpret_cast<const std::uint8_t*>(buffer.data()),
                                static_cast<std::size_t>(in.gcount())),
                            accepted);
      print(accepted);
      accepted.clear();
    }
  } else {
    std::string line;
    while (std::getline(in, line)) {
      if (o.transport == "can") {
        dissector.feed_candump(line, accepted);
      } else if (o.transport == "isotp") {
        dissector.feed_isotp_line(line, accepted);
      } else {
        dissector.feed_serial_hex(line, accepted);
      }
      print(accepted);
      accepted.clear();
    }
  }
  if (in.bad()) {
    std::cerr << "flatfloor-link decode: read error on " << (o.file.empty() ? "stdin" : o.file)
              << '\n';
    return 1;
  }
  std::cout << dissector.counters_json() << '\n';
  return 0;
}

using Clock = std::chrono::steady_clock;

std::chrono::milliseconds until(Clock::time_point deadline, Clock::time_point now) {
  return std::max(std::chrono::milliseconds(0),
                  std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now));
}

Clock::time_point deadline_of(const Options& o) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(o.timeout));
}

int send(const Options& o) {
  const LinkConfig c = load(o);
  const Frame frame = frame_of(o);
  const Clock::time_point deadline = deadline_of(o);
  if (o.transport == "serial") {
    SerialPort port(c.serial);
    if (!port.reopen()) {
      std::cerr << "flatfloor-link send: " << port.last_error() << '\n';
      return 1;
    }
    std::array<std::uint8_t, max_serial_bytes> out{};
    const std::size_t n = encode_serial(frame, out);
    const bool ok = port.write(std::span<const std::uint8_t>(out.data(), n),
                               static_cast<int>(until(deadline, Clock::now()).count()));
    if (!ok) std::cerr << "flatfloor-link send: " << port.last_error() << '\n';
    return ok ? 0 : 1;
  }
  flatfloor::can::SocketCanBus bus(c.can.interface);
  IsoTpChannel channel(bus, c.isotp(role_of(o)));
  channel.send(frame_bytes(frame), Clock::now());
  while (channel.sending() && Clock::now() < deadline) {
    const auto wake = std::min(deadline, channel.next_deadline().value_or(deadline));
    bus.wait_readable(until(wake, Clock::now()));
    channel.poll(Clock::now(), [](std::span<const std::uint8_t>) {});
  }
  if (channel.counters().sent != 1) {
    std::cerr << "flatfloor-link send: the frame did not go out within " << o.timeout
              << " s (ISO-TP timeouts " << channel.counters().timeouts << ", refused "
              << channel.counters().refused << ")\n";
    return 1;
  }
  return 0;
}

int receive(const Options& o) {
  const LinkConfig c = load(o);
  Dissector dissector(c.format, c.can.uplink_id, c.can.downlink_id);
  std::vector<Frame> accepted;
  std::size_t printed = 0;
  const Clock::time_point deadline = deadline_of(o);
  const auto done = [&] { return (o.count > 0 && printed >= static_cast<std::size_t>(o.count)) ||
                                 Clock::now() >= deadline; };
  const auto flush = [&] {
    print(accepted);
    printed += accepted.size();
    accepted.clear();
  };
  if (o.transport == "serial") {
    SerialPort port(c.serial);
    std::array<std::uint8_t, 512> buffer{};
    while (!done()) {
      if (!port.up() && !port.reopen()) {
        pollfd none{-1, 0, 0};
        poll(&none, 0, static_cast<int>(std::min(c.reconnect_interval,
                                                 until(deadline, Clock::now())).count()));
        continue;
      }
      if (!port.wait_readable(static_cast<int>(until(deadline, Clock::now()).count()))) continue;
      const std::size_t n = port.read(buffer);
      dissector.feed_serial(std::span<const std::uint8_t>(buffer.data(), n), accepted);
      flush();
    }
    std::cout << dissector.counters_json() << '\n';
    return 0;
  }
  flatfloor::can::SocketCanBus bus(c.can.interface);
  IsoTpChannel channel(bus, c.isotp(role_of(o)));
  while (!done()) {
    const auto wake = std::min(deadline, channel.next_deadline().value_or(deadline));
    bus.wait_readable(until(wake, Clock::now()));
    channel.poll(Clock::now(), [&](std::span<const std::uint8_t> pdu) {
      dissector.feed_pdu(pdu, accepted);
    });
    flush();
  }
  std::cout << dissector.counters_json(channel.counters()) << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flatfloor-link: the link protocol's generator and dissector (docs/protocol.md)"};
  app.require_subcommand(1);
  Options o;
  app.add_option("--config", o.config, "link configuration (config/link.toml); defaults built in")
      ->check(CLI::ExistingFile);
  const auto transports = CLI::IsMember({"serial", "can", "isotp"});

  auto* enc = app.add_subcommand("encode", "write one frame to stdout: serial as hex bytes, can as "
                                           "candump log lines, isotp as one PDU in hex");
  auto* dec = app.add_subcommand("decode", "print each accepted frame of a capture as JSON, then "
                                           "the counters");
  auto* snd = app.add_subcommand("send", "send one frame on a serial device or a CAN interface");
  auto* rcv = app.add_subcommand("receive", "print frames received on a serial device or a CAN "
                                            "interface as JSON, then the counters");
  for (auto* sub : {enc, snd}) {
    sub->add_option("--type", o.type, "hello, command, stop, abort, telemetry or a number")
        ->required();
    sub->add_option("--seq", o.seq, "sequence number")->check(CLI::Range(0, 65535));
    sub->add_option("--words", o.words, "payload words W1,W2,... (-32768..65535)");
  }
  for (auto* sub : {enc, dec, snd, rcv}) {
    sub->add_option("--transport", o.transport, "serial, can or isotp")->check(transports);
    sub->add_option("--interface", o.interface, "CAN interface (default: config can.interface)");
    sub->add_option("--role", o.role, "this end: mainframe or tom-b (chooses the CAN identifiers)")
        ->check(CLI::IsMember({"mainframe", "tom-b"}));
  }
  for (auto* sub : {snd, rcv}) {
    sub->add_option("--device", o.device, "serial device (default: config serial.device)");
    sub->add_option("--timeout", o.timeout, "seconds to wait, at most")->check(CLI::PositiveNumber);
  }
  rcv->add_option("--count", o.count, "stop after this many frames (0: at the timeout)");
  dec->add_option("file", o.file, "capture to read (default: stdin)");
  dec->add_flag("--hex", o.hex, "serial input is hex text (as encode writes it), not raw bytes");

  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;
  const int status = [&] {
    try {
      if (*enc) return encode(o);
      if (*dec) return decode(o);
      if ((*snd || *rcv) && o.transport == "isotp") {
        std::cerr << "flatfloor-link: --transport isotp is a capture format; send and receive use "
                     "can\n";
        return 2;
      }
      if (*snd) return send(o);
      return receive(o);
    } catch (const std::exception& e) {
      std::cerr << "flatfloor-link: " << e.what() << '\n';
      return 2;
    }
  }();
  // Frames and counters go to stdout: a write that failed there is a failure too.
  return flatfloor::log::finish_stdout(status, "flatfloor-link");
}
