#include "flatfloor/onboard/update.hpp"

#include <numeric>

#include "flatfloor/onboard/frames.hpp"

namespace flatfloor::onboard {

namespace {

// Mean of one sampler channel, calibrated with SNRC/SNRB.
double sensor_mean(const InertialSamples& samples, std::size_t channel, const VehicleConfig& c) {
  const auto& values = samples.channel[channel];
  const auto n = static_cast<std::ptrdiff_t>(samples.count);
  const double sum = std::accumulate(values.begin(), values.begin() + n, 0.0);
  return sum / static_cast<double>(samples.count) * c.snrc[channel] + c.snrb[channel];
}

// The gyro gives the yaw rate; the accelerometers the change of body velocity over the cycle,
// taken in the body frame at the previous heading as UPDATE does (FTB, add, BTF).
void inertial_rates(VehicleState& s, const VehicleState& previous, const InertialSamples& samples,
                    double elapsed, const VehicleConfig& c) {
  s.velocity[yaw] = sensor_mean(samples, 0, c);
  const double theta = previous.position[yaw];
  const Eigen::Vector2d dv(sensor_mean(samples, 1, c), sensor_mean(samples, 2, c));
  const Eigen::Vector2d body =
      floor_to_body({previous.velocity[x], previous.velocity[y]}, theta) + dv * elapsed;
  const Eigen::Vector2d floor = body_to_floor(body, theta);
  s.velocity[x] = floor.x();
  s.velocity[y] = floor.y();
}

}  // namespace

VehicleState update_state(const VehicleState& previous, bool seeded, const Readings& readings,
                          double elapsed, const VehicleConfig& c) {
  VehicleState s;
  const auto& nav = readings.navigation;
  s.position[x] = nav.x * c.navcal[0] + c.navoff[0];
  s.position[y] = nav.y * c.navcal[1] + c.navoff[1];
  s.position[yaw] = nav.heading * c.navcal[2] + c.navoff[2];
  const auto dof = static_cast<std::size_t>(c.dof);
  for (std::size_t m = 0; m + 3 < dof; ++m)
    s.position[z + m] = readings.resolvers[m] * c.mtrpcl[m] + c.mtrpof[m];
  if (!seeded) return s;

  for (std::size_t k = 0; k < dof; ++k) {
    double change = s.position[k] - previous.position[k];
    if (k == yaw || k == roll) change = wrap_angle(change);
    s.velocity[k] = change / elapsed;
  }
  if (c.rate_source == RateSource::inertial)
    inertial_rates(s, previous, readings.inertial, elapsed, c);
  return s;
}

}  // namespace flatfloor::onboard
