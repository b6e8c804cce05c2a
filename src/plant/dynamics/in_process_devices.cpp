#include "flatfloor/plant/in_process_devices.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace flatfloor::plant {

using onboard::DeviceStatus;

namespace {

bool any_zero(const std::array<double, 3>& scales) {
  return scales[0] == 0.0 || scales[1] == 0.0 || scales[2] == 0.0;
}

}  // namespace

InProcessDevices::InProcessDevices(Dynamics& plant, const onboard::VehicleConfig& calibration,
                                   std::size_t inertial_samples)
    : plant_(plant), calibration_(calibration), samples_(inertial_samples) {
  const double ticks = calibration.major_cycle / plant.config().counter_tick;
  ticks_per_cycle_ = std::llround(ticks);
  if (ticks_per_cycle_ < 1 || std::abs(ticks - static_cast<double>(ticks_per_cycle_)) > 1e-6)
    throw std::invalid_argument("in-process devices: the major cycle must be a whole number of "
                                "the plant's counter ticks");
  if (samples_ < 1 || samples_ > onboard::max_inertial_samples ||
      static_cast<std::int64_t>(samples_) > ticks_per_cycle_)
    throw std::invalid_argument("in-process devices: inertial samples must be 1..16 and at most "
                                "one per counter tick");
  if (any_zero(calibration.navcal) || any_zero(calibration.mtrpcl) || any_zero(calibration.snrc))
    throw std::invalid_argument("in-process devices: a calibration scale is zero");
  // Until the first cycle has run, the sampler reports the base as it stands.
  inertial_.last.count = samples_;
  for (std::size_t k = 0; k < samples_; ++k)
    record_sample(k, Eigen::Vector2d::Zero(), plant.state().yaw);
}

void InProcessDevices::record_sample(std::size_t k, const Eigen::Vector2d& floor_acceleration,
                                     double yaw) {
  const auto& c = calibration_;
  const Eigen::Vector2d body = Eigen::Rotation2Dd(-yaw) * floor_acceleration;
  const double values[3] = {plant_.state().yaw_rate, body.x(), body.y()};
  for (std::size_t channel = 0; channel < 3; ++channel)
    inertial_.last.channel[channel][k] = (values[channel] - c.snrb[channel]) / c.snrc[channel];
}

void InProcessDevices::run_major_cycle() {
  // Sample k closes the k-th of `samples_` near-equal spans of the cycle's ticks.
  const auto n = static_cast<std::int64_t>(samples_);
  for (std::int64_t k = 0; k < n; ++k) {
    const auto chunk = (k + 1) * ticks_per_cycle_ / n - k * ticks_per_cycle_ / n;
    const double seconds = static_cast<double>(chunk) * plant_.config().counter_tick;
    const auto before = plant_.state();
    plant_.advance_ticks(chunk);
    const auto& after = plant_.state();
    // An ideal accelerometer pair reads in the body frame; the heading halfway through the span.
    const double turn = std::remainder(after.yaw - before.yaw, 2.0 * std::numbers::pi);
    record_sample(static_cast<std::size_t>(k), (after.velocity - before.velocity) / seconds,
                  before.yaw + turn / 2.0);
  }
}

DeviceStatus InProcessDevices::Counters::load(const onboard::JetBuffer& counts) {
  plant_.load(counts);
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Counters::all_off() {
  plant_.all_off();
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Counters::read_back(onboard::JetBuffer& remaining) {
  remaining = plant_.remaining();
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Dacs::set(const onboard::DacCounts& counts) {
  plant_.set_dacs(counts);
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Dacs::read_back(onboard::DacCounts& counts) {
  counts = plant_.dacs();
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Resolvers::read(onboard::ResolverCounts& counts) {
  for (std::size_t k = 0; k < onboard::motor_count; ++k)
    counts[k] = static_cast<std::int32_t>(
        std::lround((plant_.motors().position[k] - c_.mtrpof[k]) / c_.mtrpcl[k]));
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Inertial::read(onboard::InertialSamples& samples) {
  samples = last;
  return DeviceStatus::ok;
}

DeviceStatus InProcessDevices::Navigation::read(onboard::NavigationFix& fix) {
  const auto& s = plant_.state();
  fix.x = (s.position.x() - c_.navoff[0]) / c_.navcal[0];
  fix.y = (s.position.y() - c_.navoff[1]) / c_.navcal[1];
  fix.heading = (s.yaw - c_.navoff[2]) / c_.navcal[2];
  return DeviceStatus::ok;
}

}  // namespace flatfloor::plant
