#pragma once
// The calibration fit (docs/calibration.md, "The model" and "Uncertainty"): one Ceres problem
// over every run, with automatic derivatives. Each run's motion is integrated exactly from its
// firing record (thrust with its drop, Coulomb friction, floor tilt); the navigation fixes see
// the motion, the gyro and accelerometers see it through their scale and offset. Each parameter
// is reported with the larger of two 1-sigma estimates: Ceres' covariance scaled by the reduced
// chi-square, and a leave-one-run-out jackknife.

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "flatfloor/calib/run.hpp"
#include "flatfloor/calib/segments.hpp"

namespace flatfloor::calib {

// Every fitted quantity. Scale and offset follow INITOM: value = raw * scale + offset.
enum class Parameter : std::size_t {
  gyro_scale,            // rad/s per count
  gyro_offset,           // rad/s
  accel_x_scale,         // m/s^2 per count
  accel_x_offset,        // m/s^2
  accel_y_scale,         // m/s^2 per count
  accel_y_offset,        // m/s^2
  thrust_x,              // m/s^2: the base's acceleration from one X thruster at full thrust
  thrust_y,              // m/s^2: the same for one Y thruster
  thrust_turn,           // rad/s^2: angular acceleration from one X thruster at full thrust
  drop_after,            // s of continuous firing before the thrust drops
  drop_factor,           // thrust after the drop, as a fraction of full thrust
  friction_translation,  // m/s^2: kinetic friction's deceleration
  friction_rotation,     // rad/s^2
  tilt_x,                // m/s^2: the floor's slope times g, floor x
  tilt_y,                // m/s^2: floor y
};
constexpr std::size_t parameter_count = 15;

struct ParameterInfo {
  std::string_view name;  // "gyro_scale"
  std::string_view unit;  // "rad/s/count"
};
const ParameterInfo& info(Parameter parameter);

// The robust loss on each normalized residual (in standard deviations).
enum class Loss { huber, cauchy, none };

struct Progress {
  std::string stage;  // "navigation", "full", "reweighted 1", "jackknife 3/12"
  int iteration = 0;
  double cost = 0.0;
  double elapsed = 0.0;  // s since the fit began
};

struct FitOptions {
  double bin_width = 0.05;  // s: inertial samples are averaged over bins this long
  Loss loss = Loss::huber;
  double loss_scale = 2.0;  // standard deviations where the loss leaves the square
  SegmentOptions segments;
  // The floor tilt is fitted only if the still segments' headings span at least this much;
  // otherwise the accelerometer offsets include it (a warning says so).
  double min_heading_spread = 0.3490658503988659;  // rad: 20 degrees
  // The drop is fitted only if some firing lasts this much longer than drop_after's first guess.
  double min_firing_past_drop = 0.3;  // s
  bool jackknife = true;
  // More runs than this are jackknifed in this many groups (run k in group k mod groups).
  std::size_t max_jackknife_groups = 30;
  int threads = 1;
  int max_iterations = 200;
  // Scales to keep where the data cannot give one (e.g. no translation along Y): the vehicle
  // config's SNRC. Without them such a scale and its offset stay unfitted.
  std::array<double, channel_count> prior_scale{0.0, 0.0, 0.0};
  std::function<void(const Progress&)> progress;  // called once per solver iteration
};

struct Estimate {
  double value = 0.0;
  double sigma = 0.0;             // the larger of the two below; NaN if not fitted
  double sigma_covariance = 0.0;  // Ceres' covariance times the reduced chi-square
  double sigma_jackknife = 0.0;   // NaN when not computed
  bool fitted = false;            // false: held at `value`, a warning says why
};

// What the fit made of one run.
struct RunFit {
  std::string name;
  RunKind kind = RunKind::rotation;
  bool used = false;
  std::vector<Segment> segments;
  double heading = 0.0;  // rad: the fitted heading at the run's start
  double offset = 0.0;   // m: translations, the fitted along-axis position at the start
  std::array<double, 2> bias{};  // m/s^2: the accelerometers' bias in this run less the offsets
  // The model against the data: one row per inertial bin.
  struct Bin {
    double begin = 0.0, end = 0.0;  // s
    SegmentKind kind = SegmentKind::still;
    std::array<double, channel_count> measured{};  // raw mean * scale + offset, SI
    std::array<double, channel_count> modelled{};  // SI
    std::array<double, channel_count> residual{};  // normalized; NaN: not used
  };
  std::vector<Bin> bins;
  // One row per navigation fix: the heading and, for translations, the along-axis position.
  struct Fix {
    double t = 0.0;
    double heading = 0.0, heading_model = 0.0;  // rad
    double along = 0.0, along_model = 0.0;      // m (translations)
  };
  std::vector<Fix> fixes;
};

struct FitResult {
  std::array<Estimate, parameter_count> estimates{};
  // The correlation matrix of the fitted parameters, in Parameter order of `correlated`.
  std::vector<Parameter> correlated;
  Eigen::MatrixXd correlation;
  std::array<double, channel_count> inertial_noise{};  // counts per sample, still segments
  std::array<double, 3> navigation_noise{};            // m (x, y) and rad per fix
  // m/s^2: how far the accelerometers' bias moves from run to run (1 sigma, x and y): the drift
  // that the per-run biases take up. The offsets are the campaign's mean.
  std::array<double, 2> accel_bias_spread{};
  double reduced_chi_square = 0.0;
  std::size_t residuals = 0;
  std::size_t free_parameters = 0;
  std::vector<std::string> warnings;
  std::string solver_brief;  // Ceres' Summary::BriefReport() of the final solve
  std::string solver_full;   // ... and FullReport()
  std::vector<RunFit> runs;  // in input order, used or not
  FitOptions options;        // what the fit ran with (progress not kept)

  const Estimate& operator[](Parameter p) const { return estimates[static_cast<std::size_t>(p)]; }
};

// Checks every run (check_run), throws InputError listing every error, then fits the usable
// runs. Throws InputError if nothing can be fitted (no usable run, no firing of any kind).
FitResult fit(const std::vector<Run>& runs, const FitOptions& options = {});

}  // namespace flatfloor::calib
