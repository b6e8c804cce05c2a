#pragma once
// A run's firings as the model and the segmentation use them (private to calib/).

#include <vector>

#include "flatfloor/calib/run.hpp"

namespace flatfloor::calib {

// [on, off) with a constant drive of `units` thrusters (DriveStep::x, y or turn, by run kind).
// `burst` is when the firing that this piece belongs to began: the thrust drops a fixed time
// after the thrusters were last off.
struct Firing {
  double on = 0.0;
  double off = 0.0;
  double units = 0.0;
  double burst = 0.0;
};

// The pieces of non-zero drive in time order; a drive still on at the last step ends at `end`.
std::vector<Firing> firings_of(const Run& run, RunKind kind, double end);

// The drive along the run's axis (or its turn) of one step.
double drive_units(const DriveStep& step, RunKind kind);

// The headings of fixes [from, to), unwrapped so that they are continuous.
std::vector<double> unwrapped_headings(const Run& run, std::size_t from, std::size_t to);

}  // namespace flatfloor::calib
