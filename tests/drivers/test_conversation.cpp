// Each driver with its node emulator, one conversation each, and every fault of docs/can.md.
// Compiled twice from this one source: test_drivers on the loopback bus (label unit) and
// test_drivers_vcan on kernel SocketCAN, vcan0 (label vcan: tests/rig/vcan-run). Expectations are
// worked out by hand from the frame layouts of docs/can.md.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "flatfloor/can/error_frame.hpp"
#include "flatfloor/onboard/executive.hpp"
#include "../onboard/simple_vehicle.hpp"
#include "world.hpp"

// Distinct ctest names for the two buses.
#if FLATFLOOR_DRIVERS_VCAN
#define Conversation VcanConversation
#define ExecutiveOnCan VcanExecutiveOnCan
#define StartUp VcanStartUp
#define FaultReport VcanFaultReport
#endif

namespace flatfloor::drivers::testing {
namespace {

using onboard::DeviceStatus;

class Conversation : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      world = std::make_unique<World>(config());
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
  }
  virtual WorldConfig config() { return {}; }
  onboard::Devices& devices() { return world->net.devices(); }
  const NetworkCounters& counters() { return world->net.counters(); }
  std::unique_ptr<World> world;
};

TEST_F(Conversation, AFullCycleCollectsEveryReadingWithoutFault) {
  ASSERT_TRUE(world->cycle());
  EXPECT_EQ(world->net.fault(), Fault::none);
  EXPECT_EQ(counters().bad_length + counters().unknown_id + counters().out_of_range, 0U);
  EXPECT_EQ(counters().stale, 0U);
  // 1 counter status + 1 DAC output + 1 resolver + 6 samples + 1 fix, and 5 boot-ups (the
  // heartbeats of the first 100 ms come with the cycle: 5 more).
  EXPECT_EQ(counters().frames, 10U + 5U + 5U);
  EXPECT_EQ(counters().heartbeats, 10U);
}

TEST_F(Conversation, DownCountersLoadOnlyNonZeroEntriesCountDownAndReadBack) {
  ASSERT_TRUE(world->cycle());
  onboard::JetBuffer jets{};
  jets[0] = 50;    // channel 1
  jets[2] = 120;   // channel 3
  jets[39] = 7;    // channel 40
  ASSERT_EQ(devices().counters.load(jets), DeviceStatus::ok);
  ASSERT_TRUE(world->until([&] { return world->counters.remaining() == jets; }));
  EXPECT_EQ(world->counters.counters().accepted, 3U) << "three records in two CTR_LOAD frames";
  EXPECT_TRUE(world->counters.thruster_on(1));
  EXPECT_FALSE(world->counters.thruster_on(2));

  world->advance(30ms);  // 30 ticks of 1 ms
  onboard::JetBuffer remaining{};
  ASSERT_EQ(devices().counters.read_back(remaining), DeviceStatus::ok);
  onboard::JetBuffer expected{};
  expected[0] = 20;
  expected[2] = 90;
  EXPECT_EQ(remaining, expected) << "channel 40 went off by itself at zero";

  // The next cycle's status: channels 1 and 3 on, and 3 records + 1 read-back accepted.
  ASSERT_TRUE(world->cycle());
  EXPECT_EQ(world->net.fault(), Fault::none);

  ASSERT_EQ(devices().counters.all_off(), DeviceStatus::ok);
  ASSERT_TRUE(world->until([&] { return world->counters.remaining() == onboard::JetBuffer{}; }));
  ASSERT_TRUE(world->cycle());
  EXPECT_EQ(world->net.fault(), Fault::none);
}

TEST_F(Conversation, DacsSetAndReadBack) {
  const onboard::DacCounts counts{100, -2047, 2047};
  ASSERT_EQ(devices().dacs.set(counts), DeviceStatus::ok);
  onboard::DacCounts echo{};
  ASSERT_EQ(devices().dacs.read_back(echo), DeviceStatus::ok);
  EXPECT_EQ(echo, counts);
  EXPECT_EQ(world->dacs.output(), counts);
  ASSERT_TRUE(world->cycle());
  EXPECT_EQ(world->net.fault(), Fault::none) << "the cyclic DAC_OUTPUT agrees";
  EXPECT_EQ(devices().dacs.set({2048, 0, 0}), DeviceStatus::failure) << "beyond 12 bits: refused";
  EXPECT_EQ(world->dacs.output(), counts);
}

TEST_F(Conversation, ResolversReportResolutionAndUnwrapAcrossTheTurn) {
  // 12 bits: 4096 steps a turn, 16 counts each on the wire.
  world->resolvers.set_position({1000, 2 * 65536 + 5, -3});
  ASSERT_TRUE(world->cycle());
  onboard::ResolverCounts counts{};
  ASSERT_EQ(devices().resolvers.read(counts), DeviceStatus::ok);
  EXPECT_EQ(counts, (onboard::ResolverCounts{992, 0, 65520})) << "first reading: the angle itself";
  // Z turns on by 30000 counts a cycle, through the wrap at 65536.
  std::int64_t z = 1000;
  for (int i = 0; i < 4; ++i) {
    z += 30000;
    world->resolvers.set_position({z, 2 * 65536 + 5, -3});
    ASSERT_TRUE(world->cycle());
    ASSERT_EQ(devices().resolvers.read(counts), DeviceStatus::ok);
  }
  EXPECT_EQ(counts[0], (121000 / 16) * 16) << "121000 counts, 12-bit steps: 120992";
  EXPECT_EQ(counts[2], 65520);
}

// Host-side arithmetic over 65,600 cycles: the loopback build runs it; on vcan it would only
// repeat the same frames for minutes of emulated time.
#if !FLATFLOOR_DRIVERS_VCAN
TEST_F(Conversation, ResolverUnwrapPastTheInt32RangeWrapsModulo2To32) {
  // 32767 counts (just under half a turn) a cycle, 65600 cycles: 2149515200 counts, past
  // 2^31 - 1 after cycle 65538. The executive's 32-bit counts are that less 2^32.
  const auto id = world->config.network.nodes.resolvers;
  std::uint8_t sync = 0;
  std::uint16_t angle = 0;
  for (int k = 0; k <= 65600; ++k) {
    world->net.sync();
    sync = next_sync_counter(sync);
    world->resolvers.send_raw(encode_resolver_angles(id, {{angle, 0, 0}, sync}));
    world->net.poll();
    angle = static_cast<std::uint16_t>(angle + 32767);
  }
  onboard::ResolverCounts counts{};
  ASSERT_EQ(devices().resolvers.read(counts), DeviceStatus::ok);
  EXPECT_EQ(counts[0], static_cast<std::int32_t>(std::int64_t{2149515200} - (std::int64_t{1} << 32)));
  EXPECT_EQ(counters().stale, 0U);
}
#endif

TEST_F(Conversation, SamplerDeliversSixSamplesPerChannelAndNoneIsNotReady) {
  ASSERT_TRUE(world->cycle());
  onboard::InertialSamples samples;
  ASSERT_EQ(devices().inertial.read(samples), DeviceStatus::ok);
  ASSERT_EQ(samples.count, 6U);
  for (std::size_t s = 0; s < 6; ++s) {
    EXPECT_EQ(samples.channel[0][s], static_cast<double>(s));
    EXPECT_EQ(samples.channel[1][s], 10.0 + static_cast<double>(s));
    EXPECT_EQ(samples.channel[2][s], -20.0 - static_cast<double>(s));
  }
  // The sampler's clock drifts against the executive's: one sample more or less is a cycle too.
  world->config.feed_samples = false;
  for (const std::size_t taken : {5U, 7U}) {
    for (std::size_t s = 0; s < taken; ++s) world->inertial.add_sample({1, 2, 3});
    ASSERT_TRUE(world->cycle());
    ASSERT_EQ(devices().inertial.read(samples), DeviceStatus::ok);
    EXPECT_EQ(samples.count, taken);
  }
  EXPECT_FALSE(world->cycle()) << "no sample at the deadline";
  EXPECT_EQ(devices().inertial.read(samples), DeviceStatus::not_ready);
  EXPECT_EQ(counters().incomplete_cycles, 1U);
  EXPECT_EQ(world->net.fault(), Fault::none) << "degraded (FLAG 1), not failed";
}

TEST_F(Conversation, NavigationReportsThePositionAndLosingTheFixIsNotReady) {
  world->navigation.set_fix(1234, -567, 89);
  ASSERT_TRUE(world->cycle());
  onboard::NavigationFix fix;
  ASSERT_EQ(devices().navigation.read(fix), DeviceStatus::ok);
  EXPECT_EQ(fix.x, 1234.0);
  EXPECT_EQ(fix.y, -567.0);
  EXPECT_EQ(fix.heading, 89.0);
  world->navigation.lose_fix();
  world->cycle();
  EXPECT_EQ(devices().navigation.read(fix), DeviceStatus::not_ready);
  EXPECT_EQ(world->net.fault(), Fault::none);
}

TEST_F(Conversation, AStoppedHeartbeatIsDetectedWithinThreePeriods) {
  ASSERT_TRUE(world->cycle());
  const auto last_heartbeat = world->now;  // every node's heartbeat fell due at this deadline
  world->resolvers.set_alive(false);
  while (world->net.fault() == Fault::none && world->now < last_heartbeat + 1s) world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::heartbeat_lost);
  EXPECT_EQ(world->net.fault_node(), world->resolvers.id());
  EXPECT_LE(world->net.fault_time() - last_heartbeat, 3 * world->config.period);
  char at[32];
  std::snprintf(at, sizeof at, "%.3f", std::chrono::duration<double>(world->net.fault_time()).count());
  EXPECT_EQ(world->net.fault_report(),
            std::string("heartbeat lost: the resolver node (0x12), at t = ") + at + " s");
  EXPECT_EQ(counters().heartbeat_losses, 1U);
  onboard::NavigationFix fix;
  EXPECT_EQ(devices().navigation.read(fix), DeviceStatus::failure);
}

TEST_F(Conversation, AnEmergencyLatchesAFailureAndOnlySafeCommandsGoOut) {
  ASSERT_TRUE(world->cycle());
  world->dacs.send_emergency(emergency_code::output_current);
  world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::emergency);
  EXPECT_EQ(world->net.fault_code(), emergency_code::output_current);
  EXPECT_EQ(world->net.fault_report().rfind("emergency: the DAC node (0x11), error code 0x2310, at t = ", 0),
            0U)
      << world->net.fault_report();
  onboard::JetBuffer jets{};
  jets[4] = 10;
  EXPECT_EQ(devices().counters.load(jets), DeviceStatus::failure);
  EXPECT_EQ(devices().dacs.set({5, 5, 5}), DeviceStatus::failure);
  EXPECT_EQ(world->dacs.output(), onboard::DacCounts{});
  EXPECT_EQ(world->counters.remaining(), onboard::JetBuffer{}) << "nothing was loaded";
}

TEST_F(Conversation, AnErrorResetEmergencyIsCountedOnly) {
  world->navigation.send_emergency(emergency_code::reset, 0);
  ASSERT_TRUE(world->cycle());
  EXPECT_EQ(world->net.fault(), Fault::none);
  EXPECT_EQ(world->net.fault_report(), "") << "nothing to report";
  EXPECT_EQ(counters().emergencies, 1U);
}

// The executive's start-up on a bus whose nodes' boot-up it did not hear: a network opened after
// them, its waits moving the nodes' clock on 1 ms at a time.
class StartUp : public Conversation {
 protected:
  DeviceNetwork late_network() {
    can::Bus& bus = world->buses.open();
    return DeviceNetwork(bus, world->config.network, [this] { return world->now; },
                         [this, &bus](std::chrono::milliseconds t) {
                           world->advance(std::min<std::chrono::nanoseconds>(t, 1ms));
                           if (world->now >= revive_at) world->dacs.set_alive(true);
                           world->pump();
                           return bus.wait_readable(on_vcan ? 5ms : 0ms);
                         });
  }
  std::chrono::nanoseconds revive_at = std::chrono::hours(1);
};

TEST_F(StartUp, TheNetworkWaitsForEveryNodesHeartbeatWithTheWatchdogHeldOff) {
  // The executive before a restart left a firing (1 s of the counters' 1 ms ticks) and a DAC
  // output on; then the DAC node goes quiet for a while.
  onboard::JetBuffer jets{};
  jets[0] = 1000;
  ASSERT_EQ(devices().counters.load(jets), DeviceStatus::ok);
  ASSERT_EQ(devices().dacs.set({300, 0, 0}), DeviceStatus::ok);
  ASSERT_TRUE(world->until([&] {
    return world->dacs.output() == onboard::DacCounts{300, 0, 0} && world->counters.remaining()[0] > 0;
  }));
  world->dacs.set_alive(false);
  revive_at = world->now + 500ms;  // five heartbeat periods: the watchdog would latch at 250 ms
  const auto start = world->now;
  auto net = late_network();
  EXPECT_EQ(net.wait_for_nodes(2000ms), std::vector<std::uint8_t>{});
  EXPECT_GE(world->now - start, 500ms);
  EXPECT_LE(world->now - start, 600ms + 2 * world->config.network.heartbeat_period) << "the next beat ends it";
  net.poll();
  EXPECT_EQ(net.fault(), Fault::none) << net.fault_report();
  // Each actuator node was made safe as it came: the counters long before their firing's end.
  EXPECT_EQ(world->counters.remaining(), onboard::JetBuffer{});
  ASSERT_TRUE(world->until([&] { return world->dacs.output() == onboard::DacCounts{}; }));
}

TEST_F(StartUp, ANodeThatNeverBeatsIsNamedAtTheTimeout) {
  world->dacs.set_alive(false);
  auto net = late_network();
  EXPECT_EQ(net.wait_for_nodes(300ms), std::vector<std::uint8_t>{world->dacs.id()});
  EXPECT_GE(world->now, 300ms);
  EXPECT_EQ(net.fault(), Fault::none) << "the caller decides what a silent node means";
  EXPECT_EQ(net.node_name(world->dacs.id()), "the DAC node (0x11)");
}

// What the operator reads when TOM-B stops on a hardware failure: every node by its name.
TEST(FaultReport, NamesEveryNodeAndTheBus) {
  const std::string names[] = {"the down-counter node (0x10)", "the DAC node (0x11)",
                               "the resolver node (0x12)", "the gyro/accelerometer node (0x13)",
                               "the navigation node (0x14)"};
  for (std::size_t k = 0; k < std::size(names); ++k) {
    const auto& name = names[k];
    World world;
    ASSERT_TRUE(world.cycle());
    world.nodes()[k]->send_emergency(emergency_code::output_current);
    world.cycle();
    EXPECT_EQ(world.net.fault_report().rfind("emergency: " + name + ", error code 0x2310, at t = ", 0), 0U)
        << world.net.fault_report();
  }
}

TEST_F(Conversation, ReadBackDisagreeingWithTheWriteIsAFailure) {
  world->dacs.set_stuck({1, 1, 1});
  ASSERT_EQ(devices().dacs.set({300, 0, 0}), DeviceStatus::ok);
  onboard::DacCounts echo{};
  EXPECT_EQ(devices().dacs.read_back(echo), DeviceStatus::failure) << "the echo says 1, 1, 1";
  EXPECT_EQ(world->net.fault(), Fault::read_back_mismatch);
  EXPECT_EQ(world->net.fault_node(), world->dacs.id());
}

TEST_F(Conversation, AnOutputStuckAtItsLastValueIsCaughtByTheCyclicReadBack) {
  world->dacs.set_stuck({0, 0, 0});  // its echo looks like the write before: the SYNC's answer decides
  ASSERT_EQ(devices().dacs.set({300, 0, 0}), DeviceStatus::ok);
  world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::read_back_mismatch);
  EXPECT_EQ(counters().read_back_mismatches, 1U);
}

TEST_F(Conversation, ALoadTheCountersNeverAcceptedIsAFailureAtTheNextCycle) {
  ASSERT_TRUE(world->cycle());
  world->counters.set_deaf(true);
  onboard::JetBuffer jets{};
  jets[0] = 5;
  ASSERT_EQ(devices().counters.load(jets), DeviceStatus::ok);
  world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::read_back_mismatch);
  EXPECT_EQ(world->net.fault_node(), world->counters.id());
}

can::Frame error_frame(std::uint32_t classes, std::uint8_t controller_bits = 0) {
  can::Frame f;
  f.error = true;
  f.id = classes;
  f.dlc = 8;
  f.data[1] = controller_bits;
  return f;
}

TEST_F(Conversation, ErrorPassiveIsDegradedAndBusOffIsAFailureWithSafeRestart) {
  ASSERT_TRUE(world->cycle());
  world->buses.inject_error(error_frame(can::error_class::controller, 0x30));  // rx+tx passive
  ASSERT_TRUE(world->until([&] { return counters().error_passive == 1; }));
  EXPECT_EQ(world->net.fault(), Fault::none) << "error-passive: counted, the cycle goes on";
  ASSERT_TRUE(world->cycle());

  ASSERT_EQ(devices().dacs.set({40, 40, 40}), DeviceStatus::ok);
  world->buses.inject_error(error_frame(can::error_class::bus_off));
  ASSERT_TRUE(world->until([&] { return world->net.fault() == Fault::bus_off; }));
  EXPECT_EQ(world->net.fault_report().rfind("bus-off: the bus, at t = ", 0), 0U) << world->net.fault_report();
  EXPECT_EQ(world->net.bus_state(), can::BusState::bus_off);
  onboard::NavigationFix fix;
  EXPECT_EQ(devices().navigation.read(fix), DeviceStatus::failure);

  // The controller comes back: the network sends all-off and zero DACs, and stays failed.
  world->buses.inject_error(error_frame(can::error_class::restarted));
  ASSERT_TRUE(world->until([&] { return world->dacs.output() == onboard::DacCounts{}; }));
  EXPECT_EQ(counters().restarts, 1U);
  EXPECT_EQ(world->net.fault(), Fault::bus_off);
}

TEST_F(Conversation, BadFramesFromNodesAreCountedNeverActedOn) {
  world->navigation.set_fix(1, 2, 3);
  ASSERT_TRUE(world->cycle());
  const auto nav = world->config.network.nodes.navigation;
  const auto dac = world->config.network.nodes.dacs;
  auto short_fix = encode_nav_fix(nav, {9, 9, 9, 1});
  short_fix.dlc = 6;
  world->navigation.send_raw(short_fix);                                   // wrong length
  auto tpdo3 = encode_nav_fix(nav, {9, 9, 9, 1});
  tpdo3.id = cob_id(0x380, nav);
  world->navigation.send_raw(tpdo3);                                       // unknown ID in its range
  auto big = encode_dac_output(dac, {{0, 0, 0}, 0});
  big.data[0] = 0xB8;  // 3000
  big.data[1] = 0x0B;
  world->dacs.send_raw(big);                                               // out of range
  ASSERT_TRUE(world->until([&] { return counters().out_of_range == 1; }));
  EXPECT_EQ(counters().bad_length, 1U);
  EXPECT_EQ(counters().unknown_id, 1U);
  EXPECT_EQ(world->net.fault(), Fault::none) << "the bad DAC_OUTPUT was not taken as a read-back";
  onboard::NavigationFix fix;
  ASSERT_EQ(devices().navigation.read(fix), DeviceStatus::ok);
  EXPECT_EQ(fix.x, 1.0);
}

TEST_F(Conversation, BadCommandsAreCountedByTheNodesNeverActedOn) {
  const auto ctr = world->config.network.nodes.counters;
  const auto dac = world->config.network.nodes.dacs;
  auto send = [&](const can::Frame& f) { ASSERT_EQ(world->host.send(f), can::SendStatus::sent); };
  auto load = encode_counter_load(ctr, {{LoadRecord{41, 10}}, 1});  // channel 41
  send(load);
  auto zero = encode_counter_load(ctr, {{LoadRecord{1, 0}}, 1});    // count 0
  send(zero);
  auto shorter = encode_counter_load(ctr, {{LoadRecord{1, 10}}, 1});
  shorter.dlc = 2;
  send(shorter);                                                    // wrong length
  auto dacs = encode_dac_set(dac, {0, 0, 0});
  dacs.data[2] = 0x00;
  dacs.data[3] = 0xF8;  // -2048
  send(dacs);
  send(encode_control(0x400, ctr, Control::all_off));               // unknown ID (RPDO3)
  ASSERT_TRUE(world->until([&] { return world->dacs.counters().out_of_range == 1 &&
                                        world->counters.counters().unknown_id == 1; }));
  EXPECT_EQ(world->counters.counters().out_of_range, 2U);
  EXPECT_EQ(world->counters.counters().bad_length, 1U);
  EXPECT_EQ(world->counters.counters().accepted, 0U);
  EXPECT_EQ(world->counters.remaining(), onboard::JetBuffer{});
  EXPECT_EQ(world->dacs.output(), onboard::DacCounts{});
}

TEST_F(Conversation, ActuatorNodesGoSafeWhenTheSyncStops) {
  ASSERT_TRUE(world->cycle());
  onboard::JetBuffer jets{};
  jets[0] = 60000;
  ASSERT_EQ(devices().counters.load(jets), DeviceStatus::ok);
  ASSERT_EQ(devices().dacs.set({7, 7, 7}), DeviceStatus::ok);
  ASSERT_TRUE(world->until([&] { return world->dacs.output()[0] == 7 && world->counters.thruster_on(1); }));
  world->advance(301ms);  // no SYNC for more than 3 major cycles
  EXPECT_EQ(world->dacs.output(), onboard::DacCounts{});
  EXPECT_FALSE(world->counters.thruster_on(1));
  EXPECT_EQ(world->counters.counters().sync_timeouts, 1U);
}

TEST_F(Conversation, AChannelOnThatWasNeverLoadedIsAReadBackMismatchAtTheNextCycle) {
  ASSERT_TRUE(world->cycle());
  onboard::JetBuffer jets{};
  jets[0] = 50;  // channel 1 loaded
  ASSERT_EQ(devices().counters.load(jets), DeviceStatus::ok);
  world->advance(60ms);  // channel 1 finished counting: loaded and off is no fault
  ASSERT_TRUE(world->cycle());
  ASSERT_EQ(world->net.fault(), Fault::none);
  world->counters.switch_on_uncommanded(7, 500);
  world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::read_back_mismatch) << "ON_MASK bit 6, channel 7";
  EXPECT_EQ(world->net.fault_node(), world->counters.id());
  EXPECT_EQ(counters().read_back_mismatches, 1U);
}

TEST_F(Conversation, AChannelStillCountingAfterAllOffFailsTheReadBack) {
  ASSERT_TRUE(world->cycle());
  onboard::JetBuffer jets{};
  jets[1] = 400;
  ASSERT_EQ(devices().counters.load(jets), DeviceStatus::ok);
  ASSERT_EQ(devices().counters.all_off(), DeviceStatus::ok);
  ASSERT_TRUE(world->until([&] { return world->counters.counters().accepted == 2; }));
  world->counters.switch_on_uncommanded(2, 300);  // the all-off did not take on channel 2
  onboard::JetBuffer remaining{};
  EXPECT_EQ(devices().counters.read_back(remaining), DeviceStatus::failure);
  EXPECT_EQ(world->net.fault(), Fault::read_back_mismatch);
}

TEST_F(Conversation, HeartbeatsOffsetFromTheCycleAreLostThreeCollectsAfterTheLastTaken) {
  // Every node's heartbeat falls 0.6 of a period after each SYNC, not at it.
  const auto period = world->config.period;
  for (plant::Node* n : world->nodes()) n->advance(period * 4 / 10);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(world->cycle());
  ASSERT_EQ(world->net.fault(), Fault::none) << "one heartbeat a cycle, none lost";
  // The collect of cycle 10 (it starts at 10 periods) took the heartbeat sent at 9.6 periods.
  const auto taken = world->k * period;
  const auto sent = taken - period * 4 / 10;
  world->resolvers.set_alive(false);
  for (int i = 0; i < 2; ++i) {
    world->cycle();
    ASSERT_EQ(world->net.fault(), Fault::none) << "2 periods since the last heartbeat taken";
  }
  world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::heartbeat_lost);
  EXPECT_EQ(world->net.fault_node(), world->resolvers.id());
  EXPECT_EQ(world->net.fault_time(), taken + 3 * period) << "at the third collect's start";
  EXPECT_EQ(world->net.fault_time() - sent, 3 * period + period * 4 / 10);
}

TEST_F(Conversation, AnErrorFrameWithoutControllerClassLeavesTheBusState) {
  ASSERT_TRUE(world->cycle());
  world->buses.inject_error(error_frame(can::error_class::controller, 0x30));  // passive
  ASSERT_TRUE(world->until([&] { return counters().error_passive == 1; }));
  ASSERT_EQ(world->net.bus_state(), can::BusState::passive);
  world->buses.inject_error(error_frame(can::error_class::protocol));
  ASSERT_TRUE(world->until([&] { return counters().error_frames == 2; }));
  EXPECT_EQ(world->net.bus_state(), can::BusState::passive) << "a protocol error says nothing of it";
  world->buses.inject_error(error_frame(can::error_class::controller, 0x00));
  ASSERT_TRUE(world->until([&] { return counters().error_frames == 3; }));
  EXPECT_EQ(world->net.bus_state(), can::BusState::active) << "the controller's own word";
}

TEST_F(Conversation, NodeIdsOutsideOneTo127OrSharedAreRefused) {
  auto& bus = world->buses.open();
  NetworkConfig c;
  c.nodes.dacs = 0;
  EXPECT_THROW(DeviceNetwork(bus, c, [] { return std::chrono::nanoseconds{}; }), std::invalid_argument);
  c.nodes.dacs = 128;
  EXPECT_THROW(DeviceNetwork(bus, c, [] { return std::chrono::nanoseconds{}; }), std::invalid_argument);
  c.nodes.dacs = c.nodes.navigation;
  try {
    DeviceNetwork n(bus, c, [] { return std::chrono::nanoseconds{}; });
    ADD_FAILURE() << "a shared node ID was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("both dacs and navigation"), std::string::npos) << e.what();
  }
}

TEST_F(Conversation, NodeEmulatorsRefuseAZeroPeriodOrTick) {
  auto& bus = world->buses.open();
  try {
    plant::DownCounterNode n(bus, 0x20, 100ms, std::chrono::nanoseconds{0});
    ADD_FAILURE() << "a zero tick was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tick"), std::string::npos) << e.what();
  }
  try {
    plant::NavigationNode n(bus, 0x21, std::chrono::nanoseconds{0});
    ADD_FAILURE() << "a zero heartbeat period was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("heartbeat_period"), std::string::npos) << e.what();
  }
  EXPECT_THROW(plant::DacNode(bus, 0x22, -1ms), std::invalid_argument);
}

// The executive on the CAN drivers (simple_vehicle: a 1 s major cycle, 100 counts a second).
class ExecutiveOnCan : public Conversation {
 protected:
  WorldConfig config() override {
    WorldConfig c;
    c.period = 1s;
    c.tick = 10ms;
    c.network.heartbeat_period = 1s;
    return c;
  }
  onboard::Executive executive{onboard::testing::simple_vehicle()};
};

TEST_F(ExecutiveOnCan, AThrusterCommandReachesTheDownCounters) {
  Command c;
  c.x = 0.15;  // 100 counts on channels 1 and 3 (tests/onboard/test_onboard_executive.cpp)
  ASSERT_TRUE(world->cycle());
  auto t = executive.major_cycle(&c, devices());
  ASSERT_EQ(t.flag, onboard::Flag::ok);
  ASSERT_EQ(t.thrusters_fired, 2);
  ASSERT_TRUE(world->until([&] { return world->counters.thruster_on(1); }));
  EXPECT_EQ(world->counters.remaining()[0], 100);
  EXPECT_EQ(world->counters.remaining()[2], 100);
  ASSERT_TRUE(world->cycle());
  EXPECT_EQ(world->net.fault(), Fault::none);
}

TEST_F(ExecutiveOnCan, AnEmergencyLeadsToFlagMinusOneWithinOneMajorCycle) {
  Command c;
  c.x = 0.15;
  c.z = 0.1;
  ASSERT_TRUE(world->cycle());
  ASSERT_EQ(executive.major_cycle(&c, devices()).flag, onboard::Flag::ok);
  ASSERT_TRUE(world->until([&] { return world->counters.thruster_on(1); }));
  ASSERT_NE(world->dacs.output(), onboard::DacCounts{});

  world->counters.send_emergency(emergency_code::output_current);
  world->cycle();
  const auto t = executive.major_cycle(&c, devices());
  EXPECT_EQ(t.flag, onboard::Flag::hardware_failure);
  EXPECT_TRUE(executive.aborted());
  ASSERT_TRUE(world->until([&] {
    return world->counters.remaining() == onboard::JetBuffer{} &&
           world->dacs.output() == onboard::DacCounts{};
  })) << "every actuator safe";
}

TEST_F(ExecutiveOnCan, AThrusterTheNodeReportsOnUncommandedAbortsWithinOneMajorCycle) {
  Command c;
  c.x = 0.15;  // channels 1 and 3
  c.z = 0.1;
  ASSERT_TRUE(world->cycle());
  ASSERT_EQ(executive.major_cycle(&c, devices()).flag, onboard::Flag::ok);
  ASSERT_TRUE(world->until([&] { return world->counters.thruster_on(1); }));

  world->counters.switch_on_uncommanded(12, 1000);
  world->cycle();
  EXPECT_EQ(world->net.fault(), Fault::read_back_mismatch);
  const auto t = executive.major_cycle(&c, devices());
  EXPECT_EQ(t.flag, onboard::Flag::hardware_failure);
  EXPECT_TRUE(executive.aborted());
  ASSERT_TRUE(world->until([&] {
    return world->counters.remaining() == onboard::JetBuffer{} &&
           world->dacs.output() == onboard::DacCounts{};
  })) << "every actuator safe, the uncommanded channel too";
}

}  // namespace
}  // namespace flatfloor::drivers::testing
