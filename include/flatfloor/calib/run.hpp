#pragma once
// The calibration's input (docs/calibration.md, "Data"): runs of ACE-style firings (report
// ch. 4.4), each a pure rotation about Z or a pure translation along one body axis, with the raw
// gyro and accelerometer counts, the navigation fixes and what fired when. Times are seconds on
// the recording's clock; each sample carries where it came from (a CSV line, a log sample number)
// so that every message can point at it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace flatfloor::calib {

// Input that cannot be calibrated from: the message names the file or run, the sample and what
// was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The three inertial channels, in INITOM's SNRC/SNRB order.
constexpr std::size_t gyro = 0;
constexpr std::size_t accel_x = 1;
constexpr std::size_t accel_y = 2;
constexpr std::size_t channel_count = 3;
std::string_view channel_name(std::size_t channel);  // "gyro", "accel_x", "accel_y"

// Raw counts, each the mean over the interval since the previous sample (how the plant samples,
// and what an integrating converter delivers).
struct InertialSample {
  double t = 0.0;                          // s
  std::array<double, channel_count> raw{};  // counts: gyro, accel x, accel y
  std::uint64_t where = 0;                  // CSV line or log sample number
};

// A navigation fix in the floor frame, already in SI units (the log reader applies NAVCAL/NAVOFF).
struct NavigationFix {
  double t = 0.0;        // s
  double x = 0.0;        // m
  double y = 0.0;        // m
  double heading = 0.0;  // rad
  std::uint64_t where = 0;
};

// What fires from `t` until the next step, counted in thrusters; before a run's first step
// nothing fires.
struct DriveStep {
  double t = 0.0;     // s
  double x = 0.0;     // X thrusters pushing forward (+body x) minus those pushing backward
  double y = 0.0;     // Y thrusters pushing left (+body y) minus those pushing right
  double turn = 0.0;  // torque about +z, in units of one X thruster's (thrust times LX): an X
                      // thruster counts +-1, a Y thruster +-LY/LX
  std::uint64_t where = 0;
};

struct Run {
  std::string name;    // "ace.log#3" (the third firing of a log), or the CSV's run name
  std::string source;  // the file it came from
  std::string where;   // what a sample's `where` counts: "line" (CSV) or "sample" (log)
  std::vector<InertialSample> inertial;
  std::vector<NavigationFix> navigation;
  std::vector<DriveStep> drive;  // in time order
};

// The ACE run types (ch. 4.4): a couple of X (or Y) thrusters turns the base about Z without
// moving its c.g.; a set along one body axis translates it without turning it.
enum class RunKind { rotation, translation_x, translation_y };
std::string_view kind_name(RunKind kind);  // "rotation", "translation_x", "translation_y"

// "run 'ace.log#3' (ace.log), line 1234 (t = 12.345 s)": how messages name a sample.
std::string describe(const Run& run, std::uint64_t where, double t);

}  // namespace flatfloor::calib
