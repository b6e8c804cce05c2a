#include "flatfloor/plant/in_process_devices.hpp"

#include <cmath>
#include <stdexcept>

namespace flatfloor::plant {

using onboard::DeviceStatus;

namespace {

bool any_zero(const std::array<double, 3>& scales) {
  return scales[0] == 0.0 || scales[1] == 0.0 || scales[2] == 0.0;
}

}  // namespace

InProcessDevices::InProcessDevices(Dynamics& plant, const onboard::VehicleConfig& calibration,
                                   std::size_t inertial_samples, Sensors* sensors)
    : plant_(plant), calibration_(calibration), samples_(inertial_samples), sensors_(sensors) {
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
  // Until the first cycle has run, the sampler reports the base as it stands, at rest.
  inertial_.last.count = samples_;
  SensedSpan at_rest;
  at_rest.yaw_rate = plant.state().yaw_rate;
  for (std::size_t k = 0; k < samples_; ++k) record_sample(k, at_rest);
  record_fix();
}

void InProcessDevices::record_sample(std::size_t k, const SensedSpan& span) {
  if (sensors_ != nullptr) {
    const auto r =
        sensors_->sample_inertial(span.yaw_rate, span.body_acceleration, span.firing, span.seconds);
    for (std::size_t channel = 0; channel < 3; ++channel)
      inertial_.last.channel[channel][k] = r.raw[channel];
    return;
  }
  const auto& c = calibration_;
  const double values[3] = {span.yaw_rate, span.body_acceleration.x(), span.body_acceleration.y()};
  for (std::size_t channel = 0; channel < 3; ++channel)
    inertial_.last.channel[channel][k] = (values[channel] - c.snrb[channel]) / c.snrc[channel];
}

void InProcessDevices::record_fix() {
  const auto& s = plant_.state();
  auto& fix = navigation_.last;
  if (sensors_ != nullptr) {
    const auto r = sensors_->sample_navigation(s.position, s.yaw);
    fix = {static_cast<double>(r.raw[0]), static_cast<double>(r.raw[1]),
           static_cast<double>(r.raw[2])};
    return;
  }
  const auto& c = calibration_;
  fix.x = (s.position.x() - c.navoff[0]) / c.navcal[0];
  fix.y = (s.position.y() - c.navoff[1]) / c.navcal[1];
  fix.heading = (s.yaw - c.navoff[2]) / c.navcal[2];
}

void InProcessDevices::run_major_cycle() {
  const auto n = static_cast<std::int64_t>(samples_);
  for (std::int64_t k = 0; k < n; ++k)
    record_sample(static_cast<std::size_t>(k),
                  advance_sensed(plant_, span_ticks(ticks_per_cycle_, n, k)));
  record_fix();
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
  fix = last;
  return DeviceStatus::ok;
}

}  // namespace flatfloor::plant
