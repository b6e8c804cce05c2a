#include "flatfloor/calib/segments.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include <fmt/format.h>

#include "drive.hpp"

namespace flatfloor::calib {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double pi = std::numbers::pi;
// A drive of less than this many thrusters is no drive: DriveStep counts whole thrusters, and a Y
// thruster's torque LY/LX is far from it.
constexpr double no_drive = 1e-9;
// A translation that turns the base by more than this is not a pure translation (ch. 4.4 a: the
// c.g. off the thrusters' axis).
constexpr double max_turn_in_translation = 0.0175;  // rad (1 degree)
constexpr double saturated_counts = 32767.0;

double wrapped(double angle) { return std::remainder(angle, 2.0 * pi); }

// The navigation fixes with t in [begin, end).
std::pair<std::size_t, std::size_t> fixes_between(const Run& run, double begin, double end) {
  const auto& nav = run.navigation;
  const auto first = std::lower_bound(nav.begin(), nav.end(), begin,
                                      [](const NavigationFix& f, double t) { return f.t < t; });
  const auto last = std::lower_bound(first, nav.end(), end,
                                     [](const NavigationFix& f, double t) { return f.t < t; });
  return {static_cast<std::size_t>(first - nav.begin()),
          static_cast<std::size_t>(last - nav.begin())};
}

// Least-squares slope of `values` against the fixes' times; also the slope's standard deviation
// per unit of noise.
struct Slope {
  double value = 0.0;
  double per_noise = 0.0;
};
Slope slope(const Run& run, std::size_t from, const std::vector<double>& values) {
  const std::size_t n = values.size();
  double mean_t = 0.0, mean_v = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    mean_t += run.navigation[from + k].t;
    mean_v += values[k];
  }
  mean_t /= static_cast<double>(n);
  mean_v /= static_cast<double>(n);
  double stt = 0.0, stv = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double dt = run.navigation[from + k].t - mean_t;
    stt += dt * dt;
    stv += dt * (values[k] - mean_v);
  }
  return {stt > 0.0 ? stv / stt : 0.0, stt > 0.0 ? 1.0 / std::sqrt(stt) : 0.0};
}

struct Counted {
  std::optional<std::string> first;
  std::size_t count = 0;
  void add(std::string message) {
    if (!first) first = std::move(message);
    ++count;
  }
};

void report(std::vector<Finding>& findings, Severity severity, const Counted& c) {
  if (!c.first) return;
  findings.push_back({severity, c.count == 1 ? *c.first
                                             : fmt::format("{} (and {} more like it)", *c.first,
                                                           c.count - 1)});
}

// Each stream's samples: finite and strictly later than the one before.
template <typename Sample, typename Values>
void check_stream(const Run& run, const std::vector<Sample>& samples, std::string_view stream,
                  Values values, std::vector<Finding>& findings) {
  Counted not_finite, repeated, out_of_order;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    const auto [names, data] = values(s);
    for (std::size_t c = 0; c < data.size(); ++c)
      if (!std::isfinite(data[c]))
        not_finite.add(fmt::format("{}: {} {} is {}; expected a finite number",
                                   describe(run, s.where, s.t), stream, names[c], data[c]));
    if (!std::isfinite(s.t)) {
      not_finite.add(fmt::format("{}: {} time is not finite", describe(run, s.where, s.t), stream));
    } else if (k > 0 && s.t == samples[k - 1].t) {
      repeated.add(fmt::format("{}: {} timestamp repeats the previous sample's", 
                               describe(run, s.where, s.t), stream));
    } else if (k > 0 && s.t < samples[k - 1].t) {
      out_of_order.add(fmt::format("{}: {} timestamps out of order: {:.6f} s after {:.6f} s",
                                   describe(run, s.where, s.t), stream, s.t, samples[k - 1].t));
    }
  }
  report(findings, Severity::error, not_finite);
  report(findings, Severity::error, repeated);
  report(findings, Severity::error, out_of_order);
}

}  // namespace

std::string_view segment_name(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::still: return "still";
    case SegmentKind::firing: return "firing";
    case SegmentKind::coasting: return "coasting";
  }
  return "?";
}

RunKind classify(const Run& run) {
  std::optional<RunKind> kind;
  const DriveStep* kind_step = nullptr;
  for (const auto& step : run.drive) {
    const bool x = std::abs(step.x) > no_drive;
    const bool y = std::abs(step.y) > no_drive;
    const bool turn = std::abs(step.turn) > no_drive;
    if (!x && !y && !turn) continue;
    if (static_cast<int>(x) + static_cast<int>(y) + static_cast<int>(turn) > 1)
      throw InputError(fmt::format(
          "{}: fires x {:g}, y {:g}, turn {:g} at once; an ACE run is a pure rotation or a pure "
          "translation along one body axis",
          describe(run, step.where, step.t), step.x, step.y, step.turn));
    const RunKind this_kind =
        turn ? RunKind::rotation : (x ? RunKind::translation_x : RunKind::translation_y);
    if (kind && *kind != this_kind)
      throw InputError(fmt::format("{}: a {} firing in a run that began as a {} (at t = {:.4f} s); "
                                   "an ACE run has one kind of firing",
                                   describe(run, step.where, step.t), kind_name(this_kind),
                                   kind_name(*kind), kind_step->t));
    kind = this_kind;
    if (!kind_step) kind_step = &step;
  }
  if (!kind)
    throw InputError(fmt::format("run '{}' ({}): no thruster fires; expected one rotation or "
                                 "translation firing",
                                 run.name, run.source));
  return *kind;
}

double navigation_noise(const Run& run, RunKind kind, double begin, double end) {
  const auto [from, to] = fixes_between(run, begin, end);
  if (to < from + 3) return nan;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = from + 1; k < to; ++k) {
    const auto& a = run.navigation[k - 1];
    const auto& b = run.navigation[k];
    if (kind == RunKind::rotation) {
      sum += std::pow(wrapped(b.heading - a.heading), 2);
      ++n;
    } else {
      sum += std::pow(b.x - a.x, 2) + std::pow(b.y - a.y, 2);
      n += 2;
    }
  }
  // Differences of white noise have twice its variance.
  return std::sqrt(sum / static_cast<double>(n) / 2.0);
}

double stop_time(const Run& run, RunKind kind, double after, double until, double noise,
                 const SegmentOptions& options) {
  const auto [from, to] = fixes_between(run, after, until);
  const bool rotation = kind == RunKind::rotation;
  const auto headings = rotation ? unwrapped_headings(run, from, to) : std::vector<double>{};
  std::vector<double> xs, ys;
  for (std::size_t start = from; start < to; ++start) {
    const double window_end = run.navigation[start].t + options.stop_window;
    if (window_end > until) break;
    std::size_t end = start;
    while (end < to && run.navigation[end].t <= window_end) ++end;
    if (end < start + 3) continue;
    bool stopped = true;
    if (rotation) {
      const std::vector<double> window(headings.begin() + static_cast<long>(start - from),
                                       headings.begin() + static_cast<long>(end - from));
      const Slope s = slope(run, start, window);
      stopped = std::abs(s.value) <= options.stop_sigmas * noise * s.per_noise;
    } else {
      xs.clear();
      ys.clear();
      for (std::size_t k = start; k < end; ++k) {
        xs.push_back(run.navigation[k].x);
        ys.push_back(run.navigation[k].y);
      }
      const Slope sx = slope(run, start, xs);
      const Slope sy = slope(run, start, ys);
      stopped = std::hypot(sx.value, sy.value) <= options.stop_sigmas * noise * sx.per_noise;
    }
    // The window's end: the rate has come down within it, and a still segment must be still.
    if (stopped) return run.navigation[end - 1].t;
  }
  return nan;
}

std::vector<Segment> segment(const Run& run, RunKind kind, const SegmentOptions& options) {
  if (run.inertial.empty()) return {};
  const double begin = run.inertial.front().t;
  const double end = run.inertial.back().t;
  const auto firings = firings_of(run, kind, end);
  std::vector<Segment> out;
  if (firings.empty()) return {{SegmentKind::still, begin, end}};
  const double noise = navigation_noise(run, kind, begin, firings.front().on);
  double t = begin;
  for (std::size_t k = 0; k < firings.size(); ++k) {
    const auto& f = firings[k];
    if (f.on > t) out.push_back({SegmentKind::still, t, f.on});
    if (!out.empty() && out.back().kind == SegmentKind::firing && out.back().end == f.on) {
      out.back().end = f.off;
    } else {
      out.push_back({SegmentKind::firing, f.on, f.off});
    }
    t = f.off;
    const double next = k + 1 < firings.size() ? firings[k + 1].on : end;
    if (next <= t) continue;
    const double stop = std::isfinite(noise) ? stop_time(run, kind, t, next, noise, options) : nan;
    const double coast_end = std::isfinite(stop) ? std::max(stop, t) : next;
    if (coast_end > t) out.push_back({SegmentKind::coasting, t, coast_end});
    t = coast_end;
  }
  if (end > t) out.push_back({SegmentKind::still, t, end});
  return out;
}

CheckedRun check_run(const Run& run, const SegmentOptions& options,
                     std::vector<Finding>& findings) {
  CheckedRun checked;
  const std::size_t errors_before = static_cast<std::size_t>(
      std::count_if(findings.begin(), findings.end(),
                    [](const Finding& f) { return f.severity == Severity::error; }));
  const auto error = [&](std::string message) {
    findings.push_back({Severity::error, std::move(message)});
  };
  const auto excluded = [&](std::string message) {
    findings.push_back({Severity::warning, fmt::format("{}; the run is left out", message)});
  };
  const auto run_name = fmt::format("run '{}' ({})", run.name, run.source);

  if (run.inertial.empty())
    error(fmt::format("{}: no inertial samples; expected gyro, accel_x and accel_y", run_name));
  if (run.navigation.empty())
    error(fmt::format("{}: no navigation fixes; expected nav x, y and heading", run_name));
  check_stream(run, run.inertial, "inertial", [](const InertialSample& s) {
    static constexpr std::array<std::string_view, 3> names{"gyro", "accel_x", "accel_y"};
    return std::pair{names, std::array<double, 3>{s.raw[0], s.raw[1], s.raw[2]}};
  }, findings);
  check_stream(run, run.navigation, "navigation", [](const NavigationFix& s) {
    static constexpr std::array<std::string_view, 3> names{"x", "y", "heading"};
    return std::pair{names, std::array<double, 3>{s.x, s.y, s.heading}};
  }, findings);
  check_stream(run, run.drive, "drive", [](const DriveStep& s) {
    static constexpr std::array<std::string_view, 3> names{"x", "y", "turn"};
    return std::pair{names, std::array<double, 3>{s.x, s.y, s.turn}};
  }, findings);
  try {
    checked.kind = classify(run);
  } catch (const InputError& e) {
    error(e.what());
  }
  const auto errors_now = static_cast<std::size_t>(
      std::count_if(findings.begin(), findings.end(),
                    [](const Finding& f) { return f.severity == Severity::error; }));
  if (errors_now > errors_before) return checked;

  Counted saturated;
  for (const auto& s : run.inertial)
    for (std::size_t c = 0; c < channel_count; ++c)
      if (std::abs(s.raw[c]) >= saturated_counts)
        saturated.add(fmt::format("{}: {} reads {:g}, the converter's limit: the fit takes it "
                                  "as it is, which it is not",
                                  describe(run, s.where, s.t), channel_name(c), s.raw[c]));
  report(findings, Severity::warning, saturated);

  checked.segments = segment(run, checked.kind, options);
  const auto firings = firings_of(run, checked.kind, run.inertial.back().t);
  const double first_on = firings.front().on;
  const double begin = run.inertial.front().t;
  if (first_on < begin) {
    excluded(fmt::format("{}: fires at t = {:.4f} s, before its first inertial sample "
                         "(t = {:.4f} s): no still period before the firing",
                         run_name, first_on, begin));
    return checked;
  }
  if (first_on - begin < options.min_still) {
    excluded(fmt::format("{}: too short: {:.3f} s of still before the firing at t = {:.4f} s "
                         "(inertial sample {}); expected at least {:.3f} s",
                         run_name, first_on - begin, first_on, run.inertial.front().where,
                         options.min_still));
    return checked;
  }
  if (!std::isfinite(navigation_noise(run, checked.kind, begin, first_on))) {
    excluded(fmt::format("{}: fewer than 3 navigation fixes before the firing at t = {:.4f} s: "
                         "the navigation's noise cannot be measured",
                         run_name, first_on));
    return checked;
  }
  const auto& last = checked.segments.back();
  if (last.kind != SegmentKind::still || last.end - last.begin < options.min_still) {
    const double at_rest = last.kind == SegmentKind::still ? last.end - last.begin : 0.0;
    excluded(fmt::format("{}: too short: the base {} before the run's last sample at t = {:.4f} s "
                         "({} {}); expected at least {:.3f} s at rest after it stops",
                         run_name,
                         at_rest > 0.0 ? fmt::format("is at rest only {:.3f} s", at_rest)
                                       : std::string("is still moving"),
                         run.inertial.back().t, run.where, run.inertial.back().where,
                         options.min_still));
    return checked;
  }
  if (checked.kind != RunKind::rotation) {
    const auto h = unwrapped_headings(run, 0, run.navigation.size());
    const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
    if (*hi - *lo > max_turn_in_translation)
      findings.push_back(
          {Severity::warning,
           fmt::format("{}: the base turns by {:.2f} degrees during this translation: the c.g. is "
                       "off the thrusters' axis (report ch. 4.4 a: balance it); the fit takes the "
                       "heading as constant",
                       run_name, (*hi - *lo) * 180.0 / pi)});
  }
  checked.usable = true;
  return checked;
}

}  // namespace flatfloor::calib
