// The fit's stages (docs/calibration.md, "How the fit runs"): measure the noise on the still
// segments, guess from the navigation alone, fit the motion to the navigation, regress the sensors
// on the modelled motion, fit everything, reweight (vibration, bias drift) and refit; then the
// covariance and the jackknife.

#include "flatfloor/calib/fit.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <mutex>
#include <optional>
#include <thread>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "drive.hpp"
#include "model.hpp"

namespace flatfloor::calib {
namespace {

using Clock = std::chrono::steady_clock;
using model::RunData;
using Vector = std::array<double, parameter_count>;
using Mask = std::array<bool, parameter_count>;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double pi = std::numbers::pi;

constexpr std::size_t at(Parameter p) { return static_cast<std::size_t>(p); }

// Still-segment noise and the weights derived from it.
struct Noise {
  std::array<double, channel_count> inertial{};  // counts per sample
  double position = 0.0;                         // m per fix
  double heading = 0.0;                          // rad per fix
  // Scatter of each segment kind relative to still, per channel (vibration while firing).
  std::array<std::array<double, 3>, channel_count> factor{};
  std::array<double, 2> bias_sigma{};  // m/s^2: spread of the per-run accelerometer biases
};

struct Prepared {
  std::size_t input = 0;  // index among the fit's input runs
  RunData data;
  std::array<double, model::own_size> own{};
  std::vector<double> still_headings;  // rad: the mean heading of each still segment
  double longest_burst = 0.0;          // s
};

std::size_t kind_index(SegmentKind k) { return static_cast<std::size_t>(k); }

double median(std::vector<double> v) {
  if (v.empty()) return nan;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double circular_mean(const std::vector<double>& angles) {
  double c = 0.0, s = 0.0;
  for (const double a : angles) {
    c += std::cos(a);
    s += std::sin(a);
  }
  return std::atan2(s, c);
}

double circular_distance(double a, double b) { return std::abs(std::remainder(a - b, 2.0 * pi)); }

// The run as the model sees it: inertial bins within segments, the query times, the fixes.
Prepared prepare(const Run& run, const CheckedRun& checked, std::size_t input,
                 const FitOptions& options) {
  Prepared p;
  p.input = input;
  RunData& d = p.data;
  d.kind = checked.kind;
  const auto& samples = run.inertial;
  d.firings = firings_of(run, d.kind, samples.back().t);
  for (const auto& f : d.firings) p.longest_burst = std::max(p.longest_burst, f.off - f.burst);

  std::vector<double> gaps;
  for (std::size_t k = 1; k < samples.size(); ++k) gaps.push_back(samples[k].t - samples[k - 1].t);
  const double period = gaps.empty() ? options.bin_width : median(gaps);
  const auto per_bin = static_cast<std::size_t>(
      std::max(1.0, std::round(options.bin_width / period)));

  std::vector<double> times;
  std::size_t k = 0;
  for (std::size_t s = 0; s < checked.segments.size(); ++s) {
    const auto& seg = checked.segments[s];
    const bool last = s + 1 == checked.segments.size();
    std::size_t end = k;
    while (end < samples.size() && (samples[end].t < seg.end || last)) ++end;
    // A gap (readings missed in a late cycle: their samples are lost) ends a bin: the sample
    // after it is the mean over its own interval, not over the gap.
    const auto after_gap = [&](std::size_t i) {
      return i == 0 || samples[i].t - samples[i - 1].t > 1.5 * period;
    };
    while (k < end) {
      std::size_t stretch = k + 1;
      while (stretch < end && !after_gap(stretch)) ++stretch;
      const std::size_t n = stretch - k;
      const std::size_t count = (n + per_bin - 1) / per_bin;
      for (std::size_t b = 0; b < count; ++b) {
        const std::size_t k1 = k + b * n / count;
        const std::size_t k2 = k + (b + 1) * n / count - 1;
        model::Bin bin;
        bin.kind = seg.kind;
        bin.samples = static_cast<double>(k2 - k1 + 1);
        for (std::size_t i = k1; i <= k2; ++i)
          for (std::size_t c = 0; c < channel_count; ++c) bin.raw[c] += samples[i].raw[c];
        for (auto& r : bin.raw) r /= bin.samples;
        const double ta = after_gap(k1) ? samples[k1].t - period : samples[k1 - 1].t;
        const double tb = samples[k2].t;
        bin.width = tb - ta;
        bin.begin = ta;
        bin.end = tb;
        d.bins.push_back(bin);
        times.insert(times.end(), {ta, tb});
      }
      k = stretch;
    }
  }
  const double first =
      times.empty() ? samples.front().t : *std::min_element(times.begin(), times.end());
  for (const auto& f : run.navigation) {
    if (f.t < first) continue;
    model::Fix fix;
    fix.t = f.t;
    fix.position = {f.x, f.y};
    fix.heading = f.heading;
    d.fixes.push_back(fix);
    times.push_back(f.t);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  d.query = times;
  const auto index = [&](double t) {
    const auto at = std::lower_bound(times.begin(), times.end(), t);
    return static_cast<std::uint32_t>(at - times.begin());
  };
  for (auto& bin : d.bins) {
    bin.a = index(bin.begin);
    bin.b = index(bin.end);
  }
  for (auto& f : d.fixes) f.query = index(f.t);

  // The heading and position at rest before the firing start the guesses and the reference.
  const auto& first_still = checked.segments.front();
  std::vector<double> headings;
  Eigen::Vector2d sum{0.0, 0.0};
  for (const auto& f : run.navigation)
    if (f.t >= first_still.begin && f.t < first_still.end) {
      headings.push_back(f.heading);
      sum += Eigen::Vector2d(f.x, f.y);
    }
  d.reference = sum / static_cast<double>(std::max<std::size_t>(headings.size(), 1));
  p.own = {0.0, circular_mean(headings), 0.0, 0.0};
  for (const auto& seg : checked.segments) {
    if (seg.kind != SegmentKind::still) continue;
    std::vector<double> h;
    for (const auto& f : run.navigation)
      if (f.t >= seg.begin && f.t < seg.end) h.push_back(f.heading);
    if (!h.empty()) p.still_headings.push_back(circular_mean(h));
  }
  return p;
}

// Noise per sample on the still segments: differences of successive samples within a segment
// (insensitive to a slowly drifting bias and to the tilt's offset), floored at the converter's
// quantization.
Noise measure_noise(const std::vector<const Run*>& runs,
                    const std::vector<const CheckedRun*>& checked) {
  std::array<double, channel_count> sum{};
  double n_inertial = 0.0, sum_position = 0.0, n_position = 0.0, sum_heading = 0.0, n_heading = 0.0;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const Run& run = *runs[r];
    for (const auto& seg : checked[r]->segments) {
      if (seg.kind != SegmentKind::still) continue;
      const InertialSample* previous = nullptr;
      for (const auto& s : run.inertial) {
        if (s.t < seg.begin || s.t >= seg.end) continue;
        if (previous) {
          for (std::size_t c = 0; c < channel_count; ++c)
            sum[c] += std::pow(s.raw[c] - previous->raw[c], 2);
          n_inertial += 1.0;
        }
        previous = &s;
      }
      const NavigationFix* last = nullptr;
      for (const auto& f : run.navigation) {
        if (f.t < seg.begin || f.t >= seg.end) continue;
        if (last) {
          sum_position += std::pow(f.x - last->x, 2) + std::pow(f.y - last->y, 2);
          n_position += 2.0;
          sum_heading += std::pow(std::remainder(f.heading - last->heading, 2.0 * pi), 2);
          n_heading += 1.0;
        }
        last = &f;
      }
    }
  }
  Noise noise;
  const double quantization = 1.0 / std::sqrt(12.0);
  for (std::size_t c = 0; c < channel_count; ++c)
    noise.inertial[c] = std::max(quantization, std::sqrt(sum[c] / std::max(n_inertial, 1.0) / 2.0));
  noise.position = std::sqrt(sum_position / std::max(n_position, 1.0) / 2.0);
  noise.heading = std::sqrt(sum_heading / std::max(n_heading, 1.0) / 2.0);
  // A perfect navigation (synthetic data without noise) still needs a finite weight.
  noise.position = std::max(noise.position, 1e-6);
  noise.heading = std::max(noise.heading, 1e-7);
  for (auto& f : noise.factor) f = {1.0, 1.0, 1.0};
  return noise;
}

void apply_weights(Prepared& p, const Noise& noise, const std::array<bool, channel_count>& used) {
  const bool rotation = p.data.kind == RunKind::rotation;
  const std::size_t perpendicular = p.data.kind == RunKind::translation_x ? accel_y : accel_x;
  for (auto& b : p.data.bins)
    for (std::size_t c = 0; c < channel_count; ++c) {
      // A translation's tilt across its axis is balanced by friction that turns with the motion:
      // the model does not describe the perpendicular accelerometer while the base moves.
      const bool modelled = rotation || c != perpendicular || b.kind == SegmentKind::still;
      const double sigma = noise.inertial[c] * noise.factor[c][kind_index(b.kind)];
      b.weight[c] = used[c] && modelled ? std::sqrt(b.samples) / sigma : 0.0;
    }
  for (auto& f : p.data.fixes) {
    f.weight_along = rotation ? 0.0 : 1.0 / noise.position;
    f.weight_heading = 1.0 / noise.heading;
  }
}

// What a set of runs can determine.
struct Support {
  bool rotation = false, translation_x = false, translation_y = false;
  double longest_burst = 0.0;
  double heading_spread = 0.0;  // rad
};

Support support_of(const std::vector<Prepared*>& runs) {
  Support s;
  std::vector<double> headings;
  for (const Prepared* p : runs) {
    s.rotation |= p->data.kind == RunKind::rotation;
    s.translation_x |= p->data.kind == RunKind::translation_x;
    s.translation_y |= p->data.kind == RunKind::translation_y;
    s.longest_burst = std::max(s.longest_burst, p->longest_burst);
    headings.insert(headings.end(), p->still_headings.begin(), p->still_headings.end());
  }
  for (std::size_t i = 0; i < headings.size(); ++i)
    for (std::size_t j = i + 1; j < headings.size(); ++j)
      s.heading_spread = std::max(s.heading_spread, circular_distance(headings[i], headings[j]));
  return s;
}

constexpr double drop_after_guess = 0.5;  // s: the report's "approximately 1/2 seconds"

Mask free_parameters(const Support& s, const FitOptions& o) {
  Mask m{};
  const auto set = [&](Parameter p, bool v) { m[at(p)] = v; };
  const auto prior = [&](std::size_t c) { return o.prior_scale[c] != 0.0; };
  set(Parameter::gyro_scale, s.rotation);
  set(Parameter::gyro_offset, s.rotation || prior(gyro));
  set(Parameter::accel_x_scale, s.translation_x);
  set(Parameter::accel_x_offset, s.translation_x || prior(accel_x));
  set(Parameter::accel_y_scale, s.translation_y);
  set(Parameter::accel_y_offset, s.translation_y || prior(accel_y));
  set(Parameter::thrust_x, s.translation_x);
  set(Parameter::thrust_y, s.translation_y);
  set(Parameter::thrust_turn, s.rotation);
  const bool drop = s.longest_burst >= drop_after_guess + o.min_firing_past_drop;
  set(Parameter::drop_after, drop);
  set(Parameter::drop_factor, drop);
  set(Parameter::friction_translation, s.translation_x || s.translation_y);
  set(Parameter::friction_rotation, s.rotation);
  const bool tilt = s.heading_spread >= o.min_heading_spread &&
                    (m[at(Parameter::accel_x_offset)] || m[at(Parameter::accel_y_offset)]);
  set(Parameter::tilt_x, tilt);
  set(Parameter::tilt_y, tilt);
  return m;
}

std::array<bool, channel_count> channels_used(const Mask& m) {
  return {m[at(Parameter::gyro_offset)], m[at(Parameter::accel_x_offset)],
          m[at(Parameter::accel_y_offset)]};
}

std::vector<std::string> mask_warnings(const Support& s, const Mask& m, const FitOptions& o) {
  std::vector<std::string> w;
  if (!s.rotation)
    w.push_back("no usable rotation run: gyro_scale, thrust_turn and friction_rotation are not "
                "fitted (an ACE rotation run gives them)");
  if (!s.translation_x)
    w.push_back("no usable translation_x run: accel_x_scale and thrust_x are not fitted");
  if (!s.translation_y)
    w.push_back("no usable translation_y run: accel_y_scale and thrust_y are not fitted");
  if (!s.translation_x && !s.translation_y)
    w.push_back("no usable translation run: friction_translation is not fitted");
  for (std::size_t c = 0; c < channel_count; ++c)
    if (!channels_used(m)[c])
      w.push_back(fmt::format("{}: neither a run that calibrates its scale nor a prior scale "
                              "(--vehicle's SNRC): its offset is not fitted either",
                              channel_name(c)));
  if (!m[at(Parameter::drop_after)])
    w.push_back(fmt::format("no firing lasts {:.2f} s or more: the thrust drop is not fitted "
                            "(drop_factor held at 1)",
                            drop_after_guess + o.min_firing_past_drop));
  if (!m[at(Parameter::tilt_x)] &&
      (m[at(Parameter::accel_x_offset)] || m[at(Parameter::accel_y_offset)]))
    w.push_back(fmt::format(
        "the still segments' headings span only {:.1f} degrees (at least {:.1f} needed): the floor "
        "tilt cannot be told from the accelerometers' offsets; tilt held at 0 and the offsets "
        "report their sum with it (fly runs at other headings to separate them)",
        s.heading_spread * 180.0 / pi, o.min_heading_spread * 180.0 / pi));
  return w;
}

// First guesses from the navigation: the displacement at the end of each run's first burst gives
// a mean acceleration, the coast after it the friction.
void initial_guess(const std::vector<const Run*>& runs, std::vector<Prepared>& prepared,
                   const std::vector<const CheckedRun*>& checked, Vector& p,
                   std::vector<std::string>& warnings) {
  std::array<std::vector<double>, 3> unit, mu, drive;
  for (std::size_t r = 0; r < prepared.size(); ++r) {
    const Run& run = *runs[r];
    const Prepared& pr = prepared[r];
    const RunData& d = pr.data;
    const auto& first = d.firings.front();
    double off = first.off;
    for (const auto& f : d.firings)
      if (f.burst == first.burst) off = f.off;
    const double duration = off - first.burst;
    const bool rotation = d.kind == RunKind::rotation;
    const auto headings = unwrapped_headings(run, 0, run.navigation.size());
    // The unwrapped heading that is the run's start heading.
    const double start = headings[0] - std::remainder(headings[0] - pr.own[1], 2.0 * pi);
    const auto displacement = [&](std::size_t k) {
      if (rotation) return headings[k] - start;
      const auto& f = run.navigation[k];
      model::Fix fix;
      fix.position = {f.x, f.y};
      return model::measured_along(d, fix, pr.own[1]);
    };
    const auto mean_between = [&](double a, double b) {
      double sum = 0.0;
      int n = 0;
      for (std::size_t k = 0; k < run.navigation.size(); ++k)
        if (run.navigation[k].t >= a && run.navigation[k].t < b) {
          sum += displacement(k);
          ++n;
        }
      return n > 0 ? sum / n : nan;
    };
    const double at_off = mean_between(off - 0.15, off + 0.15);
    const auto& last = checked[r]->segments.back();
    const double at_end = mean_between(last.begin, last.end);
    const std::size_t kind = static_cast<std::size_t>(d.kind);
    const double a = 2.0 * at_off / (duration * duration);
    if (!std::isfinite(a) || a * first.units <= 0.0) {
      warnings.push_back(fmt::format("run '{}': the base does not move the way its firing pushes "
                                     "(check the firing tables' directions); left out of the first "
                                     "guesses",
                                     run.name));
      continue;
    }
    unit[kind].push_back(a / first.units);
    drive[kind].push_back(std::abs(a));
    const double speed = 2.0 * at_off / duration;
    const double coast = at_end - at_off;
    if (coast * at_off > 0.0) mu[kind].push_back(speed * speed / (2.0 * std::abs(coast)));
  }
  // Friction and the drop lower the mean acceleration: start a little above it.
  const auto guess = [&](std::size_t kind, Parameter p_unit) {
    const double u = median(unit[kind]);
    if (std::isfinite(u)) p[at(p_unit)] = 1.25 * u;
  };
  guess(static_cast<std::size_t>(RunKind::translation_x), Parameter::thrust_x);
  guess(static_cast<std::size_t>(RunKind::translation_y), Parameter::thrust_y);
  guess(static_cast<std::size_t>(RunKind::rotation), Parameter::thrust_turn);
  const auto friction = [&](std::vector<double> values, std::vector<double> drives) {
    const double typical = median(drives);
    const double m = median(std::move(values));
    if (!std::isfinite(typical)) return 0.0;
    return std::clamp(std::isfinite(m) ? m : 0.2 * typical, 0.05 * typical, 0.7 * typical);
  };
  auto mu_t = mu[1];
  mu_t.insert(mu_t.end(), mu[2].begin(), mu[2].end());
  auto drive_t = drive[1];
  drive_t.insert(drive_t.end(), drive[2].begin(), drive[2].end());
  p[at(Parameter::friction_translation)] = friction(mu_t, drive_t);
  p[at(Parameter::friction_rotation)] = friction(mu[0], drive[0]);
}

class Reporter : public ceres::IterationCallback {
 public:
  // `lock`, if given, is held around each call: solves on several threads share one callback.
  Reporter(const FitOptions& options, std::string stage, Clock::time_point start, std::mutex* lock)
      : options_(options), stage_(std::move(stage)), start_(start), lock_(lock) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (!options_.progress) return ceres::SOLVER_CONTINUE;
    std::unique_lock<std::mutex> held;
    if (lock_) held = std::unique_lock(*lock_);
    options_.progress({stage_, s.iteration, s.cost,
                       std::chrono::duration<double>(Clock::now() - start_).count()});
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const FitOptions& options_;
  std::string stage_;
  Clock::time_point start_;
  std::mutex* lock_;
};

using Own = std::array<double, model::own_size>;

// The global parameters' information with the per-run ones eliminated (FitProblem::information).
struct Information {
  Eigen::MatrixXd schur;           // tangent coordinates of the free globals, in `names` order
  std::vector<std::size_t> names;  // tangent coordinate -> parameter
  bool own_deficient = false;      // some run's own parameters are not determined
};

// Below this eigenvalue ratio (of the matrix scaled to a unit diagonal) the information is
// singular: about the square of the tolerance a rank-revealing QR of the Jacobian applies.
constexpr double rank_tolerance = 1e-14;

struct Spectrum {
  Eigen::VectorXd scale;  // the unit diagonal's scaling
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen;
};

// The eigen decomposition of a symmetric `m` scaled to a unit diagonal.
Spectrum spectrum(const Eigen::MatrixXd& m) {
  Spectrum s;
  s.scale = m.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  s.eigen.compute(s.scale.asDiagonal() * m * s.scale.asDiagonal());
  return s;
}

bool singular(const Spectrum& s) {
  const auto& values = s.eigen.eigenvalues();
  return !(values.minCoeff() > rank_tolerance * values.maxCoeff());
}

// The global parameters' covariance (ambient, Parameter order; unfitted rows zero), or nullopt
// if the information is singular.
std::optional<Eigen::MatrixXd> covariance_of(const Information& info) {
  if (info.names.empty() || info.own_deficient) return std::nullopt;
  const Spectrum s = spectrum(info.schur);
  if (singular(s)) return std::nullopt;
  const auto& values = s.eigen.eigenvalues();
  const auto& v = s.eigen.eigenvectors();
  const Eigen::MatrixXd inverse = s.scale.asDiagonal() *
                                  (v * values.cwiseInverse().asDiagonal() * v.transpose()) *
                                  s.scale.asDiagonal();
  Eigen::MatrixXd full = Eigen::MatrixXd::Zero(parameter_count, parameter_count);
  for (std::size_t i = 0; i < info.names.size(); ++i)
    for (std::size_t k = 0; k < info.names.size(); ++k)
      full(static_cast<Eigen::Index>(info.names[i]), static_cast<Eigen::Index>(info.names[k])) =
          inverse(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k));
  return full;
}

// The directions in parameter space the data does not determine: the nearly null eigenvectors
// of the information, each as its parameters with a weight over 0.2.
std::vector<std::vector<std::pair<Parameter, double>>> null_directions(const Information& info) {
  std::vector<std::vector<std::pair<Parameter, double>>> out;
  if (info.names.empty()) return out;
  const Spectrum s = spectrum(info.schur);
  const auto& values = s.eigen.eigenvalues();
  const double largest = values.maxCoeff();
  for (Eigen::Index e = 0; e < values.size(); ++e) {
    if (values(e) > 1e-10 * largest) continue;
    std::vector<std::pair<Parameter, double>> direction;
    for (Eigen::Index i = 0; i < values.size(); ++i)
      if (std::abs(s.eigen.eigenvectors()(i, e)) > 0.2)
        direction.push_back({static_cast<Parameter>(info.names[static_cast<std::size_t>(i)]),
                             s.eigen.eigenvectors()(i, e)});
    out.push_back(direction);
  }
  return out;
}

// One Ceres problem over a set of runs.
class FitProblem {
 public:
  // The runs' own parameters are theirs (Prepared::own), or `own` (one per run, in order: a
  // jackknife group's copy, so that groups can be fitted at once).
  FitProblem(const std::vector<Prepared*>& runs, Vector& p, const Mask& free, bool inertial,
             const Noise& noise, const FitOptions& options, std::vector<Own>* own = nullptr)
      : p_(p) {
    model::Settings settings;
    settings.loss = options.loss;
    settings.loss_scale = options.loss_scale;
    settings.inertial = inertial;
    const auto used = channels_used(free);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      Prepared* r = runs[i];
      double* own_block = own ? (*own)[i].data() : r->own.data();
      using Cost = ceres::AutoDiffCostFunction<model::RunCost, ceres::DYNAMIC, model::sensor_size,
                                               model::thrust_size, model::drop_size,
                                               model::friction_size, model::tilt_size,
                                               model::own_size>;
      auto* cost = new Cost(new model::RunCost{&r->data, settings}, r->data.residual_count(inertial));
      problem_.AddResidualBlock(cost, nullptr, block(0), block(1), block(2), block(3), block(4),
                                own_block);
      for (const auto& b : r->data.bins)
        for (std::size_t c = 0; c < channel_count; ++c)
          observations_ += inertial && b.weight[c] > 0.0;
      observations_ += r->data.fixes.size() * (r->data.kind == RunKind::rotation ? 1 : 2);
      std::vector<int> fixed;
      if (r->data.kind == RunKind::rotation) fixed.push_back(0);
      for (std::size_t c : {accel_x, accel_y})
        if (!inertial || !used[c]) fixed.push_back(static_cast<int>(c + 1));
      if (inertial && (used[accel_x] || used[accel_y])) {
        problem_.AddResidualBlock(
            new ceres::AutoDiffCostFunction<BiasPrior, 2, model::own_size>(
                new BiasPrior{noise.bias_sigma}),
            nullptr, own_block);
        observations_ += static_cast<std::size_t>(used[accel_x]) + used[accel_y];
      }
      problem_.SetManifold(own_block, new ceres::SubsetManifold(model::own_size, fixed));
      free_count_ += static_cast<std::size_t>(model::own_size) - fixed.size();
    }
    for (std::size_t b = 0; b < 5; ++b) {
      std::vector<int> fixed;
      for (std::size_t i = model::block_start[b]; i < model::block_start[b + 1]; ++i)
        if (!free[i] || (!inertial && (b == 0 || b == 4)))
          fixed.push_back(static_cast<int>(i - model::block_start[b]));
      const int size = static_cast<int>(model::block_start[b + 1] - model::block_start[b]);
      if (static_cast<int>(fixed.size()) == size) {
        problem_.SetParameterBlockConstant(block(b));
      } else {
        if (!fixed.empty()) problem_.SetManifold(block(b), new ceres::SubsetManifold(size, fixed));
        free_blocks_.push_back(b);
        free_count_ += static_cast<std::size_t>(size) - fixed.size();
      }
    }
    const auto bound = [&](Parameter q, double lo, double hi) {
      const std::size_t i = at(q);
      const std::size_t b = static_cast<std::size_t>(
          std::upper_bound(std::begin(model::block_start), std::end(model::block_start), i) -
          std::begin(model::block_start) - 1);
      if (problem_.IsParameterBlockConstant(block(b))) return;
      const int k = static_cast<int>(i - model::block_start[b]);
      problem_.SetParameterLowerBound(block(b), k, lo);
      problem_.SetParameterUpperBound(block(b), k, hi);
    };
    constexpr double big = std::numeric_limits<double>::max();
    bound(Parameter::thrust_x, 1e-9, big);
    bound(Parameter::thrust_y, 1e-9, big);
    bound(Parameter::thrust_turn, 1e-9, big);
    // The drop shows only if it leaves some firing after it: past that its time and size have
    // no gradient, and a fit that wandered there stayed (a constant, lower thrust).
    const double latest_drop = std::max(
        drop_after_guess, support_of(runs).longest_burst - options.min_firing_past_drop);
    auto& drop_after = p[at(Parameter::drop_after)];
    drop_after = std::min(drop_after, latest_drop);
    bound(Parameter::drop_after, 1e-3, latest_drop);
    bound(Parameter::drop_factor, 0.01, 3.0);
    bound(Parameter::friction_translation, 0.0, big);
    bound(Parameter::friction_rotation, 0.0, big);
  }

  ceres::Solver::Summary solve(const std::string& stage, const FitOptions& options,
                               Clock::time_point start, int max_iterations, int threads,
                               std::mutex* progress_lock = nullptr) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = max_iterations;
    so.num_threads = threads;
    so.function_tolerance = 1e-10;
    so.parameter_tolerance = 1e-10;
    so.gradient_tolerance = 1e-14;
    so.logging_type = ceres::SILENT;
    Reporter reporter(options, stage, start, progress_lock);
    so.callbacks.push_back(&reporter);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem_, &summary);
    return summary;
  }

  // The information matrix of the free global parameters with the per-run ones eliminated (the
  // Schur complement of J^T J), from Ceres' Jacobian at the solution. J^T J is summed row by row:
  // a row touches the globals and at most one run's own block, so nothing the size of the whole
  // problem is formed but the Jacobian itself (a sparse QR of it took a fifth of a large fit).
  Information information(const Mask& free, int threads) {
    std::vector<double*> blocks;
    for (const std::size_t b : free_blocks_) blocks.push_back(block(b));
    Information info;
    for (const std::size_t b : free_blocks_)
      for (std::size_t i = model::block_start[b]; i < model::block_start[b + 1]; ++i)
        if (free[i]) info.names.push_back(i);
    const auto g = static_cast<Eigen::Index>(info.names.size());
    // Tangent column -> the own block it belongs to (its index among the runs, its offset).
    std::vector<std::pair<std::size_t, int>> owner;
    std::vector<double*> all;
    problem_.GetParameterBlocks(&all);
    std::vector<int> own_sizes;  // tangent sizes
    for (double* b : all) {
      if (std::find(blocks.begin(), blocks.end(), b) != blocks.end() ||
          problem_.IsParameterBlockConstant(b))
        continue;
      const int n = problem_.ParameterBlockTangentSize(b);
      for (int k = 0; k < n; ++k) owner.push_back({own_sizes.size(), k});
      blocks.push_back(b);
      own_sizes.push_back(n);
    }
    const std::size_t runs = own_sizes.size();
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    eo.num_threads = threads;
    ceres::CRSMatrix j;
    problem_.Evaluate(eo, nullptr, nullptr, nullptr, &j);

    using OwnBlock = Eigen::Matrix<double, model::own_size, model::own_size>;  // tangent: a corner
    Eigen::MatrixXd hgg = Eigen::MatrixXd::Zero(g, g);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, model::own_size>> hgo(
        runs, Eigen::Matrix<double, Eigen::Dynamic, model::own_size>::Zero(g, model::own_size));
    std::vector<OwnBlock> hoo(runs, OwnBlock::Zero());
    Eigen::VectorXd jg(g);
    Eigen::Matrix<double, model::own_size, 1> jo;
    for (int row = 0; row < j.num_rows; ++row) {
      jg.setZero();
      jo.setZero();
      std::optional<std::size_t> run;
      for (int e = j.rows[row]; e < j.rows[row + 1]; ++e) {
        const int col = j.cols[e];
        if (col < g) {
          jg(col) = j.values[e];
        } else {
          const auto& [r, k] = owner[static_cast<std::size_t>(col - g)];
          run = r;
          jo(k) = j.values[e];
        }
      }
      hgg.selfadjointView<Eigen::Lower>().rankUpdate(jg);
      if (run) {
        hgo[*run].noalias() += jg * jo.transpose();
        hoo[*run].noalias() += jo * jo.transpose();
      }
    }
    info.schur = hgg.selfadjointView<Eigen::Lower>();
    for (std::size_t r = 0; r < runs; ++r) {
      const Eigen::Index n = own_sizes[r];
      const Eigen::MatrixXd h = hoo[r].topLeftCorner(n, n);
      const Eigen::MatrixXd hg = hgo[r].leftCols(n);
      // A run's own parameters the data cannot determine make the whole problem rank-deficient.
      info.own_deficient |= singular(spectrum(h));
      info.schur -= hg * h.completeOrthogonalDecomposition().pseudoInverse() * hg.transpose();
    }
    return info;
  }

  std::size_t observations() const { return observations_; }
  std::size_t free_count() const { return free_count_; }

 private:
  // Each accelerometer's bias in a run, ~ N(0, sigma^2): random effects, so that their mean is
  // the offset and their spread is estimated (bias drift between runs).
  struct BiasPrior {
    std::array<double, 2> sigma;
    template <typename T>
    bool operator()(const T* own, T* residual) const {
      residual[0] = own[2] / sigma[0];
      residual[1] = own[3] / sigma[1];
      return true;
    }
  };

  double* block(std::size_t b) { return p_.data() + model::block_start[b]; }

  ceres::Problem problem_;
  Vector& p_;
  std::vector<std::size_t> free_blocks_;
  std::size_t observations_ = 0;
  std::size_t free_count_ = 0;
};

// Sensor scale and offset by linear regression of the raw bin means on the modelled truth.
void regress_sensors(const std::vector<Prepared>& prepared, Vector& p, const Mask& free,
                     const FitOptions& options) {
  for (std::size_t c = 0; c < channel_count; ++c) {
    const std::size_t scale = 2 * c, offset = 2 * c + 1;
    if (!free[offset]) continue;
    double sw = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
    for (const auto& r : prepared) {
      model::Signals<double> s;
      model::signals(r.data, &p[6], &p[9], &p[11], &p[13], r.own.data(), s);
      for (std::size_t k = 0; k < r.data.bins.size(); ++k) {
        const auto& b = r.data.bins[k];
        if (b.weight[c] == 0.0) continue;
        const double w = b.weight[c] * b.weight[c];
        const double x = s.bins[k][c];
        sw += w;
        sx += w * x;
        sy += w * b.raw[c];
        sxx += w * x * x;
        sxy += w * x * b.raw[c];
      }
    }
    if (sw == 0.0) continue;
    const double mx = sx / sw, my = sy / sw;
    const double vxx = sxx / sw - mx * mx, vxy = sxy / sw - mx * my;
    if (free[scale] && vxx > 0.0 && vxy != 0.0) {
      const double beta = vxy / vxx;  // counts per SI unit
      p[scale] = 1.0 / beta;
      p[offset] = -(my - beta * mx) / beta;
    } else {
      p[scale] = options.prior_scale[c];
      p[offset] = mx - p[scale] * my;
    }
  }
}

// Normalized residuals of one channel and segment kind, before the robust loss.
void residuals_by_class(const std::vector<Prepared*>& runs, const Vector& p,
                        std::array<std::array<std::vector<double>, 3>, channel_count>& out) {
  for (const Prepared* r : runs) {
    model::Signals<double> s;
    model::signals(r->data, &p[6], &p[9], &p[11], &p[13], r->own.data(), s);
    for (std::size_t k = 0; k < r->data.bins.size(); ++k) {
      const auto& b = r->data.bins[k];
      const double bias[channel_count] = {0.0, r->own[2], r->own[3]};
      for (std::size_t c = 0; c < channel_count; ++c)
        if (b.weight[c] > 0.0)
          out[c][kind_index(b.kind)].push_back(
              (model::raw_counts(p.data(), c, s.bins[k][c], bias[c]) - b.raw[c]) * b.weight[c]);
    }
  }
}

// Reweighting between solves: each segment kind's scatter relative to still (the accelerometers'
// vibration while firing), and the per-run biases' spread (one EM step for a random effect).
// Returns the largest relative change.
double reweight(std::vector<Prepared*>& runs, const Vector& p, Noise& noise, const Mask& free) {
  std::array<std::array<std::vector<double>, 3>, channel_count> residuals;
  residuals_by_class(runs, p, residuals);
  double change = 0.0;
  const auto scatter = [](std::vector<double> v) {
    for (auto& x : v) x = std::abs(x);
    return 1.4826 * median(std::move(v));
  };
  constexpr std::size_t enough = 30;
  for (std::size_t c = 0; c < channel_count; ++c) {
    const auto& still = residuals[c][kind_index(SegmentKind::still)];
    if (still.size() < enough) continue;
    const double base = scatter(still);
    for (const SegmentKind k : {SegmentKind::firing, SegmentKind::coasting}) {
      const auto& v = residuals[c][kind_index(k)];
      if (v.size() < enough || !(base > 0.0)) continue;
      double& f = noise.factor[c][kind_index(k)];
      const double updated = std::max(1.0, f * scatter(v) / base);
      change = std::max(change, std::abs(updated / f - 1.0));
      f = updated;
    }
  }
  const auto used = channels_used(free);
  for (std::size_t axis = 0; axis < 2; ++axis) {
    const std::size_t c = axis + 1;
    if (!used[c]) continue;
    const double scale = p[2 * c];
    double sum = 0.0, floor = 0.0;
    for (const Prepared* r : runs) {
      double information = 0.0;
      for (const auto& b : r->data.bins) information += std::pow(b.weight[c] / scale, 2);
      const double sigma = noise.bias_sigma[axis];
      sum += std::pow(r->own[c + 1], 2) + 1.0 / (1.0 / (sigma * sigma) + information);
      floor += 1.0 / std::sqrt(std::max(information, 1e-300));
    }
    const double n = static_cast<double>(runs.size());
    const double updated = std::max(std::sqrt(sum / n), 0.01 * floor / n);
    change = std::max(change, std::abs(updated / noise.bias_sigma[axis] - 1.0));
    noise.bias_sigma[axis] = updated;
  }
  for (Prepared* r : runs) apply_weights(*r, noise, used);
  return change;
}

// A first spread of the per-run biases: what one run's data alone pins a bias to.
void initial_bias_sigma(const std::vector<Prepared*>& runs, const Vector& p, Noise& noise) {
  for (std::size_t axis = 0; axis < 2; ++axis) {
    const std::size_t c = axis + 1;
    std::vector<double> per_run;
    for (const Prepared* r : runs) {
      double information = 0.0;
      for (const auto& b : r->data.bins) information += std::pow(b.weight[c] / p[2 * c], 2);
      if (information > 0.0) per_run.push_back(1.0 / std::sqrt(information));
    }
    const double m = median(per_run);
    noise.bias_sigma[axis] = std::isfinite(m) && m > 0.0 ? m : 1.0;
  }
}

double prior_or_nan(const FitOptions& options, std::size_t channel) {
  return options.prior_scale[channel] != 0.0 ? options.prior_scale[channel] : nan;
}

// What an unfitted parameter reports: the value the model held it at where that means something
// (no drop, no tilt, the prior scale), else NaN.
double held_value(Parameter q, const FitOptions& options) {
  switch (q) {
    case Parameter::gyro_scale: return prior_or_nan(options, gyro);
    case Parameter::accel_x_scale: return prior_or_nan(options, accel_x);
    case Parameter::accel_y_scale: return prior_or_nan(options, accel_y);
    case Parameter::drop_factor: return 1.0;
    case Parameter::tilt_x:
    case Parameter::tilt_y: return 0.0;
    default: return nan;
  }
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (std::size_t k = 0; k < lines.size() && k < 25; ++k) out += "\n  " + lines[k];
  if (lines.size() > 25) out += fmt::format("\n  ... and {} more", lines.size() - 25);
  return out;
}

}  // namespace

const ParameterInfo& info(Parameter parameter) {
  static const ParameterInfo table[parameter_count] = {
      {"gyro_scale", "rad/s/count"},       {"gyro_offset", "rad/s"},
      {"accel_x_scale", "m/s^2/count"},    {"accel_x_offset", "m/s^2"},
      {"accel_y_scale", "m/s^2/count"},    {"accel_y_offset", "m/s^2"},
      {"thrust_x", "m/s^2"},               {"thrust_y", "m/s^2"},
      {"thrust_turn", "rad/s^2"},          {"drop_after", "s"},
      {"drop_factor", "1"},                {"friction_translation", "m/s^2"},
      {"friction_rotation", "rad/s^2"},    {"tilt_x", "m/s^2"},
      {"tilt_y", "m/s^2"},
  };
  return table[at(parameter)];
}

FitResult fit(const std::vector<Run>& runs, const FitOptions& options) {
  const auto start = Clock::now();
  FitResult result;
  result.options = options;
  result.options.progress = nullptr;
  if (runs.empty()) throw InputError("no runs to fit; expected ACE rotation and translation runs");

  std::vector<Finding> findings;
  std::vector<CheckedRun> checked;
  for (const auto& run : runs) checked.push_back(check_run(run, options.segments, findings));
  std::vector<std::string> errors;
  for (const auto& f : findings)
    (f.severity == Severity::error ? errors : result.warnings).push_back(f.message);
  if (!errors.empty())
    throw InputError(fmt::format("{} error{} in the input:{}", errors.size(),
                                 errors.size() == 1 ? "" : "s", joined(errors)));

  std::vector<const Run*> used_runs;
  std::vector<const CheckedRun*> used_checks;
  std::vector<Prepared> prepared;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    RunFit rf;
    rf.name = runs[r].name;
    rf.kind = checked[r].kind;
    rf.used = checked[r].usable;
    rf.segments = checked[r].segments;
    result.runs.push_back(rf);
    if (!checked[r].usable) continue;
    used_runs.push_back(&runs[r]);
    used_checks.push_back(&checked[r]);
    prepared.push_back(prepare(runs[r], checked[r], r, options));
  }
  if (prepared.empty())
    throw InputError(fmt::format("none of the {} runs can be used:{}", runs.size(),
                                 joined(result.warnings)));
  std::vector<Prepared*> all;
  for (auto& p : prepared) all.push_back(&p);

  Noise noise = measure_noise(used_runs, used_checks);
  result.inertial_noise = noise.inertial;
  result.navigation_noise = {noise.position, noise.position, noise.heading};
  const Support support = support_of(all);
  const Mask free = free_parameters(support, options);
  for (auto& w : mask_warnings(support, free, options)) result.warnings.push_back(std::move(w));
  const auto used = channels_used(free);
  for (auto& p : prepared) apply_weights(p, noise, used);

  Vector p{};
  for (std::size_t c = 0; c < channel_count; ++c) p[2 * c] = prior_or_nan(options, c);
  p[at(Parameter::drop_after)] = drop_after_guess;
  p[at(Parameter::drop_factor)] = free[at(Parameter::drop_factor)] ? 0.8 : 1.0;
  initial_guess(used_runs, prepared, used_checks, p, result.warnings);

  // The navigation alone fixes the motion; the sensors then follow by linear regression (a scale
  // with neither data nor prior stands at 1 meanwhile: its channel has no weight).
  const int iterations = options.max_iterations;
  for (std::size_t c = 0; c < channel_count; ++c)
    if (!std::isfinite(p[2 * c])) p[2 * c] = 1.0;
  FitProblem(all, p, free, false, noise, options)
      .solve("navigation", options, start, iterations, options.threads);
  regress_sensors(prepared, p, free, options);
  initial_bias_sigma(all, p, noise);

  // Reweighting needs a fit to measure the scatter on, so at least two rounds; then until the
  // weights settle.
  constexpr int max_reweights = 3;
  ceres::Solver::Summary summary;
  std::optional<FitProblem> final_problem;
  double change = 1.0;
  for (int round = 0;; ++round) {
    final_problem.emplace(all, p, free, true, noise, options);
    summary = final_problem->solve(round == 0 ? "full" : fmt::format("reweighted {}", round),
                                   options, start, iterations, options.threads);
    if (round == max_reweights || (round >= 2 && change < 0.05)) break;
    change = reweight(all, p, noise, free);
  }
  if (!summary.IsSolutionUsable())
    throw InputError(fmt::format("the fit failed: {}", summary.message));
  result.solver_brief = summary.BriefReport();
  result.solver_full = summary.FullReport();
  if (summary.termination_type == ceres::NO_CONVERGENCE)
    result.warnings.push_back(fmt::format("the solver stopped after {} iterations without "
                                          "converging: the estimates may be off",
                                          summary.iterations.size()));

  result.accel_bias_spread = noise.bias_sigma;
  result.residuals = final_problem->observations();
  result.free_parameters = final_problem->free_count();
  const double dof =
      static_cast<double>(result.residuals) - static_cast<double>(result.free_parameters);
  result.reduced_chi_square = dof > 0.0 ? 2.0 * summary.final_cost / dof : nan;

  // The covariance, scaled by the reduced chi-square.
  std::vector<Parameter> fitted;
  for (std::size_t i = 0; i < parameter_count; ++i)
    if (free[i]) fitted.push_back(static_cast<Parameter>(i));
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Constant(parameter_count, parameter_count, nan);
  const Information information = final_problem->information(free, options.threads);
  if (auto c = covariance_of(information)) {
    covariance = *c * result.reduced_chi_square;
  } else {
    std::string which;
    for (const auto& direction : null_directions(information)) {
      std::string terms;
      for (const auto& [q, weight] : direction)
        terms += fmt::format("{}{:+.2f} {}", terms.empty() ? "" : " ", weight, info(q).name);
      which += fmt::format("; {}", terms.empty() ? "(a per-run parameter)" : terms);
    }
    result.warnings.push_back(fmt::format(
        "the covariance is rank-deficient: the data cannot separate these combinations of "
        "parameters{}; their covariance sigmas are not available",
        which));
  }
  const std::size_t n = fitted.size();
  result.correlated = fitted;
  const auto size = static_cast<Eigen::Index>(n);
  result.correlation.resize(size, size);
  for (Eigen::Index i = 0; i < size; ++i)
    for (Eigen::Index j = 0; j < size; ++j) {
      const std::size_t a = at(fitted[static_cast<std::size_t>(i)]);
      const std::size_t b = at(fitted[static_cast<std::size_t>(j)]);
      result.correlation(i, j) = covariance(a, b) / std::sqrt(covariance(a, a) * covariance(b, b));
    }
  // A correlation matrix nearly singular: the covariance is rank-deficient to working precision
  // even where the information's rank test did not say so.
  if (result.correlation.allFinite() && n > 0) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(result.correlation);
    for (Eigen::Index e = 0; e < eigen.eigenvalues().size(); ++e) {
      if (eigen.eigenvalues()(e) > 1e-8) continue;
      std::string terms;
      for (Eigen::Index i = 0; i < eigen.eigenvectors().rows(); ++i)
        if (std::abs(eigen.eigenvectors()(i, e)) > 0.2)
          terms += fmt::format("{}{:+.2f} {}", terms.empty() ? "" : " ", eigen.eigenvectors()(i, e),
                               info(fitted[static_cast<std::size_t>(i)]).name);
      result.warnings.push_back(fmt::format(
          "the covariance is rank-deficient: the data cannot separate the combination {} (its "
          "sigmas are meaningless)",
          terms));
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double r =
          result.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      if (std::abs(r) > 0.99)
        result.warnings.push_back(fmt::format(
            "{} and {} are correlated {:+.4f}: the data barely separates them (runs at more "
            "headings, firing times or directions would)",
            info(fitted[i]).name, info(fitted[j]).name, r));
    }

  // Leave-one-run-out jackknife (grouped when there are many runs).
  std::array<std::vector<double>, parameter_count> replicates;
  const std::size_t groups =
      std::min(prepared.size(), std::max<std::size_t>(options.max_jackknife_groups, 2));
  if (options.jackknife && prepared.size() >= 3) {
    // Each group's fit on its own copy of the kept runs' own parameters; given threads, several
    // groups at once, each solve on one thread (a group's Schur step is too small to share).
    std::vector<Vector> fitted_values(groups);
    std::vector<Mask> fitted_free(groups);
    std::mutex progress_lock;
    const auto fit_group = [&](std::size_t g, int threads, std::mutex* lock) {
      std::vector<Prepared*> kept;
      std::vector<Own> own;
      for (std::size_t r = 0; r < prepared.size(); ++r)
        if (r % groups != g) {
          kept.push_back(&prepared[r]);
          own.push_back(prepared[r].own);
        }
      Mask kept_free = free_parameters(support_of(kept), options);
      for (std::size_t i = 0; i < parameter_count; ++i) kept_free[i] = kept_free[i] && free[i];
      Vector q = p;
      FitProblem(kept, q, kept_free, true, noise, options, &own)
          .solve(fmt::format("jackknife {}/{}", g + 1, groups), options, start, iterations, threads,
                 lock);
      fitted_values[g] = q;
      fitted_free[g] = kept_free;
    };
    const auto workers =
        std::min<std::size_t>(static_cast<std::size_t>(std::max(options.threads, 1)), groups);
    if (workers == 1) {
      for (std::size_t g = 0; g < groups; ++g) fit_group(g, options.threads, nullptr);
    } else {
      std::atomic<std::size_t> next{0};
      std::vector<std::exception_ptr> failures(workers);
      std::vector<std::thread> pool;
      for (std::size_t w = 0; w < workers; ++w)
        pool.emplace_back([&, w] {
          try {
            for (std::size_t g = next++; g < groups; g = next++) fit_group(g, 1, &progress_lock);
          } catch (...) {
            failures[w] = std::current_exception();
          }
        });
      for (auto& t : pool) t.join();
      for (const auto& f : failures)
        if (f) std::rethrow_exception(f);
    }
    for (std::size_t g = 0; g < groups; ++g)
      for (std::size_t i = 0; i < parameter_count; ++i)
        if (fitted_free[g][i]) replicates[i].push_back(fitted_values[g][i]);
  } else if (options.jackknife) {
    result.warnings.push_back("fewer than 3 usable runs: no jackknife; the sigmas are the "
                              "covariance's alone");
  }

  for (std::size_t i = 0; i < parameter_count; ++i) {
    Estimate& e = result.estimates[i];
    e.value = p[i];
    e.fitted = free[i];
    e.sigma_covariance = free[i] ? std::sqrt(covariance(i, i)) : nan;
    e.sigma_jackknife = nan;
    const auto& rep = replicates[i];
    if (rep.size() >= 2) {
      const double g = static_cast<double>(rep.size());
      const double mean = std::accumulate(rep.begin(), rep.end(), 0.0) / g;
      double sum = 0.0;
      for (const double x : rep) sum += (x - mean) * (x - mean);
      e.sigma_jackknife = std::sqrt((g - 1.0) / g * sum);
    } else if (free[i] && options.jackknife && prepared.size() >= 3) {
      result.warnings.push_back(fmt::format("{}: fewer than 2 jackknife replicates keep it "
                                            "determined (too few runs of the kind that gives it): "
                                            "its sigma is the covariance's alone",
                                            info(static_cast<Parameter>(i)).name));
    }
    if (!free[i]) {
      e.sigma = nan;
      e.value = held_value(static_cast<Parameter>(i), options);
    } else if (std::isnan(e.sigma_jackknife)) {
      e.sigma = e.sigma_covariance;
    } else if (std::isnan(e.sigma_covariance)) {
      e.sigma = e.sigma_jackknife;
    } else {
      e.sigma = std::max(e.sigma_covariance, e.sigma_jackknife);
    }
  }

  // The model against the data, for the reports and the plots.
  for (const Prepared& pr : prepared) {
    RunFit& rf = result.runs[pr.input];
    rf.heading = pr.own[1];
    rf.offset = pr.own[0];
    rf.bias = {pr.own[2], pr.own[3]};
    model::Signals<double> s;
    model::signals(pr.data, &p[6], &p[9], &p[11], &p[13], pr.own.data(), s);
    const double bias[channel_count] = {0.0, pr.own[2], pr.own[3]};
    for (std::size_t k = 0; k < pr.data.bins.size(); ++k) {
      const auto& b = pr.data.bins[k];
      RunFit::Bin out;
      out.begin = b.begin;
      out.end = b.end;
      out.kind = b.kind;
      for (std::size_t c = 0; c < channel_count; ++c) {
        out.measured[c] = b.raw[c] * p[2 * c] + p[2 * c + 1];
        out.modelled[c] = s.bins[k][c] + bias[c];
        const double counts = model::raw_counts(p.data(), c, s.bins[k][c], bias[c]);
        out.residual[c] = b.weight[c] > 0.0 ? (counts - b.raw[c]) * b.weight[c] : nan;
      }
      rf.bins.push_back(out);
    }
    for (std::size_t k = 0; k < pr.data.fixes.size(); ++k) {
      const auto& f = pr.data.fixes[k];
      RunFit::Fix out;
      out.t = f.t;
      out.heading = f.heading;
      out.heading_model = f.heading - model::heading_error(f.heading, s.heading[k]);
      if (pr.data.kind != RunKind::rotation) {
        out.along = model::measured_along(pr.data, f, pr.own[1]);
        out.along_model = s.along[k];
      } else {
        out.along = out.along_model = nan;
      }
      rf.fixes.push_back(out);
    }
  }
  return result;
}

}  // namespace flatfloor::calib
