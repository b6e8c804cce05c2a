#pragma once
// The drivers' conversation tests run unchanged on two buses: the in-process loopback (label
// unit) and kernel SocketCAN on vcan0 (label vcan, in tests/rig/vcan-run). A World is the
// executive's DeviceNetwork and the five node emulators, each on its own port or socket, in
// lockstep on one simulated clock: the network's waits run the nodes, and simulated time moves on
// only while nothing is in flight.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <string>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "flatfloor/can/loopback.hpp"
#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/drivers/device_network.hpp"
#include "flatfloor/plant/nodes.hpp"

#ifndef FLATFLOOR_DRIVERS_VCAN
#define FLATFLOOR_DRIVERS_VCAN 0
#endif

namespace flatfloor::drivers::testing {

using namespace std::chrono_literals;

inline constexpr bool on_vcan = FLATFLOOR_DRIVERS_VCAN != 0;

struct WorldConfig {
  NetworkConfig network;
  std::chrono::nanoseconds period = 100ms;  // major cycle
  std::chrono::nanoseconds tick = 1ms;      // the down counters' clock
  int resolver_bits = 12;
  bool feed_samples = true;  // the sampler gets GYRBUF's six samples every cycle
};

class Buses {
 public:
  Buses() {
    if (!on_vcan) loop_ = std::make_unique<can::LoopbackBus>();
  }
  can::Bus& open() {
    if (!on_vcan) return loop_->open();
    try {
      sockets_.push_back(std::make_unique<can::SocketCanBus>("vcan0"));
    } catch (const std::system_error& e) {
      throw std::runtime_error(std::string(e.what()) +
                               "\nThis suite needs vcan0: run it in tests/rig/vcan-run.");
    }
    return *sockets_.back();
  }
  // A controller's error report, as the host's controller would deliver it.
  void inject_error(const can::Frame& f) {
    if (!on_vcan) return loop_->inject_error(f);
    if (!injector_) injector_ = &open();
    injector_->send(f);
  }

 private:
  std::unique_ptr<can::LoopbackBus> loop_;
  std::vector<std::unique_ptr<can::SocketCanBus>> sockets_;
  can::Bus* injector_ = nullptr;
};

class World {
 public:
  explicit World(const WorldConfig& c = {})
      : config(c),
        host(buses.open()),
        counters_bus(buses.open()),
        dacs_bus(buses.open()),
        resolvers_bus(buses.open()),
        inertial_bus(buses.open()),
        navigation_bus(buses.open()),
        counters(counters_bus, c.network.nodes.counters, c.network.heartbeat_period, c.tick),
        dacs(dacs_bus, c.network.nodes.dacs, c.network.heartbeat_period),
        resolvers(resolvers_bus, c.network.nodes.resolvers, c.network.heartbeat_period,
                  c.resolver_bits),
        inertial(inertial_bus, c.network.nodes.inertial, c.network.heartbeat_period),
        navigation(navigation_bus, c.network.nodes.navigation, c.network.heartbeat_period),
        net(host, c.network, [this] { return now; },
            [this](std::chrono::milliseconds t) { return wait(t); }) {}

  // Runs every node on what is waiting for it; true if any had a frame.
  bool pump() {
    bool any = false;
    for (plant::Node* n : nodes()) any = n->poll() || any;
    return any;
  }

  // The network's waiter: the nodes run, and time moves on (at most 1 ms a call) only when
  // neither they nor the host had anything.
  bool wait(std::chrono::milliseconds t) {
    const bool progress = pump();
    if (host.wait_readable(on_vcan ? 5ms : 0ms)) return true;
    if (!progress) now += std::min<std::chrono::nanoseconds>(t, 1ms);
    return false;
  }

  // Until pred() holds: the nodes and the network run, waiting on the sockets on vcan (2 s at
  // most). For checks of what the nodes did with the host's last commands.
  bool until(const std::function<bool()>& pred) {
    for (int round = 0; round < 400; ++round) {
      net.poll();
      if (pred()) return true;
      for (can::Bus* b : node_buses())
        if (b->wait_readable(on_vcan ? 5ms : 0ms)) pump();
    }
    return pred();
  }

  // Moves every clock on to the next major cycle's deadline (k * period, however long the last
  // collect waited), then SYNC and collect. True if every reading came.
  bool cycle() {
    ++k;
    const auto deadline = k * config.period;
    if (deadline > now) advance(deadline - now);
    if (config.feed_samples)
      for (std::size_t s = 0; s < onboard::gyrbuf_samples; ++s)
        inertial.add_sample({static_cast<std::int16_t>(s), static_cast<std::int16_t>(10 + s),
                             static_cast<std::int16_t>(-20 - static_cast<int>(s))});
    net.sync();
    return net.collect(20ms);
  }

  void advance(std::chrono::nanoseconds dt) {
    now += dt;
    for (plant::Node* n : nodes()) n->advance(dt);
  }

  std::vector<plant::Node*> nodes() { return {&counters, &dacs, &resolvers, &inertial, &navigation}; }
  std::vector<can::Bus*> node_buses() {
    return {&counters_bus, &dacs_bus, &resolvers_bus, &inertial_bus, &navigation_bus};
  }

  WorldConfig config;
  std::chrono::nanoseconds now{0};
  std::int64_t k = 0;
  Buses buses;
  can::Bus& host;
  can::Bus& counters_bus;
  can::Bus& dacs_bus;
  can::Bus& resolvers_bus;
  can::Bus& inertial_bus;
  can::Bus& navigation_bus;
  plant::DownCounterNode counters;
  plant::DacNode dacs;
  plant::ResolverNode resolvers;
  plant::InertialNode inertial;
  plant::NavigationNode navigation;
  DeviceNetwork net;
};

}  // namespace flatfloor::drivers::testing
