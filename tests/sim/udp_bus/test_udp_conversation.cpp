// The executive's DeviceNetwork and the five node emulators, each on its own UdpMulticastBus
// endpoint: a short conversation over real sockets (SYNC and every cyclic answer, a DAC write
// and its read-back, a counter load that counts down). tests/drivers runs the full set on the
// in-process loopback and on vcan; this shows the same protocol needs nothing more of a bus.
// One thread, as in tests/drivers/world.hpp: the network's waits run the nodes, and the shared
// simulated clock moves on only while nothing is in flight.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "endpoints.hpp"
#include "flatfloor/can/udp_bus.hpp"
#include "flatfloor/drivers/device_network.hpp"
#include "flatfloor/plant/nodes.hpp"

namespace flatfloor::drivers {
namespace {

using namespace std::chrono_literals;

struct UdpWorld {
  static constexpr auto period = 100ms;

  can::testing::Address address = can::testing::fresh_address();
  NetworkConfig config;
  std::vector<std::unique_ptr<can::UdpMulticastBus>> buses;
  std::chrono::nanoseconds now{0};
  int k = 0;

  can::Bus& open() {
    buses.push_back(std::make_unique<can::UdpMulticastBus>(address.group, address.port));
    return *buses.back();
  }

  can::Bus& host = open();
  plant::DownCounterNode counters{open(), config.nodes.counters, config.heartbeat_period, 1ms};
  plant::DacNode dacs{open(), config.nodes.dacs, config.heartbeat_period};
  plant::ResolverNode resolvers{open(), config.nodes.resolvers, config.heartbeat_period};
  plant::InertialNode inertial{open(), config.nodes.inertial, config.heartbeat_period};
  plant::NavigationNode navigation{open(), config.nodes.navigation, config.heartbeat_period};
  DeviceNetwork net{host, config, [this] { return now; },
                    [this](std::chrono::milliseconds t) { return wait(t); }};

  std::vector<plant::Node*> nodes() { return {&counters, &dacs, &resolvers, &inertial, &navigation}; }

  bool pump() {
    bool any = false;
    for (plant::Node* n : nodes()) any = n->poll() || any;
    return any;
  }

  // A frame on loopback is in the receiver's queue when sendto returns, so a 5 ms wait that
  // finds nothing means nothing is in flight.
  bool wait(std::chrono::milliseconds t) {
    const bool progress = pump();
    if (host.wait_readable(5ms)) return true;
    if (!progress) now += std::min<std::chrono::nanoseconds>(t, 1ms);
    return false;
  }

  void advance(std::chrono::nanoseconds dt) {
    now += dt;
    for (plant::Node* n : nodes()) n->advance(dt);
  }

  bool cycle() {
    ++k;
    const auto deadline = k * std::chrono::nanoseconds(period);
    if (deadline > now) advance(deadline - now);
    for (std::int16_t s = 0; s < static_cast<std::int16_t>(onboard::gyrbuf_samples); ++s) {
      inertial.add_sample({s, static_cast<std::int16_t>(10 + s), static_cast<std::int16_t>(-s)});
    }
    net.sync();
    return net.collect(20ms);
  }
};

TEST(UdpConversation, CyclesWritesAndReadBacksOverRealSockets) {
  UdpWorld world;
  world.navigation.set_fix(1234, -567, 89);
  world.resolvers.set_position({1000, 0, 0});
  ASSERT_TRUE(world.cycle()) << "every node answered the SYNC";
  EXPECT_EQ(world.net.fault(), Fault::none);
  onboard::NavigationFix fix;
  ASSERT_EQ(world.net.devices().navigation.read(fix), onboard::DeviceStatus::ok);
  EXPECT_EQ(fix.x, 1234.0);
  onboard::InertialSamples samples;
  ASSERT_EQ(world.net.devices().inertial.read(samples), onboard::DeviceStatus::ok);
  EXPECT_EQ(samples.count, onboard::gyrbuf_samples);

  const onboard::DacCounts counts{100, -2047, 2047};
  ASSERT_EQ(world.net.devices().dacs.set(counts), onboard::DeviceStatus::ok);
  onboard::DacCounts echo{};
  ASSERT_EQ(world.net.devices().dacs.read_back(echo), onboard::DeviceStatus::ok);
  EXPECT_EQ(echo, counts);
  EXPECT_EQ(world.dacs.output(), counts);

  onboard::JetBuffer jets{};
  jets[0] = 50;
  jets[39] = 7;
  ASSERT_EQ(world.net.devices().counters.load(jets), onboard::DeviceStatus::ok);
  // The network's waits run the nodes, so the load reaches the counters while it waits.
  ASSERT_TRUE(world.net.wait_for([&] { return world.counters.remaining() == jets; }, 20ms));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(world.cycle()) << "cycle " << i + 2;
  EXPECT_EQ(world.net.fault(), Fault::none) << "the cyclic read-backs agree";
  EXPECT_FALSE(world.counters.thruster_on(40)) << "7 ms of ticks ran out long ago";
  EXPECT_EQ(world.net.counters().bad_length + world.net.counters().unknown_id, 0U);
  for (const auto& bus : world.buses) {
    EXPECT_EQ(bus->malformed(), 0U);
    EXPECT_EQ(bus->counters().rx_dropped, 0U);
  }
}

}  // namespace
}  // namespace flatfloor::drivers
