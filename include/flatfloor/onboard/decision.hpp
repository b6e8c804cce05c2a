#pragma once
// CMDFIX, DECISN and CHKCMD (listing lines 7283-7433): the command in engineering units, the
// travel limits, and the deadbands.

#include "flatfloor/command.hpp"
#include "flatfloor/onboard/state.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// CMDFIX: the link has already turned the words into engineering units (it owns UL and UA).
// A mode other than 0 or 1 is taken as position control and marked. Z and pitch commands beyond
// their travel are clamped and marked; in rate mode a rate that drives Z or pitch further past
// its limit becomes zero.
CommandValues fix_command(const Command& command, const VehicleState& state,
                          const VehicleConfig& c);

// Command minus state along one axis: position (yaw and roll the short way round) or rate.
double axis_error(Axis axis, const VehicleState& state, const CommandValues& command);

// EPSL/EPSA in position mode, their rate-mode counterparts in rate mode.
double deadband(Axis axis, CommandMode mode, const VehicleConfig& c);

bool outside_deadband(Axis axis, const VehicleState& state, const CommandValues& command,
                      const VehicleConfig& c);

// DECISN's thruster half (CHKCMD(1, 3, ...)): is yaw, x or y outside its deadband? The motor
// half is decided per motor in MOTORS (motor_rate), so that a motor inside its position
// deadband is stopped instead of left turning at its last rate.
bool thrusters_needed(const VehicleState& state, const CommandValues& command,
                      const VehicleConfig& c);

}  // namespace flatfloor::onboard
