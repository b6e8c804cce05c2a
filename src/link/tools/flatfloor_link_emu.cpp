// flatfloor-link-emu: the TDRSS link emulator as a process between two serial devices, the
// mainframe's (ground) and TOM-B's (vehicle). It relays frames with the configured delay, rate
// limit, faults and outages, and prints its counters as JSON when it stops.
//   real time (default): on the monotonic clock, until SIGINT or SIGTERM (or --duration);
//   lockstep (--lockstep, docs/simulation.md): on the ticks' time, until the leader's "end". Each
//   tick it takes in exactly the bytes its peers reported writing, pushes them at the tick's
//   time, delivers what is due and answers with the bytes it has written to each side, so that
//   a run depends on nothing but its inputs and the seed.

#include <poll.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <iostream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "flatfloor/cli.hpp"
#include "flatfloor/log/output.hpp"
#include <fmt/format.h>

#include "flatfloor/link/config.hpp"
#include "flatfloor/link/emulator.hpp"
#include "flatfloor/link/serial_port.hpp"
#include "flatfloor/sim/lockstep.hpp"

namespace {

using namespace flatfloor::link;
namespace sim = flatfloor::sim;
using Clock = EmulatorClock;

// A peer that wrote bytes it reported must get them to us well within this; longer means it died
// or the line is broken.
constexpr std::chrono::seconds lockstep_input_timeout{10};

volatile std::sig_atomic_t stop_requested = 0;
void request_stop(int) {
  stop_requested = 1;
  flatfloor::sim::request_stop();  // in lockstep a stopped plant never ticks again
}

// One side of the relay: its device, the units it sends into the emulator, when to retry it.
struct Side {
  const char* name;
  SerialPort port;
  UnitSplitter splitter;
  Clock::time_point retry_at{};
  std::uint64_t taken_in = 0;       // bytes read from this side
  std::uint64_t written = 0;        // bytes written to this side
  std::uint64_t undeliverable = 0;  // units that arrived while this side was down
  std::uint64_t unwritten = 0;      // units the device could not take whole at once
};

// Reads at most `limit` bytes (lockstep reads exactly what the peer reported, no more, so that
// bytes written early for a later cycle still enter at that cycle's time).
void read_into(Side& side, Channel& channel, Clock::time_point now,
               std::uint64_t limit = std::numeric_limits<std::uint64_t>::max()) {
  if (!side.port.up()) return;
  std::array<std::uint8_t, 1024> buffer{};
  while (side.port.up() && limit > 0) {
    const auto want = static_cast<std::size_t>(std::min<std::uint64_t>(buffer.size(), limit));
    const std::size_t n = side.port.read(std::span<std::uint8_t>(buffer.data(), want));
    if (n == 0) break;
    side.taken_in += n;
    limit -= n;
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
      return;
    }
    const std::size_t n = to.port.write_now(line);
    to.written += n;
    if (n < line.size()) ++to.unwritten;
  });
}

std::string counters_json(const ChannelCounters& c, const Side& to) {
  return fmt::format(
      R"({{"units": {}, "delivered": {}, "bytes": {}, "lost": {}, "corrupted": {}, )"
      R"("bits_flipped": {}, "duplicated": {}, "reordered": {}, "overflow": {}, )"
      R"("undeliverable": {}, "unwritten": {}, "cut": {}}})",
      c.units, c.delivered, c.bytes, c.lost, c.corrupted, c.bits_flipped, c.duplicated,
      c.reordered, c.overflow, to.undeliverable, to.unwritten, c.cut);
}

void run_real_time(Side& ground, Side& vehicle, Channel& uplink, Channel& downlink,
                   Clock::time_point start, double duration,
                   std::chrono::milliseconds reconnect_interval) {
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  const auto end = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(duration));
  while (stop_requested == 0 && (duration == 0.0 || Clock::now() < end)) {
    Clock::time_point now = Clock::now();
    for (Side* side : {&ground, &vehicle}) {
      if (!side->port.up() && now >= side->retry_at) {
        if (!side->port.reopen()) side->retry_at = now + reconnect_interval;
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
}

// Waits until `expected` bytes in all have come from the side (the peer's reported total).
void take_in(Side& side, Channel& channel, std::uint64_t expected, const std::string& key,
             std::uint64_t cycle, Clock::time_point now) {
  const auto give_up = std::chrono::steady_clock::now() + lockstep_input_timeout;
  while (side.taken_in < expected) {
    if (!side.port.up()) {
      throw std::runtime_error(fmt::format(
          "lockstep cycle {}: the {} side is down ({}) with {} of the {} bytes {} reported taken in",
          cycle, side.name, side.port.last_error(), side.taken_in, expected, key));
    }
    read_into(side, channel, now, expected - side.taken_in);
    if (side.taken_in >= expected || !side.port.up()) continue;
    flatfloor::sim::throw_if_stopped(fmt::format("waiting for cycle {}'s bytes from the {} side", cycle, side.name));
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(
        give_up - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      throw std::runtime_error(fmt::format(
          "lockstep cycle {}: only {} of the {} bytes {} reported came from the {} side in {} s",
          cycle, side.taken_in, expected, key, side.name, lockstep_input_timeout.count()));
    }
    side.port.wait_readable(static_cast<int>(std::min(left, flatfloor::sim::stop_slice).count()));
  }
}

void run_lockstep(const sim::Endpoint& endpoint, const std::string& ground_key,
                  const std::string& vehicle_key, Side& ground, Side& vehicle, Channel& uplink,
                  Channel& downlink) {
  sim::Follower follower(endpoint);
  Clock::time_point last{};
  while (true) {
    const sim::Tick tick = follower.next();
    if (tick.end) return;
    const Clock::time_point now =
        Clock::time_point{} + std::chrono::duration_cast<Clock::duration>(tick.time);
    if (now < last) {
      throw std::runtime_error(fmt::format("lockstep cycle {}: time {} ns is before the last tick's",
                                           tick.cycle, tick.time.count()));
    }
    last = now;
    // A path device that went down may be back; fd:N never is (SerialPort says why).
    for (Side* side : {&ground, &vehicle}) {
      if (!side->port.up()) side->port.reopen();
    }
    take_in(ground, uplink, sim::count_of(tick.counts, ground_key), ground_key, tick.cycle, now);
    take_in(vehicle, downlink, sim::count_of(tick.counts, vehicle_key), vehicle_key, tick.cycle,
            now);
    deliver(uplink, vehicle, now);
    deliver(downlink, ground, now);
    follower.done(tick.cycle, {{"to_vehicle", vehicle.written}, {"to_ground", ground.written}});
  }
}

// A peer's total as the leader spells it: NAME.PORT.
void check_key(const std::string& key, const char* option, const char* example) {
  const auto dot = key.find('.');
  if (dot == 0 || dot == std::string::npos || dot + 1 == key.size()) {
    throw std::invalid_argument(fmt::format(
        "{} '{}': expected a peer's total as NAME.PORT (e.g. {})", option, key, example));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flatfloor-link-emu: TDRSS link emulator between two serial devices"};
  std::string config_path;
  std::string ground_device;
  std::string vehicle_device;
  std::optional<std::uint64_t> seed;
  double duration = 0.0;
  std::string lockstep_spec;
  std::string ground_key;
  std::string vehicle_key;
  app.add_option("--config", config_path, "link configuration (config/link.toml)")
      ->check(CLI::ExistingFile);
  app.add_option("--ground", ground_device, "the mainframe's serial device: a path or fd:N")
      ->required();
  app.add_option("--vehicle", vehicle_device, "TOM-B's serial device: a path or fd:N")->required();
  app.add_option("--seed", seed, "overrides emulator.seed");
  auto* duration_option =
      app.add_option("--duration", duration, "seconds to run; 0 until SIGINT or SIGTERM")
          ->check(CLI::NonNegativeNumber);
  auto* lockstep = app.add_option("--lockstep", lockstep_spec,
                                  "NAME:IN_FD:OUT_FD: run on the plant's ticks (docs/simulation.md)");
  auto* ground_input = app.add_option("--lockstep-ground-input", ground_key,
                                      "the total of bytes the ground side writes (mainframe.link_tx)");
  auto* vehicle_input = app.add_option("--lockstep-vehicle-input", vehicle_key,
                                       "the total of bytes the vehicle side writes (onboard.link_tx)");
  lockstep->needs(ground_input)->needs(vehicle_input)->excludes(duration_option);
  ground_input->needs(lockstep);
  vehicle_input->needs(lockstep);
  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;

  try {
    std::optional<sim::Endpoint> endpoint;
    if (!lockstep_spec.empty()) {
      endpoint = sim::parse_endpoint(lockstep_spec, "--lockstep");
      check_key(ground_key, "--lockstep-ground-input", "mainframe.link_tx");
      check_key(vehicle_key, "--lockstep-vehicle-input", "onboard.link_tx");
    }
    LinkConfig config = config_path.empty() ? LinkConfig{} : load_link_config(config_path);
    if (seed) config.emulator.seed = *seed;
    SerialConfig ground_config = config.serial;
    ground_config.device = ground_device;
    SerialConfig vehicle_config = config.serial;
    vehicle_config.device = vehicle_device;
    Side ground{"ground", SerialPort(ground_config), {}};
    Side vehicle{"vehicle", SerialPort(vehicle_config), {}};
    // The emulator's time (and its outage windows) starts now, or at the simulation's zero.
    const Clock::time_point start = endpoint ? Clock::time_point{} : Clock::now();
    // Two independent streams of draws, both fixed by the one seed.
    Channel uplink(config.emulator.uplink, config.emulator.seed, start);
    Channel downlink(config.emulator.downlink, config.emulator.seed ^ 0x9E3779B97F4A7C15ULL, start);

    if (endpoint) {
      for (Side* side : {&ground, &vehicle}) {
        if (!side->port.reopen()) {
          throw std::runtime_error(fmt::format("{} side: {}", side->name, side->port.last_error()));
        }
      }
      run_lockstep(*endpoint, ground_key, vehicle_key, ground, vehicle, uplink, downlink);
    } else {
      run_real_time(ground, vehicle, uplink, downlink, start, duration, config.reconnect_interval);
    }
    std::cout << R"({"uplink": )" << counters_json(uplink.counters(), vehicle)
              << R"(, "downlink": )" << counters_json(downlink.counters(), ground)
              << "}" << std::endl;
    return flatfloor::log::finish_stdout(0, "flatfloor-link-emu");
  } catch (const std::exception& e) {
    std::cerr << "flatfloor-link-emu: " << e.what() << '\n';
    return 2;
  }
}
