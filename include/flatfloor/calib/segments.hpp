#pragma once
// What kind of run a run is, its still / firing / coasting segments, and the checks a run must
// pass before it is fitted (docs/calibration.md, "Segments and checks").

#include <string>
#include <string_view>
#include <vector>

#include "flatfloor/calib/run.hpp"

namespace flatfloor::calib {

enum class SegmentKind { still, firing, coasting };
std::string_view segment_name(SegmentKind kind);  // "still", "firing", "coasting"

struct Segment {
  SegmentKind kind = SegmentKind::still;
  double begin = 0.0;  // s
  double end = 0.0;    // s: the segment is [begin, end)
};

struct SegmentOptions {
  // The base has stopped once the navigation's rate, fitted over this window, stays within
  // `stop_sigmas` standard deviations of that fit's noise (from the run's first still segment).
  double stop_window = 1.0;  // s
  double stop_sigmas = 3.0;
  double min_still = 0.5;  // s of still before the first firing and after the stop
};

// The run's kind from its drive record. Throws InputError naming the run and the drive step if
// the run fires a mix of translation and rotation, along both axes, or never fires.
RunKind classify(const Run& run);

// The time after `after` from which the navigation says the base is at rest, or NaN if it is
// still moving at `until`: the end of the first stop_window whose fitted rate is within
// stop_sigmas of its noise (late rather than early: a still segment must be still). `noise` is
// the navigation's noise per fix (m for translations, rad for rotations).
double stop_time(const Run& run, RunKind kind, double after, double until, double noise,
                 const SegmentOptions& options);

// Standard deviation of one navigation fix, from the differences of successive fixes in
// [begin, end): m (the mean of x and y) for translations, rad for rotations. NaN with fewer than
// three fixes.
double navigation_noise(const Run& run, RunKind kind, double begin, double end);

// Firing from the drive record; coasting from each firing's end until the navigation says the
// base stopped (or the next firing); still otherwise. Covers the run's first to last sample.
std::vector<Segment> segment(const Run& run, RunKind kind, const SegmentOptions& options);

enum class Severity { warning, error };
struct Finding {
  Severity severity = Severity::error;
  std::string message;  // names the run and the sample
};

struct CheckedRun {
  RunKind kind = RunKind::rotation;
  std::vector<Segment> segments;
  bool usable = false;  // false: excluded from the fit, a finding says why
};

// Every check of one run: samples in time order, not repeated, finite; inertial and navigation
// data present; a pure drive; still before the first firing and after the stop long enough.
// Appends what it finds to `findings`: errors for data that is wrong, warnings (and usable =
// false) for a run that is too short or never stops.
CheckedRun check_run(const Run& run, const SegmentOptions& options,
                     std::vector<Finding>& findings);

}  // namespace flatfloor::calib
