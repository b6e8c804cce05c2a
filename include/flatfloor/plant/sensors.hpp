#pragma once
// TOM-B's sensors as the plant sees them (report ch. 4.4): what the gyro, the two accelerometers,
// the navigation system and the resolvers read, in raw counts, given the true motion. The raw
// convention is the executive's (INITOM's SNRC/SNRB, NAVCAL/NAVOFF): a perfectly calibrated
// vehicle config has SNRC = scale and SNRB = offset, i.e.
//     raw = (true_value + drift(t) + noise - offset) / scale
// so calibration (calib/) estimates exactly `scale` and `offset`. Every random draw comes from one
// seeded generator in a fixed order: the same seed and the same motion give the same readings.

#include <array>
#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace flatfloor::plant {

// One inertial channel: gyro (rad/s) or an accelerometer (m/s^2).
struct InertialChannelModel {
  double scale = 1e-4;        // physical units per count (SNRC)
  double offset = 0.0;        // physical units at zero count (SNRB)
  double noise = 0.0;         // white noise, standard deviation per sample, physical units
  double drift = 0.0;         // bias random walk, physical units per sqrt(s)
  double vibration = 0.0;     // extra white noise while any thruster fires (accelerometers)
  int bits = 16;              // the converter's range: counts saturate at +/-(2^(bits-1) - 1)
  friend bool operator==(const InertialChannelModel&, const InertialChannelModel&) = default;
};

struct SensorModel {
  InertialChannelModel gyro;     // yaw rate about Z
  InertialChannelModel accel_x;  // body X
  InertialChannelModel accel_y;  // body Y
  // Navigation: x, y (m) and heading (rad) = raw * scale + offset, raw a 16-bit word.
  std::array<double, 3> nav_scale{0.001, 0.001, 1e-4};
  std::array<double, 3> nav_offset{0.0, 0.0, 0.0};
  std::array<double, 3> nav_noise{0.002, 0.002, 2e-4};  // standard deviation, m, m, rad
  std::uint64_t seed = 1;
  friend bool operator==(const SensorModel&, const SensorModel&) = default;
};

// Throws std::invalid_argument naming the field (a zero or non-finite scale, negative noise...).
void validate(const SensorModel& model);

struct InertialReading {
  std::array<std::int16_t, 3> raw{};   // gyro, accel x, accel y
  std::array<double, 3> truth{};       // the true yaw rate and body-frame accelerations
  std::array<bool, 3> saturated{};
};

struct NavigationReading {
  std::array<std::int16_t, 3> raw{};   // x, y, heading; never drivers::no_fix
  std::array<double, 3> truth{};
  std::array<bool, 3> saturated{};     // held at +/-32767
};

class Sensors {
 public:
  explicit Sensors(const SensorModel& model);

  // One inertial sample after `dt` seconds since the previous one (drift integrates over dt):
  // yaw rate (rad/s) and the body-frame acceleration (m/s^2); `firing` adds the vibration noise.
  // Throws std::invalid_argument for a negative or non-finite dt or a non-finite true value.
  InertialReading sample_inertial(double yaw_rate, const Eigen::Vector2d& body_acceleration,
                                  bool firing, double dt);
  // One navigation fix of the floor position (m) and heading (rad, wrapped to (-pi, pi]).
  NavigationReading sample_navigation(const Eigen::Vector2d& position, double heading);

  const SensorModel& model() const { return model_; }
  // The current drifting biases, physical units (for the log's truth and the calibration tests).
  const std::array<double, 3>& bias() const { return bias_; }
  // Readings held at the converter's range so far (inertial and navigation channels).
  std::uint64_t saturations() const { return saturations_; }

 private:
  std::int16_t convert(double value, double offset, double scale, int bits, bool& saturated);

  SensorModel model_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::array<double, 3> bias_{};
  std::uint64_t saturations_ = 0;
};

}  // namespace flatfloor::plant
