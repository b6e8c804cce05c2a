// flatfloor-link-emu: the TDRSS link emulator as a process between two serial devices, the
// mainframe's (ground) and TOM-B's (vehicle). It relays frames with the configured delay, rate
// limit and faults until SIGINT or SIGTERM (or --duration), then prints its counters as JSON.

#include <poll.h>

#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "flatfloor/link/config.hpp"
#include "flatfloor/link/emulator.hpp"
#include "flatfloor/link/serial_port.hpp"

namespace {

using namespace flatfloor::link;
using Clock = EmulatorClock;

volatile std::sig_atomic_t stop_requested = 0;
void request_stop(int) { stop_requested = 1; }

// One side of the relay: its device, the units it sends into the emulator, when to retry it.
struct Side {
  const char* name;
  SerialPort port;
  UnitSplitter splitter;
  Clock::time_point retry_at{};
  std::uint64_t undeliverable = 0;  // units that arrived while this side was down
  std::uint64_t unwritten = 0;      // units the device could not take at once
};

void read_into(Side& side, Channel& channel, Clock::time_point now) {
  if (!side.port.up()) return;
  std::array<std::uint8_t, 1024> buffer{};
  while (side.port.up()) {
    const std::size_t n = side.port.read(buffer);
    if (n == 0) break;
    side.splitter.feed(std::span<const std::uint8_t>(buffer.data(), n),
                       [&](std::span<const std::uint8_t> unit) { channel.push(unit, now); });
  }
  if (!side.port.up()) {
    std::cerr << "flatfloor-link-emu: " << side.name << " down: " << side.port.last_error() << '\n';
  }
}

void deliver(Channel& channel, Side& to, Clock::time_point now) {
  channel.deliver_due(now, [&](std::span<const std::uint8_t> unit) {
    std::vector<std::uint8_t> line;
    line.reserve(unit.size() + 2);
    line.push_back(0);
    line.insert(line.end(), unit.begin(), unit.end());
    line.push_back(0);
    // No waiting: a device that is full must not hold up the other direction. The rest of a
    // partly written unit is lost; the next unit's leading 0x00 ends it on the receiving side.
    if (!to.port.up()) {
      ++to.undeliverable;
    } else if (!to.port.write(line, 0)) {
      ++to.unwritten;
    }
  });
}

std::string counters_json(const ChannelCounters& c, const Side& to) {
  return fmt::format(
      R"({{"units": {}, "delivered": {}, "bytes": {}, "lost": {}, "corrupted": {}, )"
      R"("bits_flipped": {}, "duplicated": {}, "reordered": {}, "overflow": {}, )"
      R"("undeliverable": {}, "unwritten": {}}})",
      c.units, c.delivered, c.bytes, c.lost, c.corrupted, c.bits_flipped, c.duplicated,
      c.reordered, c.overflow, to.undeliverable, to.unwritten);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flatfloor-link-emu: TDRSS link emulator between two serial devices"};
  std::string config_path;
  std::string ground_device;
  std::string vehicle_device;
  std::optional<std::uint64_t> seed;
  double duration = 0.0;
  app.add_option("--config", config_path, "link configuration (config/link.toml)")
      ->check(CLI::ExistingFile);
  app.add_option("--ground", ground_device, "the mainframe's serial device")->required();
  app.add_option("--vehicle", vehicle_device, "TOM-B's serial device")->required();
  app.add_option("--seed", seed, "overrides emulator.seed");
  app.add_option("--duration", duration, "seconds to run; 0 until SIGINT or SIGTERM")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);

  try {
    LinkConfig config = config_path.empty() ? LinkConfig{} : load_link_config(config_path);
    if (seed) config.emulator.seed = *seed;
    SerialConfig ground_config = config.serial;
    ground_config.device = ground_device;
    SerialConfig vehicle_config = config.serial;
    vehicle_config.device = vehicle_device;
    Side ground{"ground", SerialPort(ground_config), {}};
    Side vehicle{"vehicle", SerialPort(vehicle_config), {}};
    // Two independent streams of draws, both fixed by the one seed.
    Channel uplink(config.emulator.uplink, config.emulator.seed);
    Channel downlink(config.emulator.downlink, config.emulator.seed ^ 0x9E3779B97F4A7C15ULL);

    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    const Clock::time_point start = Clock::now();
    const auto end = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(duration));
    while (stop_requested == 0 && (duration == 0.0 || Clock::now() < end)) {
      Clock::time_point now = Clock::now();
      for (Side* side : {&ground, &vehicle}) {
        if (!side->port.up() && now >= side->retry_at) {
          if (!side->port.reopen()) side->retry_at = now + config.reconnect_interval;
        }
      }
      read_into(ground, uplink, now);
      read_into(vehicle, downlink, now);
      now = Clock::now();
      deliver(uplink, vehicle, now);
      deliver(downlink, ground, now);

      Clock::time_point wake = now + std::chrono::milliseconds(100);
      for (const Channel* c : {&uplink, &downlink}) {
        if (c->next_due()) wake = std::min(wake, *c->next_due());
      }
      for (const Side* side : {&ground, &vehicle}) {
        if (!side->port.up()) wake = std::min(wake, side->retry_at);
      }
      if (duration != 0.0) wake = std::min(wake, end);
      std::array<pollfd, 2> fds{};
      nfds_t count = 0;
      for (const Side* side : {&ground, &vehicle}) {
        if (side->port.up()) fds[count++] = pollfd{side->port.fd(), POLLIN, 0};
      }
      const auto wait = std::chrono::ceil<std::chrono::milliseconds>(wake - Clock::now());
      poll(fds.data(), count, static_cast<int>(std::max<std::int64_t>(0, wait.count())));
    }
    std::cout << R"({"uplink": )" << counters_json(uplink.counters(), vehicle)
              << R"(, "downlink": )" << counters_json(downlink.counters(), ground)
              << "}" << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "flatfloor-link-emu: " << e.what() << '\n';
    return 2;
  }
}
