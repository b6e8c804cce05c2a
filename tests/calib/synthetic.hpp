#pragma once
// Synthetic ACE campaigns for the calibration's tests and benchmark: a plant and sensor model
// with every ch. 4.4 effect on (noise, vibration, bias drift, thrust drop, friction, floor tilt),
// their values drawn from stated ranges by a seeded generator, and an ACE plan of rotations both
// ways and translations along X and Y at several headings.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include "flatfloor/calib/ace_plan.hpp"
#include "flatfloor/calib/simulate.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/sensors.hpp"

namespace flatfloor::tests {

// The plant ticks at 1 ms (the vehicle's SCLX = 100 a cycle): 10 times coarser than TOM-B's
// counters, which keeps 50 campaigns quick; the drop and the firing times stay whole ticks.
constexpr double synthetic_tick = 1e-3;

inline onboard::VehicleConfig synthetic_vehicle() {
  onboard::VehicleConfig v;
  v.sclx = v.major_cycle / synthetic_tick;
  v.scly = v.sclx;
  return v;
}

struct Campaign {
  plant::PlantConfig plant;
  plant::SensorModel sensors;
};

// The stated ranges (docs/calibration.md, "Synthetic truth"), uniform.
inline Campaign random_campaign(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto u = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  Campaign c;
  c.plant = plant::tom_b();
  c.plant.counter_tick = synthetic_tick;
  c.plant.steps_per_tick = 1;
  c.plant.thrust *= u(0.95, 1.05);
  c.plant.translational_friction = u(0.01, 0.03);
  c.plant.rotational_friction = u(0.004, 0.012);
  c.plant.thrust_drop_after = u(0.4, 0.6);
  c.plant.thrust_drop_factor = u(0.6, 0.9);
  const double tilt = u(0.0, 5e-4), direction = u(0.0, 2.0 * std::numbers::pi);
  c.plant.floor_tilt = {tilt * std::cos(direction), tilt * std::sin(direction)};

  auto& s = c.sensors;
  s.gyro.scale = u(0.8e-5, 1.25e-5);
  s.gyro.offset = u(-1e-3, 1e-3);
  s.gyro.noise = u(1e-4, 3e-4);
  s.gyro.drift = 8.7e-8;  // 5e-6 deg/s per sqrt(s)
  for (auto* a : {&s.accel_x, &s.accel_y}) {
    a->scale = u(0.8e-5, 1.25e-5);
    a->offset = u(-0.01, 0.01);
    a->noise = u(2e-3, 6e-3);
    a->drift = u(0.0, 2e-5);
    a->vibration = u(0.005, 0.015);
  }
  s.seed = seed + 1000;
  return c;
}

// Rotations both ways at four firing times, translations along X and Y both ways at three
// headings each; still before and after each.
inline calib::AcePlan standard_plan() {
  using calib::RunKind;
  const auto run = [](RunKind type, int direction, double firing, double heading) {
    calib::AceRun r;
    r.type = type;
    r.direction = direction;
    r.firing_time = firing;
    r.heading = heading;
    r.still_before = 1.5;
    r.still_after = 1.5;
    r.thrusters = type == RunKind::rotation ? 1 : 3;
    return r;
  };
  calib::AcePlan plan;
  plan.runs = {
      run(RunKind::rotation, 1, 0.4, 0.0),       run(RunKind::rotation, -1, 0.8, 1.0),
      run(RunKind::rotation, 1, 1.2, 2.2),       run(RunKind::rotation, -1, 1.6, -2.0),
      run(RunKind::translation_x, 1, 2.0, 0.3),  run(RunKind::translation_x, -1, 1.5, 1.9),
      run(RunKind::translation_x, 1, 1.0, -1.2), run(RunKind::translation_y, 1, 1.5, 0.8),
      run(RunKind::translation_y, -1, 2.0, 2.8), run(RunKind::translation_y, -1, 1.0, -0.5),
  };
  return plan;
}

inline calib::Simulation simulation(const Campaign& c, const calib::AcePlan& plan) {
  return calib::simulate_ace(plan, c.plant, c.sensors, synthetic_vehicle());
}

inline std::vector<calib::Run> simulate(const Campaign& c, const calib::AcePlan& plan) {
  return simulation(c, plan).runs;
}

}  // namespace flatfloor::tests
