#pragma once
// MOTORS (listing lines 7739-7864): Z, pitch and roll are rate-driven DC motors behind 12-bit
// bipolar DACs.

#include <optional>

#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/state.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// The rate asked of one motor: the command itself in rate mode (also once the motor runs at it);
// in position mode the rate that closes the error in three major cycles, zero inside the
// deadband.
double motor_rate(Axis axis, const VehicleState& state, const CommandValues& command,
                  const VehicleConfig& c);

// DAC counts for the motors up to DOF (the others 0): rate * DACCAL + DACCOF, held at DACCOF
// (zero rate) for one cycle where the motor still turns the other way, clamped to +/-2047.
// nullopt if a count is not finite.
std::optional<DacCounts> motor_counts(const VehicleState& state, const CommandValues& command,
                                      const VehicleConfig& c);

}  // namespace flatfloor::onboard
