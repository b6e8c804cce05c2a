#include "flatfloor/onboard/decision.hpp"

#include <algorithm>
#include <cmath>

#include "flatfloor/onboard/frames.hpp"

namespace flatfloor::onboard {

namespace {

bool continuous(Axis axis) { return axis == yaw || axis == roll; }
bool angular(Axis axis) { return axis == yaw || axis == pitch || axis == roll; }

// Clamps a position command to +/-limit; true if it had to.
bool clamp_position(double& value, double limit) {
  const double clamped = std::clamp(value, -limit, limit);
  const bool changed = clamped != value;
  value = clamped;
  return changed;
}

// Zeroes a rate that drives an axis at or past +/-limit further out; true if it had to.
bool stop_at_limit(double& rate, double position, double limit) {
  const bool outward = (position >= limit && rate > 0.0) || (position <= -limit && rate < 0.0);
  if (outward) rate = 0.0;
  return outward;
}

}  // namespace

CommandValues fix_command(const Command& command, const VehicleState& state,
                          const VehicleConfig& c) {
  CommandValues out;
  out.value = {command.yaw, command.x, command.y, command.z, command.pitch, command.roll};
  out.unknown_mode = command.mode != CommandMode::position && command.mode != CommandMode::rate;
  out.mode = command.mode == CommandMode::rate ? CommandMode::rate : CommandMode::position;
  const bool z_out = out.mode == CommandMode::rate
                         ? stop_at_limit(out.value[z], state.position[z], c.z_limit)
                         : clamp_position(out.value[z], c.z_limit);
  const bool pitch_out = out.mode == CommandMode::rate
                             ? stop_at_limit(out.value[pitch], state.position[pitch], c.pitch_limit)
                             : clamp_position(out.value[pitch], c.pitch_limit);
  out.limited =
      static_cast<std::uint8_t>((z_out ? z_limited : 0) | (pitch_out ? pitch_limited : 0));
  return out;
}

double axis_error(Axis axis, const VehicleState& state, const CommandValues& command) {
  if (command.mode == CommandMode::rate) return command.value[axis] - state.velocity[axis];
  const double error = command.value[axis] - state.position[axis];
  return continuous(axis) ? wrap_angle(error) : error;
}

double deadband(Axis axis, CommandMode mode, const VehicleConfig& c) {
  if (mode == CommandMode::rate) return angular(axis) ? c.epsa_rate : c.epsl_rate;
  return angular(axis) ? c.epsa : c.epsl;
}

bool outside_deadband(Axis axis, const VehicleState& state, const CommandValues& command,
                      const VehicleConfig& c) {
  return std::abs(axis_error(axis, state, command)) > deadband(axis, command.mode, c);
}

bool thrusters_needed(const VehicleState& state, const CommandValues& command,
                      const VehicleConfig& c) {
  return outside_deadband(yaw, state, command, c) || outside_deadband(x, state, command, c) ||
         outside_deadband(y, state, command, c);
}

}  // namespace flatfloor::onboard
