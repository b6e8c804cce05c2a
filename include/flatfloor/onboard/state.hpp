#pragma once
// What PMAJOR's routines share through COMMON in the listing: the vehicle's state (/POSN/,
// /RATE/) and the decoded command (/CMMD/ CMDVAL, CMDMOD).

#include <array>
#include <cstdint>

#include "flatfloor/command.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// POSTN and VLCTY: yaw (rad), x, y (m, floor frame), z (m), pitch, roll (rad), and their rates.
struct VehicleState {
  std::array<double, axis_count> position{};
  std::array<double, axis_count> velocity{};
};

// Bits of CommandValues::limited: which commands were beyond their travel and were clamped.
enum LimitFlag : std::uint8_t { z_limited = 1, pitch_limited = 2 };

// CMDVAL and CMDMOD after CMDFIX: absolute positions (position mode) or rates (rate mode).
struct CommandValues {
  std::array<double, axis_count> value{};
  CommandMode mode = CommandMode::position;
  std::uint8_t limited = 0;   // LimitFlag bits
  bool unknown_mode = false;  // the mode word was neither 0 nor 1: taken as position control
};

}  // namespace flatfloor::onboard
