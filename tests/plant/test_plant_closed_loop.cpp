// The executive (config/vehicle.toml's control law) holding the plant's defaults: noisy gyro,
// accelerometers and navigation in raw counts, and the ch. 4.4 effects (friction, thrust drop,
// c.g. offset, propellant use), in one process and in lockstep. The executive's calibrations are
// the sensors' own (a calibrated vehicle). Report ch. 4.5's run, +5 cm along x and a 30 degree
// yaw, then hold (line 1138); the errors are the plant's true state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "flatfloor/onboard/executive.hpp"
#include "flatfloor/onboard/frames.hpp"
#include "flatfloor/plant/in_process_devices.hpp"
#include "flatfloor/plant/settings.hpp"

namespace flatfloor::plant {
namespace {

constexpr double degree = std::numbers::pi / 180.0;
constexpr double position_band = 0.005;   // m: the acceptance band
constexpr double yaw_band = 0.5 * degree;

onboard::VehicleConfig calibrated(const SensorModel& m) {
  onboard::VehicleConfig c;
  c.snrc = {m.gyro.scale, m.accel_x.scale, m.accel_y.scale};
  c.snrb = {m.gyro.offset, m.accel_x.offset, m.accel_y.offset};
  c.navcal = m.nav_scale;
  c.navoff = m.nav_offset;
  return c;
}

struct Hold {
  double settled = -1.0;  // s: from then on within the band
  double worst_x = 0.0, worst_y = 0.0, worst_yaw = 0.0;  // over the last 60 s
  double impulse = 0.0;
  double propellant = 0.0;
};

Hold run(const PlantSettings& s, std::uint64_t seed) {
  auto sensors_model = s.sensors;
  sensors_model.seed = seed;
  Dynamics plant(s.body, s.initial);
  Sensors sensors(sensors_model);
  const auto vehicle = calibrated(sensors_model);
  InProcessDevices devices(plant, vehicle, static_cast<std::size_t>(s.inertial_samples), &sensors);
  onboard::Executive executive(vehicle);
  Command command;
  command.x = 0.05;
  command.yaw = 30.0 * degree;
  Hold h;
  constexpr int cycles = 1800;  // 180 s: 120 to settle, the last 60 s held
  for (int k = 1; k <= cycles; ++k) {
    const auto telemetry = executive.major_cycle(&command, devices.devices());
    EXPECT_EQ(telemetry.hold, onboard::Hold::none) << "cycle " << k;
    devices.run_major_cycle();
    const auto& st = plant.state();
    const double ex = command.x - st.position.x();
    const double ey = command.y - st.position.y();
    const double eyaw = onboard::wrap_angle(command.yaw - st.yaw);
    const bool within =
        std::abs(ex) <= position_band && std::abs(ey) <= position_band && std::abs(eyaw) <= yaw_band;
    if (!within) h.settled = -1.0;
    if (within && h.settled < 0.0) h.settled = k * 0.1;
    if (k > cycles - 600) {
      h.worst_x = std::max(h.worst_x, std::abs(ex));
      h.worst_y = std::max(h.worst_y, std::abs(ey));
      h.worst_yaw = std::max(h.worst_yaw, std::abs(eyaw));
    }
  }
  h.impulse = plant.total_impulse();
  h.propellant = plant.propellant_used();
  std::printf("seed %llu: settled for good at %.1f s; worst in the last 60 s x %.2f mm, y %.2f mm, "
              "yaw %.3f deg; %.0f N s, %.2f kg of gas\n",
              static_cast<unsigned long long>(seed), h.settled, h.worst_x * 1e3, h.worst_y * 1e3,
              h.worst_yaw / degree, h.impulse, h.propellant);
  return h;
}

class DefaultPlantHold : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(DefaultPlantHold, SettlesAndHoldsTheChapter45Run) {
  const auto h = run(default_settings(), GetParam());
  EXPECT_GT(h.settled, 0.0) << "never settled for good";
  EXPECT_LE(h.settled, 60.0);
  EXPECT_LE(h.worst_x, position_band);
  EXPECT_LE(h.worst_y, position_band);
  EXPECT_LE(h.worst_yaw, yaw_band);
  EXPECT_GT(h.propellant, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Seeds, DefaultPlantHold, ::testing::Values(1u, 2u, 3u));

}  // namespace
}  // namespace flatfloor::plant
