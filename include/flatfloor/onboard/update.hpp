#pragma once
// UPDATE (listing lines 7107-7209): the vehicle's state from one major cycle's readings.

#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/state.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

struct Readings {
  NavigationFix navigation;
  ResolverCounts resolvers{};
  InertialSamples inertial;  // read when the vehicle has an inertial node; used with RateSource::inertial
};

// Positions from the navigation system and the resolvers, calibrated. Rates: Z, pitch and roll
// always by differentiation (line 7130); yaw, x and y by differentiation or from the gyro and
// accelerometers (config). `elapsed` (s) is the time since `previous` was measured; without a
// previous measurement (`seeded` false) every rate is zero.
VehicleState update_state(const VehicleState& previous, bool seeded, const Readings& readings,
                          double elapsed, const VehicleConfig& c);

}  // namespace flatfloor::onboard
