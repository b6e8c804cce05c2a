#include "flatfloor/calib/simulate.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "flatfloor/calib/readers.hpp"

namespace flatfloor::calib {
namespace {

std::int64_t whole(double value, double unit, const std::string& what) {
  const double n = value / unit;
  const auto rounded = std::llround(n);
  if (rounded < 1 || std::abs(n - static_cast<double>(rounded)) > 1e-6 * n)
    throw std::invalid_argument(fmt::format(
        "ACE simulation: {} ({} s) is not a whole number of {} s", what, value, unit));
  return rounded;
}

}  // namespace

Simulation simulate_ace(const AcePlan& plan, const plant::PlantConfig& plant,
                        const plant::SensorModel& model, const onboard::VehicleConfig& vehicle,
                        const SimulationOptions& options) {
  const double tick = plant.counter_tick;
  const auto sample_ticks = whole(1.0 / options.inertial_rate, tick, "an inertial sample's period");
  for (const double per_cycle : {vehicle.sclx, vehicle.scly})
    if (std::abs(vehicle.major_cycle / per_cycle - tick) > 1e-9 * tick)
      throw std::invalid_argument(fmt::format(
          "ACE simulation: the vehicle's counter tick MAJOR/SCL ({} s) is not the plant's ({} s)",
          vehicle.major_cycle / per_cycle, tick));
  const auto cycle_samples = whole(vehicle.major_cycle, static_cast<double>(sample_ticks) * tick,
                                   "the major cycle");
  if (options.fixes_every < 1)
    throw std::invalid_argument("ACE simulation: fixes_every must be >= 1");
  const LogLayout layout = LogLayout::from_vehicle(vehicle);

  plant::Sensors sensors(model);
  double clock = 0.0;
  std::uint64_t count = 0;
  Simulation out;
  plant::BodyState start;
  start.position = options.position;
  for (std::size_t k = 0; k < plan.runs.size(); ++k) {
    const AceRun& ace = plan.runs[k];
    if (!options.continuous || k == 0) {
      start = {};
      start.position = options.position;
      start.yaw = ace.heading;
    }
    plant::Dynamics dynamics(plant, start);
    Run run{fmt::format("sim#{}", k + 1), "simulation", "sample", {}, {}, {}};
    std::array<double, channel_count> bias_sum{};

    const auto sample = [&] {
      const auto span = plant::advance_sensed(dynamics, sample_ticks);
      clock += span.seconds;
      const auto reading = sensors.sample_inertial(span.yaw_rate, span.body_acceleration,
                                                   span.firing, span.seconds);
      ++count;
      for (std::size_t c = 0; c < channel_count; ++c) bias_sum[c] += sensors.bias()[c];
      run.inertial.push_back(
          {clock, {double(reading.raw[0]), double(reading.raw[1]), double(reading.raw[2])}, count});
      if (count % static_cast<std::uint64_t>(options.fixes_every) == 0) {
        const auto& s = dynamics.state();
        const auto fix = sensors.sample_navigation(s.position, s.yaw);
        run.navigation.push_back({clock, fix.raw[0] * model.nav_scale[0] + model.nav_offset[0],
                                  fix.raw[1] * model.nav_scale[1] + model.nav_offset[1],
                                  fix.raw[2] * model.nav_scale[2] + model.nav_offset[2], count});
      }
    };
    const auto samples_for = [&](double seconds) {
      const double period = static_cast<double>(sample_ticks) * tick;
      return static_cast<std::int64_t>(std::ceil(seconds / period - 1e-9));
    };

    for (std::int64_t i = 0; i < samples_for(ace.still_before); ++i) sample();
    const auto loads = ace_counter_loads(ace, vehicle);
    const auto channels = ace_channels(ace, vehicle);
    DriveStep on{clock, 0.0, 0.0, 0.0, count + 1};
    for (const int ch : channels) {
      const auto& effect = layout.channels[static_cast<std::size_t>(ch - 1)];
      on.x += effect.x;
      on.y += effect.y;
      on.turn += effect.turn;
    }
    double counts = 0.0;
    for (const auto& load : loads) counts += load[static_cast<std::size_t>(channels.front() - 1)];
    run.drive.push_back(on);
    run.drive.push_back({clock + counts * tick, 0.0, 0.0, 0.0, count + 1});
    for (const auto& load : loads) {
      dynamics.load(load);
      for (std::int64_t i = 0; i < cycle_samples; ++i) sample();
    }
    const double coast_until = clock + ace.coast_limit;
    while (clock < coast_until &&
           (dynamics.state().velocity.norm() > 0.0 || dynamics.state().yaw_rate != 0.0))
      sample();
    for (std::int64_t i = 0; i < samples_for(ace.still_after); ++i) sample();
    start = dynamics.state();
    for (auto& b : bias_sum) b /= static_cast<double>(run.inertial.size());
    out.bias.push_back(bias_sum);
    out.runs.push_back(std::move(run));
  }
  return out;
}

std::array<double, parameter_count> true_parameters(const plant::PlantConfig& plant,
                                                    const plant::SensorModel& sensors,
                                                    const Simulation& simulation) {
  std::array<double, channel_count> drift{};
  for (const auto& b : simulation.bias)
    for (std::size_t c = 0; c < channel_count; ++c)
      drift[c] += b[c] / static_cast<double>(simulation.bias.size());
  double lever = 0.0;
  for (const auto& t : plant.thrusters)
    if (t.direction.y() == 0.0) lever = std::abs(t.position.y() - plant.cg_offset.y());
  std::array<double, parameter_count> truth{};
  const auto set = [&](Parameter p, double v) { truth[static_cast<std::size_t>(p)] = v; };
  set(Parameter::gyro_scale, sensors.gyro.scale);
  set(Parameter::gyro_offset, sensors.gyro.offset - drift[gyro]);
  set(Parameter::accel_x_scale, sensors.accel_x.scale);
  set(Parameter::accel_x_offset, sensors.accel_x.offset - drift[accel_x]);
  set(Parameter::accel_y_scale, sensors.accel_y.scale);
  set(Parameter::accel_y_offset, sensors.accel_y.offset - drift[accel_y]);
  set(Parameter::thrust_x, plant.thrust / plant.mass);
  set(Parameter::thrust_y, plant.thrust / plant.mass);
  set(Parameter::thrust_turn, plant.thrust * lever / plant.jzz);
  const auto drop_ticks = std::llround(plant.thrust_drop_after / plant.counter_tick);
  set(Parameter::drop_after, static_cast<double>(drop_ticks) * plant.counter_tick);
  set(Parameter::drop_factor, plant.thrust_drop_factor);
  set(Parameter::friction_translation, plant.translational_friction);
  set(Parameter::friction_rotation, plant.rotational_friction);
  set(Parameter::tilt_x, plant.floor_tilt.x());
  set(Parameter::tilt_y, plant.floor_tilt.y());
  return truth;
}

}  // namespace flatfloor::calib
