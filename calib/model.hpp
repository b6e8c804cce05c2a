#pragma once
// The calibration's model of one run (private to calib/; docs/calibration.md, "The model"),
// templated on the scalar so that Ceres differentiates it (ceres::Jet) and the fit's reports
// evaluate it (double).
//
// A run is one degree of freedom: the turn angle of a rotation, or the displacement along the
// body axis of a translation (whose heading stays put). Its drive is piecewise constant, known
// from the firing record up to the parameters: n thrusters at full thrust until `drop_after`
// seconds into a burst, then at `drop_factor` of it; a translation also feels the floor tilt's
// component along its axis. Kinetic (Coulomb) friction decelerates it while it moves and holds
// it once it stops unless the drive beats the friction. Between breakpoints the motion is a
// parabola, so the state at any instant is exact, and a bin's mean rate or acceleration is a
// difference of states over the bin: no integration error, and the derivatives with respect to
// the drop time and the stopping time come out of the same closed forms.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <ceres/jet.h>

#include "drive.hpp"
#include "flatfloor/calib/fit.hpp"

namespace flatfloor::calib::model {

// Parameter blocks: sensor (scale, offset per channel), thrust (x, y, turn), drop (after,
// factor), friction (translation, rotation), tilt (floor x, y); and per run: the along-axis
// position at the start (translations), the heading at the start, and the accelerometers' bias
// in this run (body x, y) relative to the offsets.
constexpr int sensor_size = 6;
constexpr int thrust_size = 3;
constexpr int drop_size = 2;
constexpr int friction_size = 2;
constexpr int tilt_size = 2;
constexpr int own_size = 4;
constexpr std::size_t block_start[] = {0, 6, 9, 11, 13, 15};

struct Bin {
  std::uint32_t a = 0, b = 0;  // query indices: the bin's samples cover (t_a, t_b]
  double width = 0.0;          // t_b - t_a
  double begin = 0.0, end = 0.0;  // s, for the reports
  SegmentKind kind = SegmentKind::still;
  double samples = 0.0;
  std::array<double, channel_count> raw{};     // mean counts
  std::array<double, channel_count> weight{};  // 1 / (standard deviation of the mean), 1/counts
};

struct Fix {
  std::uint32_t query = 0;
  double t = 0.0;
  Eigen::Vector2d position{0.0, 0.0};
  double heading = 0.0;
  double weight_along = 0.0;    // 1/m
  double weight_heading = 0.0;  // 1/rad
};

struct RunData {
  RunKind kind = RunKind::rotation;
  std::vector<Firing> firings;
  std::vector<double> query;  // ascending times where the state is needed
  std::vector<Bin> bins;
  std::vector<Fix> fixes;
  Eigen::Vector2d reference{0.0, 0.0};  // translations: along-axis positions are measured from it

  // A row per weighted channel of a bin (none in the navigation stage, inertial false), one or two
  // per fix. A row held at zero would still be evaluated and eliminated: in the navigation stage
  // that was most of its work.
  int residual_count(bool inertial) const {
    std::size_t rows = (kind == RunKind::rotation ? 1 : 2) * fixes.size();
    if (inertial)
      for (const Bin& b : bins)
        rows += static_cast<std::size_t>(std::count_if(b.weight.begin(), b.weight.end(),
                                                       [](double w) { return w != 0.0; }));
    return static_cast<int>(rows);
  }
};

struct Settings {
  Loss loss = Loss::huber;
  double loss_scale = 2.0;
  bool inertial = true;  // false: only the navigation residuals (the first stage)
};

inline double value_of(double x) { return x; }
template <typename T, int N>
double value_of(const ceres::Jet<T, N>& x) {
  return x.a;
}

// The robust loss applied inside the residual: minimizing sum r'^2 with r' = r w(r^2) minimizes
// sum rho(r^2). A run's residuals are one Ceres residual block (they share one trajectory),
// and Ceres' LossFunction would act on the block's whole norm.
template <typename T>
T robust(const T& r, const Settings& s) {
  using std::log1p;
  using std::sqrt;
  const T r2 = r * r;
  const double d2 = s.loss_scale * s.loss_scale;
  switch (s.loss) {
    case Loss::none: return r;
    case Loss::huber:
      if (value_of(r2) <= d2) return r;
      return r * sqrt((2.0 * s.loss_scale * sqrt(r2) - d2) / r2);
    case Loss::cauchy:
      if (value_of(r2) < 1e-12 * d2) return r;
      return r * sqrt(d2 * log1p(r2 / d2) / r2);
  }
  return r;
}

// One degree of freedom under a constant drive and kinetic friction `mu`, for `dt` seconds.
template <typename T>
void advance(T& x, T& v, const T& drive, const T& mu, T dt) {
  for (int pass = 0; pass < 3 && value_of(dt) > 0.0; ++pass) {
    if (value_of(v) == 0.0) {
      if (std::abs(value_of(drive)) <= value_of(mu)) return;  // held: friction beats the drive
      const T a = value_of(drive) > 0.0 ? drive - mu : drive + mu;
      x += 0.5 * a * dt * dt;
      v += a * dt;
      return;  // moving with the drive, it cannot stop before the drive changes
    }
    const T a = value_of(v) > 0.0 ? drive - mu : drive + mu;
    if (value_of(a) * value_of(v) < 0.0) {
      const T stop = -v / a;
      if (value_of(stop) <= value_of(dt)) {
        x += 0.5 * v * stop;
        v = T(0.0);
        dt -= stop;
        continue;
      }
    }
    x += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
    return;
  }
}

// The modelled truth of a run: per bin the mean yaw rate and the mean body-frame specific force
// (SI), per fix the heading and, for translations, the along-axis position. An accelerometer
// senses the specific force: the kinematic acceleration less the floor's slope times g, so at
// rest it reads minus the tilt, turned into the body.
template <typename T>
struct Signals {
  std::vector<std::array<T, channel_count>> bins;  // empty unless asked for
  std::vector<T> heading;
  std::vector<T> along;
  // The drive's breakpoints (from `time` on the drive is `drive`) and the state at each query
  // time: kept here so that a Signals used again allocates nothing once it has grown.
  struct Break {
    T time;
    T drive;
  };
  std::vector<Break> breaks;
  std::vector<T> position, rate;
};

template <typename T>
void signals(const RunData& run, const T* thrust, const T* drop, const T* friction, const T* tilt,
             const T* own, Signals<T>& out, bool with_bins = true) {
  using std::cos;
  using std::sin;
  const bool rotation = run.kind == RunKind::rotation;
  const T& h0 = own[1];
  // The body axes in the floor frame at the start (a translation keeps them).
  const T cx = cos(h0), sx = sin(h0);
  const T gx = tilt[0] * cx + tilt[1] * sx;   // tilt along body x
  const T gy = -tilt[0] * sx + tilt[1] * cx;  // ... along body y
  T unit, mu, extra;
  if (rotation) {
    unit = thrust[2];
    mu = friction[1];
    extra = T(0.0);
  } else {
    const bool along_x = run.kind == RunKind::translation_x;
    unit = along_x ? thrust[0] : thrust[1];
    mu = friction[0];
    extra = along_x ? gx : gy;
  }

  auto& breaks = out.breaks;
  breaks.clear();
  for (std::size_t k = 0; k < run.firings.size(); ++k) {
    const Firing& f = run.firings[k];
    const T full = extra + f.units * unit;
    const T dropped = extra + f.units * unit * drop[1];
    const T drop_at = f.burst + drop[0];
    if (value_of(drop_at) <= f.on) {
      breaks.push_back({T(f.on), dropped});
    } else if (value_of(drop_at) >= f.off) {
      breaks.push_back({T(f.on), full});
    } else {
      breaks.push_back({T(f.on), full});
      breaks.push_back({drop_at, dropped});
    }
    const bool next_follows = k + 1 < run.firings.size() && run.firings[k + 1].on == f.off;
    if (!next_follows) breaks.push_back({T(f.off), extra});
  }

  auto& position = out.position;
  auto& rate = out.rate;
  position.resize(run.query.size());
  rate.resize(run.query.size());
  T x(0.0), v(0.0), drive = extra;
  T now(run.query.empty() ? 0.0 : run.query.front());
  std::size_t next = 0;
  for (std::size_t q = 0; q < run.query.size(); ++q) {
    const double t = run.query[q];
    while (next < breaks.size() && value_of(breaks[next].time) <= t) {
      advance(x, v, drive, mu, breaks[next].time - now);
      now = breaks[next].time;
      drive = breaks[next].drive;
      ++next;
    }
    advance(x, v, drive, mu, T(t) - now);
    now = T(t);
    position[q] = x;
    rate[q] = v;
  }

  out.bins.resize(with_bins ? run.bins.size() : 0);
  for (std::size_t k = 0; k < out.bins.size(); ++k) {
    const Bin& b = run.bins[k];
    auto& s = out.bins[k];
    if (rotation) {
      s[gyro] = (position[b.b] - position[b.a]) / b.width;
      // The heading at the bin's middle: the tilt turns through the body as the base turns.
      const T h = h0 + 0.5 * (position[b.a] + position[b.b]);
      const T c = cos(h), sn = sin(h);
      s[accel_x] = -(tilt[0] * c + tilt[1] * sn);
      s[accel_y] = -(-tilt[0] * sn + tilt[1] * c);
    } else {
      s[gyro] = T(0.0);
      const T along = (rate[b.b] - rate[b.a]) / b.width;
      if (run.kind == RunKind::translation_x) {
        s[accel_x] = along - gx;
        s[accel_y] = -gy;
      } else {
        s[accel_x] = -gx;
        s[accel_y] = along - gy;
      }
    }
  }
  out.heading.resize(run.fixes.size());
  out.along.resize(rotation ? 0 : run.fixes.size());
  for (std::size_t k = 0; k < run.fixes.size(); ++k) {
    const std::uint32_t q = run.fixes[k].query;
    out.heading[k] = rotation ? h0 + position[q] : h0;
    if (!rotation) out.along[k] = own[0] + position[q];
  }
}

// The along-axis position of a fix, measured from the run's reference along the body axis.
template <typename T>
T measured_along(const RunData& run, const Fix& fix, const T& h0) {
  using std::cos;
  using std::sin;
  const Eigen::Vector2d d = fix.position - run.reference;
  return run.kind == RunKind::translation_x ? d.x() * cos(h0) + d.y() * sin(h0)
                                            : -d.x() * sin(h0) + d.y() * cos(h0);
}

// The measured heading less the modelled, wrapped to (-pi, pi].
template <typename T>
T heading_error(double measured, const T& modelled) {
  constexpr double turn = 2.0 * std::numbers::pi;
  const double k = std::round((measured - value_of(modelled)) / turn);
  return (measured - k * turn) - modelled;
}

// Raw counts a channel reads for `truth`: (truth + bias - offset) / scale.
template <typename T>
T raw_counts(const T* sensor, std::size_t channel, const T& truth, const T& bias) {
  return (truth + bias - sensor[2 * channel + 1]) / sensor[2 * channel];
}

// Every residual of one run, normalized by its standard deviation and robustified.
struct RunCost {
  const RunData* run;
  Settings settings;

  template <typename T>
  bool operator()(const T* sensor, const T* thrust, const T* drop, const T* friction,
                  const T* tilt, const T* own, T* residual) const {
    // One per thread and scalar type: each evaluation reuses its storage (Ceres evaluates a
    // residual block on one thread at a time; the jackknife's fits run on threads of their own).
    thread_local Signals<T> s;
    signals(*run, thrust, drop, friction, tilt, own, s, settings.inertial);
    std::size_t r = 0;
    for (std::size_t k = 0; k < s.bins.size(); ++k) {
      const Bin& b = run->bins[k];
      const T bias[channel_count] = {T(0.0), own[2], own[3]};
      for (std::size_t c = 0; c < channel_count; ++c) {
        if (b.weight[c] == 0.0) continue;
        const T e = (raw_counts(sensor, c, s.bins[k][c], bias[c]) - b.raw[c]) * b.weight[c];
        residual[r++] = robust(e, settings);
      }
    }
    for (std::size_t k = 0; k < run->fixes.size(); ++k) {
      const Fix& f = run->fixes[k];
      if (run->kind != RunKind::rotation) {
        const T e = (measured_along(*run, f, own[1]) - s.along[k]) * f.weight_along;
        residual[r++] = robust(e, settings);
      }
      residual[r++] = robust(heading_error(f.heading, s.heading[k]) * f.weight_heading, settings);
    }
    return true;
  }
};

}  // namespace flatfloor::calib::model
