#include "drive.hpp"

#include <cmath>
#include <numbers>

namespace flatfloor::calib {

double drive_units(const DriveStep& step, RunKind kind) {
  switch (kind) {
    case RunKind::rotation: return step.turn;
    case RunKind::translation_x: return step.x;
    case RunKind::translation_y: return step.y;
  }
  return 0.0;
}

std::vector<double> unwrapped_headings(const Run& run, std::size_t from, std::size_t to) {
  std::vector<double> out;
  out.reserve(to - from);
  for (std::size_t k = from; k < to; ++k) {
    const double h = run.navigation[k].heading;
    out.push_back(out.empty() ? h
                              : out.back() + std::remainder(h - run.navigation[k - 1].heading,
                                                            2.0 * std::numbers::pi));
  }
  return out;
}

std::vector<Firing> firings_of(const Run& run, RunKind kind, double end) {
  std::vector<Firing> out;
  bool firing = false;
  double burst = 0.0;
  for (std::size_t k = 0; k < run.drive.size(); ++k) {
    const double units = drive_units(run.drive[k], kind);
    const double t = run.drive[k].t;
    const double next = k + 1 < run.drive.size() ? run.drive[k + 1].t : end;
    if (units == 0.0) {
      firing = false;
      continue;
    }
    if (!firing) burst = t;
    firing = true;
    if (next > t) out.push_back({t, next, units, burst});
  }
  return out;
}

}  // namespace flatfloor::calib
