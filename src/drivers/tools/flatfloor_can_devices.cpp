// flatfloor-can-devices: TOM-B's device protocol for people and for tests outside the project
// (docs/can.md).
//   decode [FILE]   a candump -L log (stdin without FILE): each line, then its frame named as in
//                   config/flatfloor.dbc with its signals; the link's frames and others marked.
//   node ...        one emulated node on a CAN interface, on the wall clock, until it has handled
//                   --frames frames or --timeout passed; then its counters as JSON.
#include <CLI/CLI.hpp>

#include "flatfloor/cli.hpp"
#include "flatfloor/log/output.hpp"
#include <fmt/format.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/drivers/protocol.hpp"
#include "flatfloor/link/dissector.hpp"
#include "flatfloor/plant/nodes.hpp"

namespace {

using namespace flatfloor;

int decode(std::istream& in) {
  std::string line;
  std::uint64_t device = 0, other = 0, unreadable = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto frame = link::parse_candump_line(line);
    if (!frame) {
      ++unreadable;
      std::cout << line << "  ? unreadable\n";
      continue;
    }
    const auto text = drivers::describe(*frame);
    (text ? device : other)++;
    std::cout << line << "  " << text.value_or("-") << '\n';
  }
  std::cout << fmt::format("{{\"device_frames\": {}, \"other_frames\": {}, \"unreadable\": {}}}\n",
                           device, other, unreadable);
  return unreadable == 0 ? 0 : 1;
}

std::string counters_json(const plant::NodeCounters& c) {
  return fmt::format(
      "\"received\": {}, \"accepted\": {}, \"bad_length\": {}, \"unknown_id\": {}, "
      "\"out_of_range\": {}, \"syncs\": {}, \"sync_timeouts\": {}, \"error_frames\": {}, "
      "\"bus_off\": {}",
      c.received, c.accepted, c.bad_length, c.unknown_id, c.out_of_range, c.syncs, c.sync_timeouts,
      c.error_frames, c.bus_off);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"TOM-B's device protocol on CAN: decode captures, emulate a node"};
  app.require_subcommand(1);

  auto* dec = app.add_subcommand("decode", "decode a candump -L log");
  std::string file;
  dec->add_option("FILE", file, "candump -L log (default: stdin)");

  auto* node = app.add_subcommand("node", "run one emulated node on a CAN interface");
  std::string interface = "vcan0", kind;
  int id = 0;
  std::uint64_t frames = 100;
  double timeout_s = 20, heartbeat_ms = 100, tick_us = 100, sync_timeout_ms = 300;
  node->add_option("--interface", interface, "CAN interface")->capture_default_str();
  node->add_option("--kind", kind, "counters, dacs, resolvers, inertial or navigation")
      ->required()
      ->check(CLI::IsMember({"counters", "dacs", "resolvers", "inertial", "navigation"}));
  node->add_option("--node-id", id, "node ID (default: the protocol's for the kind)")
      ->check(CLI::Range(1, 127));
  node->add_option("--frames", frames, "stop after handling this many frames")->capture_default_str();
  node->add_option("--timeout", timeout_s, "stop after this many seconds")->capture_default_str();
  // Lower bounds: the node's clock counts whole nanoseconds, and a period that rounds to zero
  // would never elapse; 1 us and 1 ms are far below any real tick or heartbeat.
  node->add_option("--heartbeat-ms", heartbeat_ms, "heartbeat period (1 ms to 1 h)")
      ->check(CLI::Range(1.0, 3.6e6))
      ->capture_default_str();
  node->add_option("--tick-us", tick_us, "down counters' clock tick (major cycle / SCLX; 1 us to 1 h)")
      ->check(CLI::Range(1.0, 3.6e9))
      ->capture_default_str();
  node->add_option("--sync-timeout-ms", sync_timeout_ms,
                   "counters, dacs: outputs safe after this long without SYNC (1 ms to 1 h)")
      ->check(CLI::Range(1.0, 3.6e6));
  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;

  if (*dec) {
    if (file.empty() || file == "-") return flatfloor::log::finish_stdout(decode(std::cin), "flatfloor-can-devices");
    std::ifstream in(file);
    if (!in) {
      std::cerr << "flatfloor-can-devices: cannot open " << file << '\n';
      return 1;
    }
    return flatfloor::log::finish_stdout(decode(in), "flatfloor-can-devices");
  }

  try {
    can::SocketCanBus bus(interface);
    const drivers::NodeIds ids;
    const auto hb = std::chrono::nanoseconds(static_cast<std::int64_t>(heartbeat_ms * 1e6));
    const auto sync_timeout = std::chrono::nanoseconds(static_cast<std::int64_t>(sync_timeout_ms * 1e6));
    const auto pick = [&](std::uint8_t fallback) {
      return id != 0 ? static_cast<std::uint8_t>(id) : fallback;
    };
    std::unique_ptr<plant::Node> n;
    plant::DownCounterNode* counters = nullptr;
    if (kind == "counters") {
      auto c = std::make_unique<plant::DownCounterNode>(
          bus, pick(ids.counters), hb, std::chrono::nanoseconds(static_cast<std::int64_t>(tick_us * 1e3)),
          sync_timeout);
      counters = c.get();
      n = std::move(c);
    } else if (kind == "dacs") {
      n = std::make_unique<plant::DacNode>(bus, pick(ids.dacs), hb, sync_timeout);
    } else if (kind == "resolvers") {
      n = std::make_unique<plant::ResolverNode>(bus, pick(ids.resolvers), hb);
    } else if (kind == "inertial") {
      n = std::make_unique<plant::InertialNode>(bus, pick(ids.inertial), hb);
    } else {
      n = std::make_unique<plant::NavigationNode>(bus, pick(ids.navigation), hb);
    }
    n->run(frames, std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1e3)));
    std::string extra;
    if (counters != nullptr) {
      extra = ", \"remaining\": {";
      const char* sep = "";
      for (std::size_t k = 0; k < counters->remaining().size(); ++k)
        if (counters->remaining()[k] != 0) {
          extra += fmt::format("{}\"{}\": {}", sep, k + 1, counters->remaining()[k]);
          sep = ", ";
        }
      extra += "}";
    }
    std::cout << fmt::format("{{\"node\": {}, {}{}}}\n", n->id(), counters_json(n->counters()), extra);
  } catch (const std::exception& e) {
    std::cerr << "flatfloor-can-devices: " << e.what() << '\n';
    return 1;
  }
  return flatfloor::log::finish_stdout(0, "flatfloor-can-devices");
}
