#pragma once
// The five device-node emulators, each on an endpoint of its own (a node's poll consumes every
// frame on its bus), and a monitor endpoint that receives every frame on the bus, for the log and
// for counting the host's frames.

#include <array>
#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "flatfloor/can/bus.hpp"
#include "flatfloor/plant/nodes.hpp"
#include "flatfloor/plant/settings.hpp"

namespace flatfloor::plant {

class NodeSet {
 public:
  // Opens six endpoints of `bus_spec`; the nodes' heartbeat period is the major cycle and their
  // SYNC watchdog three of them, as the host's DeviceNetwork expects (docs/can.md).
  NodeSet(const std::string& bus_spec, const PlantSettings& settings,
          std::chrono::nanoseconds period);

  // Until nothing is waiting anywhere: every frame at the monitor goes to `seen`, every node
  // handles its own. True if there was anything.
  bool serve(const std::function<void(const can::Frame&)>& seen);
  // Waits at most `timeout` for a frame at the monitor or, if fd >= 0, for fd to be readable.
  void wait(int fd, std::chrono::milliseconds timeout);
  // Every node's time moves on: heartbeats, the down counters' ticks, the SYNC watchdog.
  void advance(std::chrono::nanoseconds dt);
  // `hook` runs whenever a node has a SYNC to answer, before it answers (Node::set_before_sync).
  void before_sync(const std::function<void()>& hook);

  DownCounterNode& counters() { return counters_; }
  const DownCounterNode& counters() const { return counters_; }
  DacNode& dacs() { return dacs_; }
  ResolverNode& resolvers() { return resolvers_; }
  InertialNode& inertial() { return inertial_; }
  NavigationNode& navigation() { return navigation_; }

 private:
  std::array<Node*, 5> nodes() { return {&counters_, &dacs_, &resolvers_, &inertial_, &navigation_}; }

  std::unique_ptr<can::Bus> monitor_;
  int monitor_fd_ = -1;  // -1: not a bus with a descriptor; wait() asks the bus instead
  std::unique_ptr<can::Bus> counters_bus_, dacs_bus_, resolvers_bus_, inertial_bus_, navigation_bus_;
  DownCounterNode counters_;
  DacNode dacs_;
  ResolverNode resolvers_;
  InertialNode inertial_;
  NavigationNode navigation_;
};

}  // namespace flatfloor::plant
