#pragma once
// An ACE plan flown on the plant in one process (dynamics and sensor models, no executive): the
// synthetic truth for the calibration's tests and benchmarks (docs/calibration.md, "Synthetic
// truth"). Each run starts at rest at its heading and at `position` (or, `continuous`, where the
// run before left the base, as on the floor); the sensors' state (bias drift, random numbers)
// carries on from run to run, and so does the clock.

#include <vector>

#include <Eigen/Core>

#include "flatfloor/calib/ace_plan.hpp"
#include "flatfloor/calib/fit.hpp"
#include "flatfloor/calib/run.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/sensors.hpp"

namespace flatfloor::calib {

struct SimulationOptions {
  double inertial_rate = 100.0;   // Hz: a whole number of counter ticks per sample
  int fixes_every = 10;           // inertial samples per navigation fix
  Eigen::Vector2d position{10.0, 6.0};  // m: where on the floor each run starts
  bool continuous = false;  // each run from the state the last one ended in: plan headings but
                            // the first are ignored
};

struct Simulation {
  std::vector<Run> runs;
  // Each run's mean sensor bias (the drift, physical units): the offsets the fit finds are the
  // sensors' offsets less the campaign's mean of it.
  std::vector<std::array<double, channel_count>> bias;
};

// The vehicle config gives the firing tables and the loads per major cycle; its MAJOR/SCLX must
// be the plant's counter tick. Throws std::invalid_argument naming what does not fit together.
Simulation simulate_ace(const AcePlan& plan, const plant::PlantConfig& plant,
                        const plant::SensorModel& sensors, const onboard::VehicleConfig& vehicle,
                        const SimulationOptions& options = {});

// The values the fit should find for this campaign, in Parameter order: the scales, the offsets
// less the mean bias drift, thrust / mass, thrust * LX / Jzz, the drop (its time rounded to whole
// counter ticks, as the plant applies it), the friction and the tilt.
std::array<double, parameter_count> true_parameters(const plant::PlantConfig& plant,
                                                    const plant::SensorModel& sensors,
                                                    const Simulation& simulation);

}  // namespace flatfloor::calib
