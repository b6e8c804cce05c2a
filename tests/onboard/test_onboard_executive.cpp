// The major cycle against the in-process fake devices: order of thrusters and motors, safe hold
// on NaN/inf, hardware failure, not ready, the link watchdog, unknown modes, travel limits.
#include "flatfloor/onboard/executive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fakes.hpp"
#include "simple_vehicle.hpp"

namespace flatfloor::onboard {
namespace {

using testing::FakeVehicle;
using testing::Journal;
using testing::simple_vehicle;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

Command position_x(double value) {
  Command c;
  c.x = value;
  return c;
}

const Journal safe_outputs{"all_off", "dacs"};

class ExecutiveCycle : public ::testing::Test {
 protected:
  Telemetry cycle(const Command* command) {
    vehicle_.journal.clear();
    return executive_.major_cycle(command, vehicle_.devices);
  }
  Telemetry cycle(const Command& command) { return cycle(&command); }

  FakeVehicle vehicle_;
  Executive executive_{simple_vehicle()};
};

TEST_F(ExecutiveCycle, NothingMovesBeforeTheFirstCommand) {
  const auto t = cycle(nullptr);
  EXPECT_EQ(t.hold, Hold::no_command);
  EXPECT_EQ(t.flag, Flag::ok);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_EQ(t.major_cycle, 1u);
}

TEST_F(ExecutiveCycle, ThrustersAreLoadedBeforeTheMotors) {
  // 0.15 m along x from rest: 20 N s (see the THRSTR tests), 10 N s per side = 1 s of one
  // thruster = 100 counts on entry 0 (channel 1) and entry 2 (channel 3).
  const auto t = cycle(position_x(0.15));
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(vehicle_.journal, (Journal{"load", "dacs"}));
  JetBuffer expected{};
  expected[0] = 100;
  expected[2] = 100;
  EXPECT_EQ(vehicle_.counters.remaining, expected);
  EXPECT_EQ(t.thrusters_fired, 2);
  EXPECT_EQ(vehicle_.dacs.written, (DacCounts{0, 0, 0}));
}

TEST_F(ExecutiveCycle, InsideTheDeadbandNoThrusterFires) {
  vehicle_.navigation.fix.x = 0.148;
  const auto t = cycle(position_x(0.15));
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(vehicle_.journal, (Journal{"dacs"}));
  EXPECT_EQ(t.thrusters_fired, 0);
}

TEST_F(ExecutiveCycle, MotorsFollowAndZBeyondItsTravelIsClampedAndFlagged) {
  // Z asked 0.6 m, limit 0.5 m: (0.5 - 0) / 3 s * 100 counts per m/s = 16.7 -> 17.
  Command command;
  command.z = 0.6;
  const auto t = cycle(command);
  EXPECT_EQ(t.limited, z_limited);
  EXPECT_EQ(t.dac, (DacCounts{17, 0, 0}));
  EXPECT_EQ(vehicle_.dacs.written, t.dac);
}

TEST_F(ExecutiveCycle, ANanCommandNeverReachesACounterOrADac) {
  cycle(position_x(0.15));
  const auto t = cycle(position_x(nan));
  EXPECT_EQ(t.hold, Hold::non_finite);
  EXPECT_EQ(t.non_finite, 1u);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_EQ(vehicle_.counters.remaining, JetBuffer{});
  EXPECT_EQ(vehicle_.dacs.written, DacCounts{});
  // The bad command does not fall back on the good one before it.
  EXPECT_EQ(cycle(nullptr).hold, Hold::no_command);
  EXPECT_EQ(cycle(position_x(0.15)).hold, Hold::none);
}

TEST_F(ExecutiveCycle, AnInfiniteNavigationFixHoldsAndIsNotTaken) {
  vehicle_.navigation.fix.x = 0.1;
  cycle(position_x(0.15));
  vehicle_.navigation.fix.x = std::numeric_limits<double>::infinity();
  const auto t = cycle(position_x(0.15));
  EXPECT_EQ(t.hold, Hold::non_finite);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_DOUBLE_EQ(t.position[x], 0.1);
  // The next good fix is differentiated against the last good one, two cycles (2 s) back.
  vehicle_.navigation.fix.x = 0.3;
  cycle(position_x(0.15));
  EXPECT_DOUBLE_EQ(executive_.state().velocity[x], 0.1);
}

TEST_F(ExecutiveCycle, NanInertialSamplesHold) {
  auto c = simple_vehicle();
  c.rate_source = RateSource::inertial;
  Executive inertial(c);
  vehicle_.inertial.samples.count = 1;
  inertial.major_cycle(nullptr, vehicle_.devices);  // seeds the state
  vehicle_.inertial.samples.channel[1][0] = nan;
  const auto command = position_x(0.15);
  vehicle_.journal.clear();
  EXPECT_EQ(inertial.major_cycle(&command, vehicle_.devices).hold, Hold::non_finite);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
}

TEST_F(ExecutiveCycle, HardwareFailureAbortsWithEveryActuatorSafe) {
  vehicle_.dacs.status = DeviceStatus::failure;
  const auto t = cycle(position_x(0.15));
  EXPECT_EQ(t.flag, Flag::hardware_failure);
  EXPECT_EQ(t.hold, Hold::hardware_failure);
  EXPECT_TRUE(executive_.aborted());
  EXPECT_EQ(vehicle_.journal, (Journal{"load", "dacs", "all_off", "dacs"}));
  EXPECT_EQ(vehicle_.counters.remaining, JetBuffer{});
  // Aborted for good: no thruster is loaded again.
  vehicle_.dacs.status = DeviceStatus::ok;
  EXPECT_EQ(cycle(position_x(0.15)).flag, Flag::hardware_failure);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
}

TEST_F(ExecutiveCycle, AFailedSensorAbortsBeforeAnythingFires) {
  vehicle_.resolvers.status = DeviceStatus::failure;
  EXPECT_EQ(cycle(position_x(0.15)).flag, Flag::hardware_failure);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_EQ(vehicle_.counters.loads, 0);
}

TEST_F(ExecutiveCycle, NotReadyStopsTheCycleAndTheNextReadingSpansBothCycles) {
  cycle(position_x(0.15));
  vehicle_.navigation.status = DeviceStatus::not_ready;
  const auto t = cycle(position_x(0.15));
  EXPECT_EQ(t.flag, Flag::not_ready);
  EXPECT_EQ(t.hold, Hold::not_ready);
  EXPECT_EQ(t.not_ready, 1u);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  vehicle_.navigation.status = DeviceStatus::ok;
  vehicle_.navigation.fix.x = 0.2;
  EXPECT_EQ(cycle(position_x(0.15)).flag, Flag::ok);
  EXPECT_DOUBLE_EQ(executive_.state().velocity[x], 0.1);  // 0.2 m over 2 s
}

TEST_F(ExecutiveCycle, LinkWatchdogHoldsAfterKCyclesWithoutACommandAndResumes) {
  // K = 3: the last command carries two silent cycles; the third is a safe hold.
  const auto command = position_x(0.15);
  EXPECT_EQ(cycle(command).hold, Hold::none);
  EXPECT_EQ(cycle(nullptr).hold, Hold::none);
  EXPECT_EQ(vehicle_.journal, (Journal{"load", "dacs"}));
  EXPECT_EQ(cycle(nullptr).hold, Hold::none);
  EXPECT_EQ(cycle(nullptr).hold, Hold::link_watchdog);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_EQ(cycle(nullptr).hold, Hold::link_watchdog);
  // Back: control from the state measured all along, so no spurious rate.
  const auto t = cycle(command);
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_DOUBLE_EQ(executive_.state().velocity[x], 0.0);
  EXPECT_EQ(t.thrusters_fired, 2);
}

TEST_F(ExecutiveCycle, AnUnknownModeIsPositionControlAndCounted) {
  auto command = position_x(0.15);
  command.mode = static_cast<CommandMode>(3);
  const auto t = cycle(command);
  EXPECT_EQ(t.unknown_modes, 1u);
  EXPECT_EQ(t.thrusters_fired, 2);  // as in position mode
  EXPECT_EQ(cycle(nullptr).unknown_modes, 1u);  // counted once per command, not per cycle
}

TEST_F(ExecutiveCycle, AnAceFiringLoadsOnceWhileItRepeatsAndStopsTheMotors) {
  const Command fire{0.0, 0.5, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  auto t = cycle(fire);
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(vehicle_.journal, (Journal{"all_off", "dacs", "load"}));
  EXPECT_EQ(vehicle_.dacs.written, (DacCounts{0, 0, 0}));
  EXPECT_GT(t.thrusters_fired, 0);
  t = cycle(fire);  // the mainframe sends it again next cycle: the counters run on
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(vehicle_.journal, (Journal{"dacs"}));
  EXPECT_EQ(vehicle_.counters.loads, 1);
}

// An ACE run's still period is still: what the control law's last load still fires goes off.
TEST_F(ExecutiveCycle, EnteringAceFromControlTurnsTheThrustersOff) {
  cycle(position_x(0.15));
  ASSERT_NE(vehicle_.counters.remaining, JetBuffer{});
  const Command coast{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  auto t = cycle(coast);
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(vehicle_.journal, (Journal{"all_off", "dacs"}));
  EXPECT_EQ(vehicle_.counters.remaining, JetBuffer{});
  t = cycle(coast);  // staying in ACE: nothing more to stop
  EXPECT_EQ(vehicle_.journal, (Journal{"dacs"}));
}

// The inertial node is read for the record; only the inertial rates need it.
TEST_F(ExecutiveCycle, TheInertialReadingMissingHoldsOnlyWhenTheRatesComeFromIt) {
  vehicle_.inertial.samples.count = 0;  // the node's samples of this cycle did not all arrive
  auto t = cycle(position_x(0.15));
  EXPECT_EQ(t.hold, Hold::none) << "navigation rates: the inertial reading is only recorded";
  EXPECT_EQ(vehicle_.counters.loads, 1);
  vehicle_.inertial.status = DeviceStatus::failure;
  t = cycle(position_x(0.15));
  EXPECT_EQ(t.flag, Flag::hardware_failure) << "a failed node is a failure whoever needs it";
}

TEST(Executive, WithInertialRatesAMissingInertialReadingHolds) {
  auto c = simple_vehicle();
  c.rate_source = RateSource::inertial;
  Executive executive(c);
  FakeVehicle vehicle;  // the sampler answers with no samples
  const auto command = position_x(0.15);
  const auto t = executive.major_cycle(&command, vehicle.devices);
  EXPECT_EQ(t.hold, Hold::not_ready);
  EXPECT_EQ(vehicle.journal, safe_outputs);
}

// A late cycle in an ACE firing: FLAG 1 and a gap in the record, the firing runs on.
TEST_F(ExecutiveCycle, AReadingMissedInAnAceFiringLeavesItRunning) {
  const Command fire{0.0, 0.5, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  cycle(fire);
  ASSERT_EQ(vehicle_.counters.loads, 1);
  vehicle_.navigation.status = DeviceStatus::not_ready;
  auto t = cycle(fire);
  EXPECT_EQ(t.flag, Flag::not_ready);
  EXPECT_EQ(t.hold, Hold::none);
  EXPECT_EQ(t.not_ready, 1u);
  EXPECT_EQ(vehicle_.journal, Journal{}) << "nothing turned off, nothing loaded";
  EXPECT_NE(vehicle_.counters.remaining, JetBuffer{});
  const Command other{0.0, -0.5, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  cycle(other);
  EXPECT_EQ(vehicle_.counters.loads, 1) << "a new firing waits for the readings";
  vehicle_.navigation.status = DeviceStatus::ok;
  cycle(other);
  EXPECT_EQ(vehicle_.counters.loads, 2);
  // Position control is another matter: not ready holds.
  vehicle_.navigation.status = DeviceStatus::not_ready;
  t = cycle(position_x(0.15));
  EXPECT_EQ(t.hold, Hold::not_ready);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
}

// The first ACE cycle is the one that stops the control law's thrusters and motors: met by a
// reading not ready, it holds like any control cycle would.
TEST_F(ExecutiveCycle, AReadingMissedAsAceBeginsHoldsWithEverythingSafe) {
  cycle(position_x(0.15));
  ASSERT_NE(vehicle_.counters.remaining, JetBuffer{});
  vehicle_.navigation.status = DeviceStatus::not_ready;
  const Command still{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  const auto t = cycle(still);
  EXPECT_EQ(t.hold, Hold::not_ready);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_EQ(vehicle_.counters.remaining, JetBuffer{});
}

TEST(Executive, WithoutAnInertialNodeItIsNeverRead) {
  auto c = simple_vehicle();
  c.inertial_node = false;
  Executive executive(c);
  FakeVehicle vehicle;
  vehicle.inertial.status = DeviceStatus::failure;  // not read, so not noticed
  const Command fire{0.0, 0.5, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  const auto t = executive.major_cycle(&fire, vehicle.devices);
  EXPECT_EQ(t.flag, Flag::ok);
  EXPECT_EQ(vehicle.counters.loads, 1);
}

TEST_F(ExecutiveCycle, AnAceFiringItCannotFireHoldsAndIsCounted) {
  const Command both{0.5, 0.5, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  const auto t = cycle(both);
  EXPECT_EQ(t.hold, Hold::no_command);
  EXPECT_EQ(t.unknown_modes, 1u);
  EXPECT_EQ(vehicle_.counters.loads, 0);
}

TEST_F(ExecutiveCycle, GoHomeTurnsEverythingOff) {
  cycle(position_x(0.15));
  vehicle_.journal.clear();
  Executive::go_home(vehicle_.devices);
  EXPECT_EQ(vehicle_.journal, safe_outputs);
  EXPECT_EQ(vehicle_.counters.remaining, JetBuffer{});
}

TEST(Executive, ThreeDegreesOfFreedomLeaveTheMotorsAlone) {
  auto c = simple_vehicle();
  c.dof = 3;
  c.postn = {};
  Executive executive(c);
  FakeVehicle vehicle;
  vehicle.resolvers.status = DeviceStatus::failure;  // not read, so not noticed
  const auto command = position_x(0.15);
  const auto t = executive.major_cycle(&command, vehicle.devices);
  EXPECT_EQ(t.flag, Flag::ok);
  EXPECT_EQ(vehicle.journal, (Journal{"load"}));
}

TEST(Executive, RefusesAnInvalidConfig) {
  auto c = simple_vehicle();
  c.mass = -1.0;
  EXPECT_THROW(Executive{c}, ConfigError);
}

}  // namespace
}  // namespace flatfloor::onboard
