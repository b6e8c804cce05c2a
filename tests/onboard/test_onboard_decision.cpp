// CMDFIX, DECISN/CHKCMD and the frames: deadbands (with the sign fix), travel limits, angle wrap.
#include "flatfloor/onboard/decision.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "flatfloor/onboard/frames.hpp"
#include "simple_vehicle.hpp"

namespace flatfloor::onboard {
namespace {

using testing::simple_vehicle;
constexpr double pi = std::numbers::pi;

TEST(WrapAngle, MapsIntoMinusPiExclusivePiInclusive) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.5), 0.5);
  EXPECT_DOUBLE_EQ(wrap_angle(pi), pi);
  EXPECT_DOUBLE_EQ(wrap_angle(-pi), pi);
  EXPECT_NEAR(wrap_angle(3.0 * pi / 2.0), -pi / 2.0, 1e-12);
  EXPECT_NEAR(wrap_angle(-6.0 + 2.0 * pi * 10.0), -6.0 + 2.0 * pi, 1e-9);
}

TEST(Frames, FloorToBodyAndBackAreInverseRotations) {
  // Heading +90 deg: floor +x is body -y, floor +y is body +x.
  const auto b = floor_to_body({1.0, 0.0}, pi / 2.0);
  EXPECT_NEAR(b.x(), 0.0, 1e-12);
  EXPECT_NEAR(b.y(), -1.0, 1e-12);
  const auto f = body_to_floor({0.3, -0.7}, 0.4);
  const auto back = floor_to_body(f, 0.4);
  EXPECT_NEAR(back.x(), 0.3, 1e-12);
  EXPECT_NEAR(back.y(), -0.7, 1e-12);
}

TEST(Deadband, ACommandOfMinusXIsNotSatisfiedAtPlusX) {
  // CHKCMD compared |POSTN| with |CMDVAL| (line 7423-7426): +0.5 m would pass for -0.5 m.
  const auto c = simple_vehicle();
  VehicleState s;
  s.position[x] = 0.5;
  CommandValues cmd;
  cmd.value[x] = -0.5;
  EXPECT_DOUBLE_EQ(axis_error(x, s, cmd), -1.0);
  EXPECT_TRUE(thrusters_needed(s, cmd, c));
}

TEST(Deadband, WithinEpslNothingFires) {
  const auto c = simple_vehicle();  // EPSL = EPSA = 0.005
  VehicleState s;
  s.position[x] = 0.5;
  CommandValues cmd;
  cmd.value[x] = 0.504;
  EXPECT_FALSE(thrusters_needed(s, cmd, c));
  cmd.value[x] = 0.506;
  EXPECT_TRUE(thrusters_needed(s, cmd, c));
}

TEST(Deadband, YawAcrossPiIsCloseToMinusPi) {
  const auto c = simple_vehicle();
  VehicleState s;
  s.position[yaw] = 3.14;
  CommandValues cmd;
  cmd.value[yaw] = -3.14;  // 0.0032 rad away the short way
  EXPECT_FALSE(thrusters_needed(s, cmd, c));
}

TEST(Deadband, RateModeComparesRatesWithTheRateDeadbands) {
  const auto c = simple_vehicle();  // 1e-6 m/s, rad/s
  VehicleState s;
  s.position[x] = 3.0;  // positions do not matter in rate mode
  s.velocity[y] = -0.01;
  CommandValues cmd;
  cmd.mode = CommandMode::rate;
  cmd.value[y] = -0.01;
  EXPECT_FALSE(thrusters_needed(s, cmd, c));
  cmd.value[y] = 0.01;
  EXPECT_DOUBLE_EQ(axis_error(y, s, cmd), 0.02);
  EXPECT_TRUE(thrusters_needed(s, cmd, c));
  EXPECT_DOUBLE_EQ(deadband(yaw, CommandMode::rate, c), 1e-6);
  EXPECT_DOUBLE_EQ(deadband(pitch, CommandMode::position, c), 0.005);
}

TEST(FixCommand, ZAndPitchBeyondTheirTravelAreClampedAndFlagged) {
  const auto c = simple_vehicle();  // Z limit 0.5 m, pitch 20 deg
  Command command;
  command.z = 0.6;
  command.pitch = -0.5;
  command.roll = 7.0;  // continuous: left alone
  const auto fixed = fix_command(command, VehicleState{}, c);
  EXPECT_DOUBLE_EQ(fixed.value[z], 0.5);
  EXPECT_DOUBLE_EQ(fixed.value[pitch], -c.pitch_limit);
  EXPECT_DOUBLE_EQ(fixed.value[roll], 7.0);
  EXPECT_EQ(fixed.limited, z_limited | pitch_limited);
}

TEST(FixCommand, WithinTravelNothingIsFlagged) {
  Command command;
  command.z = -0.49;
  command.pitch = 0.3;
  const auto fixed = fix_command(command, VehicleState{}, simple_vehicle());
  EXPECT_DOUBLE_EQ(fixed.value[z], -0.49);
  EXPECT_EQ(fixed.limited, 0);
}

TEST(FixCommand, RateModeStopsARateThatDrivesPastTheLimit) {
  const auto c = simple_vehicle();
  VehicleState s;
  s.position[z] = 0.5;
  Command command;
  command.mode = CommandMode::rate;
  command.z = 0.01;
  auto fixed = fix_command(command, s, c);
  EXPECT_DOUBLE_EQ(fixed.value[z], 0.0);
  EXPECT_EQ(fixed.limited, z_limited);
  command.z = -0.01;  // back inside: allowed
  fixed = fix_command(command, s, c);
  EXPECT_DOUBLE_EQ(fixed.value[z], -0.01);
  EXPECT_EQ(fixed.limited, 0);
}

TEST(FixCommand, AnUnknownModeIsPositionControlAndMarked) {
  Command command;
  command.mode = static_cast<CommandMode>(7);
  const auto fixed = fix_command(command, VehicleState{}, simple_vehicle());
  EXPECT_EQ(fixed.mode, CommandMode::position);
  EXPECT_TRUE(fixed.unknown_mode);
  command.mode = CommandMode::rate;
  EXPECT_FALSE(fix_command(command, VehicleState{}, simple_vehicle()).unknown_mode);
}

}  // namespace
}  // namespace flatfloor::onboard
