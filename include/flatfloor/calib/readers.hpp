#pragma once
// Reading runs: from a run log (docs/log.md), either the plant's (streams plant.inertial,
// plant.navigation, plant.counters) or the one the on-board executive writes on the vehicle
// (flatfloor-onboard --log: onboard.inertial, onboard.navigation, onboard.counters and
// onboard.command), and from the CSV layout of docs/calibration.md for data recorded elsewhere.
// Both throw InputError naming the file, the line or sample and what was expected.

#include <array>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include "flatfloor/calib/run.hpp"
#include "flatfloor/calib/segments.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::calib {

// What one down-counter channel's thruster does, in the units of DriveStep.
struct ChannelEffect {
  double x = 0.0;
  double y = 0.0;
  double turn = 0.0;
  double tick = 0.0;  // s per count; 0: the channel is in neither firing table
};

// How a log's raw words become the data model: the executive's vehicle config (the one the run
// was flown with) gives NAVCAL/NAVOFF, the down counters' tick (MAJOR/SCLX, MAJOR/SCLY) and which
// thruster each channel fires (FRTBLX/FRTBLY: side 1 forward, side 2 forward, side 1 reverse,
// side 2 reverse; side 1 of a pair turns the base counter-clockwise when it pushes forward).
struct LogLayout {
  std::array<double, 3> navcal{1.0, 1.0, 1.0};
  std::array<double, 3> navoff{0.0, 0.0, 0.0};
  std::array<ChannelEffect, onboard::jet_channel_count> channels{};

  static LogLayout from_vehicle(const onboard::VehicleConfig& vehicle);
};

struct LogRuns {
  std::vector<Run> runs;
  std::vector<std::string> warnings;  // a torn tail, a firing that never came to rest...
};

// One log, split into runs. It is read from one source, the plant's streams or the executive's;
// a log holding both is an error. The plant's counter rows are the remaining counts (0: off), the
// executive's are its loads: a channel with n > 0 fires n ticks from the row's time on, a 0 leaves
// the channel counting what it had, and a row of all zeros is an all-off.
// With the ACE command's stream "ace.run" (column "index": from this sample's time on the log
// holds ACE run `index` of the plan, 1-based; 0: no run, e.g. the executive turning the base to
// the next heading) a run is the span its marker opens. Without it, the executive's commands
// (onboard.command, column "mode") mark the runs: the k-th span of consecutive ACE firing commands
// (mode 2) is run k from its second command on (the first ACE cycle stops what the control law
// still fires), until the next other command. Without either, a
// run per firing (firings closer together than the base takes to stop make one run), each from
// midway through the still time before it to midway through the still time after it. Runs are
// named "<file name>#<k>"; a span whose firings are no ACE run (a mix of translation and
// rotation, or none) is left out with a warning.
LogRuns read_log(const std::filesystem::path& file, const LogLayout& layout,
                 const SegmentOptions& options = {});

// The CSV layout (docs/calibration.md, "CSV layout"): header
//   run,t,gyro,accel_x,accel_y,nav_x,nav_y,nav_heading,fire_x,fire_y,fire_turn
// in any column order (other columns are ignored), one row per instant.
std::vector<Run> read_csv(const std::filesystem::path& file);
std::vector<Run> read_csv(std::istream& in, const std::string& source);

}  // namespace flatfloor::calib
