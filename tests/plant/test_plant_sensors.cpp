// The sensor models with fixed seeds: each statistic is checked against its expectation within
// four standard errors of its estimate for the sample size, so a correct model fails about once
// in 16,000 seeds, and these seeds are fixed.
#include "flatfloor/plant/sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace flatfloor::plant {
namespace {

struct Stats {
  double mean = 0.0;
  double sd = 0.0;
};

Stats stats(const std::vector<double>& v) {
  double sum = 0.0;
  for (const double x : v) sum += x;
  const double mean = sum / static_cast<double>(v.size());
  double squares = 0.0;
  for (const double x : v) squares += (x - mean) * (x - mean);
  return {mean, std::sqrt(squares / static_cast<double>(v.size() - 1))};
}

// A quiet model: everything off, fine quantisation.
SensorModel quiet() {
  SensorModel m;
  for (auto* c : {&m.gyro, &m.accel_x, &m.accel_y}) *c = InertialChannelModel{1e-6, 0.0, 0.0, 0.0, 0.0, 16};
  m.nav_noise = {0.0, 0.0, 0.0};
  return m;
}

constexpr int n = 20000;

TEST(Sensors, RawIsTrueMinusOffsetOverScaleRounded) {
  auto m = quiet();
  m.gyro.scale = 1e-5;
  m.gyro.offset = 2e-4;
  m.accel_x.scale = -2e-5;  // mounted backwards
  m.accel_y.offset = -3e-3;
  Sensors s(m);
  const auto r = s.sample_inertial(0.0123, {0.01, 0.0}, false, 0.1);
  EXPECT_EQ(r.raw[0], 1210);   // (0.0123 - 0.0002) / 1e-5
  EXPECT_EQ(r.raw[1], -500);   // 0.01 / -2e-5
  EXPECT_EQ(r.raw[2], 3000);   // (0 + 0.003) / 1e-6, quiet scale
  EXPECT_EQ(r.truth[0], 0.0123);
  EXPECT_EQ(r.saturated, (std::array<bool, 3>{}));
}

TEST(Sensors, WhiteNoiseHasItsMeanAndStandardDeviation) {
  auto m = quiet();
  m.gyro.noise = 2e-5;
  m.accel_x.noise = 5e-4;
  m.accel_x.scale = 1e-5;
  m.seed = 7;
  Sensors s(m);
  std::vector<double> gyro, accel;
  for (int k = 0; k < n; ++k) {
    const auto r = s.sample_inertial(0.01, {0.02, 0.0}, false, 0.0167);
    gyro.push_back(r.raw[0] * m.gyro.scale);
    accel.push_back(r.raw[1] * m.accel_x.scale);
  }
  const auto g = stats(gyro);
  EXPECT_NEAR(g.mean, 0.01, 4 * 2e-5 / std::sqrt(n));
  EXPECT_NEAR(g.sd, 2e-5, 4 * 2e-5 / std::sqrt(2.0 * n));
  // Quantisation (1e-5, uniform) adds scale^2 / 12 to the variance.
  const auto a = stats(accel);
  const double sd = std::sqrt(5e-4 * 5e-4 + 1e-10 / 12);
  EXPECT_NEAR(a.mean, 0.02, 4 * sd / std::sqrt(n));
  EXPECT_NEAR(a.sd, sd, 4 * sd / std::sqrt(2.0 * n));
}

TEST(Sensors, VibrationAddsNoiseOnlyWhileFiring) {
  auto m = quiet();
  m.accel_y.noise = 5e-4;
  m.accel_y.vibration = 0.01;
  m.seed = 11;
  Sensors s(m);
  std::vector<double> quiet_samples, firing_samples;
  for (int k = 0; k < n; ++k) {
    const bool firing = k % 2 == 1;
    const auto r = s.sample_inertial(0.0, {0.0, 0.0}, firing, 0.0167);
    (firing ? firing_samples : quiet_samples).push_back(r.raw[2] * m.accel_y.scale);
  }
  const double loud = std::hypot(5e-4, 0.01);
  EXPECT_NEAR(stats(quiet_samples).sd, 5e-4, 4 * 5e-4 / std::sqrt(n));
  EXPECT_NEAR(stats(firing_samples).sd, loud, 4 * loud / std::sqrt(n));
}

TEST(Sensors, TheBiasIsARandomWalkWithVarianceDriftSquaredTimesTime) {
  // The report's gyro: 5e-6 deg/s per sqrt(s). Increments over dt are independent, variance
  // drift^2 dt; the reading carries the bias.
  auto m = quiet();
  m.gyro.drift = 5e-6 * std::numbers::pi / 180.0;
  m.gyro.scale = 1e-9;
  m.seed = 3;
  Sensors s(m);
  const double dt = 0.25;
  std::vector<double> steps;
  double previous = 0.0;
  for (int k = 0; k < n; ++k) {
    const auto r = s.sample_inertial(0.0, {0.0, 0.0}, false, dt);
    EXPECT_NEAR(r.raw[0] * m.gyro.scale, s.bias()[0], m.gyro.scale);
    steps.push_back(s.bias()[0] - previous);
    previous = s.bias()[0];
  }
  const auto st = stats(steps);
  const double sd = m.gyro.drift * std::sqrt(dt);
  EXPECT_NEAR(st.mean, 0.0, 4 * sd / std::sqrt(n));
  EXPECT_NEAR(st.sd * st.sd, sd * sd, 4 * sd * sd * std::sqrt(2.0 / n));
  EXPECT_EQ(s.bias()[1], 0.0);  // no drift configured there
  // No time, no walk.
  const double before = s.bias()[0];
  s.sample_inertial(0.0, {0.0, 0.0}, false, 0.0);
  EXPECT_EQ(s.bias()[0], before);
}

TEST(Sensors, ReadingsSaturateAtTheConvertersRangeAndSaySo) {
  auto m = quiet();
  m.gyro.scale = 1e-5;   // 16 bits: +/-0.32767 rad/s
  m.accel_x.scale = 1e-5;
  m.accel_x.bits = 12;   // +/-2047 counts: +/-0.02047 m/s^2
  Sensors s(m);
  const auto r = s.sample_inertial(1.0, {-0.05, 0.0}, false, 0.1);
  EXPECT_EQ(r.raw[0], 32767);
  EXPECT_EQ(r.raw[1], -2047);
  EXPECT_EQ(r.saturated, (std::array<bool, 3>{true, true, false}));
  EXPECT_EQ(s.saturations(), 2u);
  const auto inside = s.sample_inertial(0.3, {0.02, 0.0}, false, 0.1);
  EXPECT_EQ(inside.raw[0], 30000);
  EXPECT_EQ(inside.raw[1], 2000);
  EXPECT_EQ(s.saturations(), 2u);
}

TEST(Sensors, NavigationHasItsNoiseAndNeverReadsNoFix) {
  auto m = quiet();
  m.nav_scale = {0.0005, 0.0005, 1e-4};
  m.nav_noise = {0.0003, 0.0003, 1e-4};
  m.seed = 5;
  Sensors s(m);
  std::vector<double> x, heading;
  for (int k = 0; k < n; ++k) {
    const auto r = s.sample_navigation({1.5, -2.0}, 0.5 + 2 * std::numbers::pi);  // wrapped
    x.push_back(r.raw[0] * 0.0005);
    heading.push_back(r.raw[2] * 1e-4);
  }
  const double sd_x = std::sqrt(0.0003 * 0.0003 + 0.0005 * 0.0005 / 12);
  EXPECT_NEAR(stats(x).mean, 1.5, 4 * sd_x / std::sqrt(n));
  EXPECT_NEAR(stats(x).sd, sd_x, 4 * sd_x / std::sqrt(2.0 * n));
  const double sd_h = std::sqrt(1e-8 + 1e-8 / 12);
  EXPECT_NEAR(stats(heading).mean, 0.5, 4 * sd_h / std::sqrt(n));
  const auto far = s.sample_navigation({-40.0, 40.0}, 0.0);
  EXPECT_EQ(far.raw[0], -32767);  // -32768 would say "no fix"
  EXPECT_EQ(far.raw[1], 32767);
  EXPECT_EQ(far.saturated, (std::array<bool, 3>{true, true, false}));
}

TEST(Sensors, TheSameSeedAndMotionGiveTheSameReadings) {
  SensorModel m;
  m.gyro.noise = 1e-4;
  m.accel_x.drift = 1e-3;
  m.accel_y.vibration = 0.01;
  m.seed = 42;
  Sensors a(m), b(m);
  m.seed = 43;
  Sensors other(m);
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    const auto ra = a.sample_inertial(0.01 * k, {0.001, -0.002}, k % 3 == 0, 0.0167);
    const auto rb = b.sample_inertial(0.01 * k, {0.001, -0.002}, k % 3 == 0, 0.0167);
    const auto ro = other.sample_inertial(0.01 * k, {0.001, -0.002}, k % 3 == 0, 0.0167);
    ASSERT_EQ(ra.raw, rb.raw);
    differs = differs || ra.raw != ro.raw;
    ASSERT_EQ(a.sample_navigation({1.0, 2.0}, 0.1).raw, b.sample_navigation({1.0, 2.0}, 0.1).raw);
    other.sample_navigation({1.0, 2.0}, 0.1);
  }
  EXPECT_TRUE(differs);
}

TEST(Sensors, SwitchingVibrationOffLeavesTheOtherNoiseAsItWas) {
  SensorModel loud = quiet();
  loud.gyro.noise = 1e-4;
  loud.accel_x.vibration = 0.01;
  SensorModel calm = loud;
  calm.accel_x.vibration = 0.0;
  Sensors a(loud), b(calm);
  for (int k = 0; k < 100; ++k)
    ASSERT_EQ(a.sample_inertial(0.0, {0.0, 0.0}, true, 0.01).raw[0],
              b.sample_inertial(0.0, {0.0, 0.0}, true, 0.01).raw[0]);
}

TEST(Sensors, ABadModelOrInputIsRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto zero_scale = quiet();
  zero_scale.accel_y.scale = 0.0;
  EXPECT_THROW(Sensors{zero_scale}, std::invalid_argument);
  auto negative = quiet();
  negative.gyro.noise = -1.0;
  EXPECT_THROW(Sensors{negative}, std::invalid_argument);
  auto wide = quiet();
  wide.gyro.bits = 17;
  EXPECT_THROW(Sensors{wide}, std::invalid_argument);
  auto nav = quiet();
  nav.nav_scale[2] = nan;
  EXPECT_THROW(Sensors{nav}, std::invalid_argument);
  Sensors s(quiet());
  EXPECT_THROW(s.sample_inertial(0.0, {0.0, 0.0}, false, -0.1), std::invalid_argument);
  EXPECT_THROW(s.sample_inertial(nan, {0.0, 0.0}, false, 0.1), std::invalid_argument);
  EXPECT_THROW(s.sample_navigation({nan, 0.0}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace flatfloor::plant
