#pragma once
// `flatfloor ace PLAN` (report ch. 4.4; docs/calibration.md, "ACE runs"): an ACE plan flown
// through the executive like any scenario. Each run: a position command turns the base to the
// run's heading at the floor's origin (the executive's own control), then ACE firings (command
// mode 2, docs/onboard.md "ACE firings"): a still, one open-loop firing, the coast and a still.
// The run's logs become the ACE log the calibration reads: the samples, firings and fixes with an
// "ace.run" marker stream saying which plan run each stretch of the log holds.

#include <filesystem>
#include <string>
#include <vector>

#include "flatfloor/calib/ace_plan.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::sim {

struct AceSchedule {
  std::string commands_csv;  // flatfloor-mainframe run --commands (docs/omm-svx.md)
  // When the log holds plan run k (1-based) from, and 0 for the repositioning between runs.
  struct Marker {
    double t = 0.0;  // s
    int run = 0;
  };
  std::vector<Marker> markers;
  double duration = 0.0;  // s: the whole plan
};

// `reposition`: s given to the executive to bring the base to each run's heading and to rest.
// Throws std::invalid_argument naming the plan's run when the executive cannot fire it: its ACE
// firing uses every thruster of a side (NTHRX, NTHRY), and a firing is one down-counter load.
AceSchedule ace_schedule(const calib::AcePlan& plan, const onboard::VehicleConfig& vehicle,
                         double reposition);

// The ACE log: plant.inertial, plant.navigation and plant.counters of `plant_log` as they are,
// and "ace.run" (column "index") from the schedule's markers. Returns a warning for a torn tail of
// the plant log (empty if none). Throws std::runtime_error naming the file on I/O errors.
std::string write_ace_log(const std::filesystem::path& plant_log, const AceSchedule& schedule,
                          const std::filesystem::path& out);

}  // namespace flatfloor::sim
