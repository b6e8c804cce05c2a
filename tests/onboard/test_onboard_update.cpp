// UPDATE: calibrated positions, rates by differentiation or from the gyro and accelerometers.
#include "flatfloor/onboard/update.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "simple_vehicle.hpp"

namespace flatfloor::onboard {
namespace {

using testing::simple_vehicle;

Readings readings(double nav_x, double heading, ResolverCounts resolvers = {}) {
  Readings r;
  r.navigation = {nav_x, 0.0, heading};
  r.resolvers = resolvers;
  return r;
}

TEST(UpdateState, PositionsAreCalibratedAndTheFirstReadingHasNoRates) {
  auto c = simple_vehicle();
  c.navcal = {2.0, 2.0, 1.0};
  c.navoff = {1.0, 0.0, 0.0};
  const auto s = update_state(VehicleState{}, false, readings(0.5, 0.2, {100, -50, 20}), 1.0, c);
  EXPECT_DOUBLE_EQ(s.position[x], 2.0);
  EXPECT_DOUBLE_EQ(s.position[yaw], 0.2);
  EXPECT_DOUBLE_EQ(s.position[z], 0.1);
  EXPECT_DOUBLE_EQ(s.position[pitch], -0.05);
  EXPECT_DOUBLE_EQ(s.position[roll], 0.02);
  EXPECT_EQ(s.velocity, (std::array<double, axis_count>{}));
}

TEST(UpdateState, RatesByDifferentiationOverTheElapsedTime) {
  const auto c = simple_vehicle();
  const auto first = update_state(VehicleState{}, false, readings(0.5, 0.0, {100, 0, 0}), 1.0, c);
  const auto s = update_state(first, true, readings(0.7, 0.1, {300, 0, 0}), 2.0, c);
  EXPECT_DOUBLE_EQ(s.velocity[x], 0.1);     // 0.2 m in 2 s
  EXPECT_DOUBLE_EQ(s.velocity[yaw], 0.05);
  EXPECT_DOUBLE_EQ(s.velocity[z], 0.1);     // 200 counts * 1e-3 m in 2 s
}

TEST(UpdateState, YawAndRollRatesTakeTheShortWayRound) {
  const auto c = simple_vehicle();
  VehicleState previous;
  previous.position[yaw] = 3.1;
  previous.position[roll] = -3.1;
  // Roll -3.1 rad is -3100 counts at 1e-3 rad per count; +3.1 rad is 3100.
  const auto s = update_state(previous, true, readings(0.0, -3.1, {0, 0, 3100}), 1.0, c);
  EXPECT_NEAR(s.velocity[yaw], 2.0 * std::numbers::pi - 6.2, 1e-12);
  EXPECT_NEAR(s.velocity[roll], -(2.0 * std::numbers::pi - 6.2), 1e-12);
}

TEST(UpdateState, InertialRatesFromTheGyroAndTheAccelerometers) {
  // Heading +90 deg, moving at 0.1 m/s along floor x = body -y. The accelerometer X reads
  // 0.02 m/s^2 for the 1 s cycle: body velocity (0.02, -0.1), on the floor (0.1, 0.02).
  auto c = simple_vehicle();
  c.rate_source = RateSource::inertial;
  c.snrc = {2.0, 1.0, 1.0};
  c.snrb = {0.1, 0.0, 0.0};
  VehicleState previous;
  previous.position[yaw] = std::numbers::pi / 2;
  previous.velocity[x] = 0.1;
  auto r = readings(0.0, std::numbers::pi / 2);
  r.inertial.count = 2;
  r.inertial.channel[0] = {0.2, 0.4};    // gyro mean 0.3 * 2 + 0.1 = 0.7 rad/s
  r.inertial.channel[1] = {0.01, 0.03};  // mean 0.02 m/s^2
  r.inertial.channel[2] = {0.05, -0.05};
  const auto s = update_state(previous, true, r, 1.0, c);
  EXPECT_NEAR(s.velocity[yaw], 0.7, 1e-12);
  EXPECT_NEAR(s.velocity[x], 0.1, 1e-12);
  EXPECT_NEAR(s.velocity[y], 0.02, 1e-12);
}

}  // namespace
}  // namespace flatfloor::onboard
