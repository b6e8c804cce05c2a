#include "flatfloor/plant/sensors.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace flatfloor::plant {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("sensor model: " + what);
}

bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0.0; }

void validate_channel(const InertialChannelModel& c, const std::string& name) {
  require(std::isfinite(c.scale) && c.scale != 0.0, name + ".scale must be finite and non-zero");
  require(std::isfinite(c.offset), name + ".offset must be finite");
  require(finite_non_negative(c.noise), name + ".noise must be >= 0");
  require(finite_non_negative(c.drift), name + ".drift must be >= 0");
  require(finite_non_negative(c.vibration), name + ".vibration must be >= 0");
  require(c.bits >= 2 && c.bits <= 16, name + ".bits must be 2..16 (a 16-bit word carries it)");
}

}  // namespace

void validate(const SensorModel& m) {
  validate_channel(m.gyro, "gyro");
  validate_channel(m.accel_x, "accel_x");
  validate_channel(m.accel_y, "accel_y");
  const char* axes[] = {"x", "y", "heading"};
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string name = std::string("navigation ") + axes[k];
    require(std::isfinite(m.nav_scale[k]) && m.nav_scale[k] != 0.0,
            name + " scale must be finite and non-zero");
    require(std::isfinite(m.nav_offset[k]), name + " offset must be finite");
    require(finite_non_negative(m.nav_noise[k]), name + " noise must be >= 0");
  }
}

Sensors::Sensors(const SensorModel& model) : model_(model), rng_(model.seed) { validate(model_); }

std::int16_t Sensors::convert(double value, double offset, double scale, int bits,
                              bool& saturated) {
  const double limit = std::ldexp(1.0, bits - 1) - 1.0;
  const double counts = std::nearbyint((value - offset) / scale);
  saturated = std::abs(counts) > limit;
  if (saturated) ++saturations_;
  return static_cast<std::int16_t>(saturated ? std::copysign(limit, counts) : counts);
}

InertialReading Sensors::sample_inertial(double yaw_rate, const Eigen::Vector2d& body_acceleration,
                                         bool firing, double dt) {
  if (!(std::isfinite(dt) && dt >= 0.0))
    throw std::invalid_argument("sensors: the time since the last sample must be finite and >= 0");
  if (!std::isfinite(yaw_rate) || !body_acceleration.allFinite())
    throw std::invalid_argument("sensors: the true yaw rate and acceleration must be finite");
  const InertialChannelModel* channels[] = {&model_.gyro, &model_.accel_x, &model_.accel_y};
  InertialReading r;
  r.truth = {yaw_rate, body_acceleration.x(), body_acceleration.y()};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& c = *channels[k];
    // Three draws a channel whatever the model, so that switching one term off leaves the
    // others' sequence as it was.
    const double walk = normal_(rng_);
    const double white = normal_(rng_);
    const double shake = normal_(rng_);
    bias_[k] += c.drift * std::sqrt(dt) * walk;
    const double value = r.truth[k] + bias_[k] + c.noise * white + (firing ? c.vibration * shake : 0.0);
    r.raw[k] = convert(value, c.offset, c.scale, c.bits, r.saturated[k]);
  }
  return r;
}

NavigationReading Sensors::sample_navigation(const Eigen::Vector2d& position, double heading) {
  if (!position.allFinite() || !std::isfinite(heading))
    throw std::invalid_argument("sensors: the true position and heading must be finite");
  constexpr double pi = std::numbers::pi;
  double wrapped = std::remainder(heading, 2.0 * pi);
  if (wrapped <= -pi) wrapped += 2.0 * pi;
  NavigationReading r;
  r.truth = {position.x(), position.y(), wrapped};
  for (std::size_t k = 0; k < 3; ++k) {
    const double value = r.truth[k] + model_.nav_noise[k] * normal_(rng_);
    r.raw[k] = convert(value, model_.nav_offset[k], model_.nav_scale[k], 16, r.saturated[k]);
  }
  return r;
}

}  // namespace flatfloor::plant
