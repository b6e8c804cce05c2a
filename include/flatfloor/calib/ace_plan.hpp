#pragma once
// ACE run plans (report ch. 4.4; docs/calibration.md, "ACE plans"): which firings to make, in
// order, for `flatfloor ace PLAN` on the vehicle or the plant, and for the synthetic tests. A plan
// file is TOML:
//
//   [defaults]                 # optional; every key below may also be set per run
//   still_before = 2.0         # s at rest before the firing
//   still_after = 2.0          # s at rest after the base has stopped
//   coast_limit = 30.0         # s to wait for the base to stop before going on
//   thrusters = 1              # thrusters per side (1..NTHR of the vehicle)
//
//   [[run]]
//   type = "rotation"          # "rotation", "translation_x" or "translation_y"
//   direction = "ccw"          # rotation: "ccw" or "cw"; translation: "forward" or "reverse"
//   firing_time = 1.0          # s (> 0)
//   heading = 0.0              # rad: the heading the base is brought to before the run
//
// Every error names the file and line and says what was expected.

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "flatfloor/calib/run.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::calib {

struct AceRun {
  RunKind type = RunKind::rotation;
  int direction = 1;         // +1: counter-clockwise or forward (+body axis); -1: the other way
  double firing_time = 1.0;  // s
  double heading = 0.0;      // rad
  double still_before = 2.0;  // s
  double still_after = 2.0;   // s, counted from the stop
  double coast_limit = 30.0;  // s
  int thrusters = 1;          // per side
};

struct AcePlan {
  std::vector<AceRun> runs;
};

// Throws config::ConfigError naming the file, the line and what was expected.
AcePlan load_ace_plan(const std::filesystem::path& file);

// The JETBUF channels (1..40) the run fires, from the vehicle's firing tables: a rotation fires
// side 1 forward with side 2 reverse (counter-clockwise) or the opposite pair; a translation both
// sides forward or both reverse; `thrusters` of each group. Throws std::invalid_argument if the
// run asks for more thrusters per side than the vehicle has.
std::vector<int> ace_channels(const AceRun& run, const onboard::VehicleConfig& vehicle);

using ChannelCounts = std::array<std::uint16_t, onboard::jet_channel_count>;

// The down-counter loads that fire the run, one per major cycle from the firing's start (what the
// executive's LDCTR loads each cycle): full cycles of SCLX (SCLY) counts, then the remainder.
// The firing time is rounded to whole counts.
std::vector<ChannelCounts> ace_counter_loads(const AceRun& run,
                                             const onboard::VehicleConfig& vehicle);

}  // namespace flatfloor::calib
