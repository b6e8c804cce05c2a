// MOTORS: DAC counts for Z, pitch and roll, worked out by hand. The simple vehicle has T = 1 s,
// DACCAL 100 counts per m/s (Z) and 200 per rad/s (pitch, roll).
#include "flatfloor/onboard/motors.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "simple_vehicle.hpp"

namespace flatfloor::onboard {
namespace {

using testing::simple_vehicle;

CommandValues position_command(double z_value, double pitch_value, double roll_value) {
  CommandValues cmd;
  cmd.value[z] = z_value;
  cmd.value[pitch] = pitch_value;
  cmd.value[roll] = roll_value;
  return cmd;
}

TEST(MotorCounts, PositionModeClosesTheErrorInThreeCycles) {
  // Z 0.3 m off: 0.1 m/s -> 10 counts; pitch 0.06 rad: 0.02 rad/s -> 4 counts; roll -0.03 rad:
  // -0.01 rad/s -> -2 counts.
  const auto c = simple_vehicle();
  const auto counts = motor_counts(VehicleState{}, position_command(0.3, 0.06, -0.03), c);
  ASSERT_TRUE(counts);
  EXPECT_EQ(*counts, (DacCounts{10, 4, -2}));
}

TEST(MotorCounts, RateModeTakesTheCommandedRate) {
  const auto c = simple_vehicle();
  auto cmd = position_command(0.02, -0.05, 0.0);
  cmd.mode = CommandMode::rate;
  EXPECT_EQ(*motor_counts(VehicleState{}, cmd, c), (DacCounts{2, -10, 0}));
}

TEST(MotorCounts, RateModeKeepsAMotorThatRunsAtTheCommandedRate) {
  // Z already at its commanded 0.02 m/s (inside epsl_rate): the DAC keeps the rate (the listing's
  // Q = XCMD, line 7774), it does not stop the motor for a cycle.
  const auto c = simple_vehicle();
  auto cmd = position_command(0.02, -0.05, 0.0);
  cmd.mode = CommandMode::rate;
  VehicleState s;
  s.velocity[z] = 0.02;
  EXPECT_EQ(*motor_counts(s, cmd, c), (DacCounts{2, -10, 0}));
}

TEST(MotorCounts, CountsAreClampedToTwelveBitBipolar) {
  auto c = simple_vehicle();
  c.daccal = {1e5, 1e5, 1e5};
  const auto counts = motor_counts(VehicleState{}, position_command(0.3, -0.3, 0.0), c);
  EXPECT_EQ(*counts, (DacCounts{2047, -2047, 0}));
}

TEST(MotorCounts, NoSuddenReversalAMotorStillTurningIsStoppedFirst) {
  // Z moves down at 0.01 m/s (>= 0.005, the stopped threshold) but the command asks for up:
  // this cycle the DAC holds zero rate; pitch turns down at 0.001 rad/s, counted as stopped.
  const auto c = simple_vehicle();
  VehicleState s;
  s.velocity[z] = -0.01;
  s.velocity[pitch] = -0.001;
  const auto counts = motor_counts(s, position_command(0.3, 0.06, 0.0), c);
  EXPECT_EQ(*counts, (DacCounts{0, 4, 0}));
  // Once it has stopped, it goes.
  s.velocity[z] = 0.0;
  EXPECT_EQ((*motor_counts(s, position_command(0.3, 0.06, 0.0), c))[0], 10);
}

TEST(MotorCounts, WithNoStoppedThresholdAMotorAtRestStartsEitherWay) {
  // stopped_rate 0 is allowed; a resolver that did not move differentiates to +0.0, which must
  // not count as turning positive (a sign-bit test would hold Z at zero for ever).
  auto c = simple_vehicle();
  c.stopped_rate = {0.0, 0.0, 0.0};
  EXPECT_EQ(*motor_counts(VehicleState{}, position_command(-0.3, 0.06, 0.0), c),
            (DacCounts{-10, 4, 0}));
  VehicleState s;
  s.velocity[z] = -0.0;
  EXPECT_EQ(*motor_counts(s, position_command(0.3, -0.06, 0.0), c), (DacCounts{10, -4, 0}));
}

TEST(MotorCounts, SameDirectionIsNoReversal) {
  const auto c = simple_vehicle();
  VehicleState s;
  s.velocity[z] = 0.05;
  EXPECT_EQ((*motor_counts(s, position_command(0.3, 0.0, 0.0), c))[0], 10);
}

TEST(MotorCounts, InsideTheDeadbandTheMotorIsStoppedAtDaccof) {
  // EPSL 0.005 m: 0.004 m off is close enough; the DAC gets DACCOF, the zero-rate count.
  auto c = simple_vehicle();
  c.daccof = {5.0, 0.0, 0.0};
  EXPECT_EQ(*motor_counts(VehicleState{}, position_command(0.004, 0.0, 0.0), c),
            (DacCounts{5, 0, 0}));
}

TEST(MotorCounts, RollTakesTheShortWayRound) {
  // From 3.1 rad to -3.1 rad: +0.0832 rad across pi, /3 = 0.02773 rad/s, * 200 = 5.55 -> 6.
  const auto c = simple_vehicle();
  VehicleState s;
  s.position[roll] = 3.1;
  EXPECT_EQ((*motor_counts(s, position_command(0.0, 0.0, -3.1), c))[2], 6);
}

TEST(MotorCounts, OnlyTheMotorsUpToDofAreDriven) {
  auto c = simple_vehicle();
  c.dof = 4;
  EXPECT_EQ(*motor_counts(VehicleState{}, position_command(0.3, 0.06, -0.03), c),
            (DacCounts{10, 0, 0}));
}

TEST(MotorCounts, ACountThatIsNotFiniteIsRefused) {
  auto c = simple_vehicle();
  // 30 m off: 10 m/s times the largest double overflows to inf.
  c.daccal = {std::numeric_limits<double>::max(), 200.0, 200.0};
  EXPECT_FALSE(motor_counts(VehicleState{}, position_command(30.0, 0.0, 0.0), c));
}

}  // namespace
}  // namespace flatfloor::onboard
