#include "flatfloor/onboard/motors.hpp"

#include <algorithm>
#include <cmath>

#include "flatfloor/onboard/decision.hpp"

namespace flatfloor::onboard {

namespace {

// A motor still turning against the requested direction is stopped first (line 7799): the
// reversal comes a cycle later, once the resolvers show it has stopped. The product, not the
// sign bits: a resolver that did not move reads +0.0, which is at rest, not turning positive.
bool reverses(double requested, double measured, double stopped) {
  return requested * measured < 0.0 && std::abs(measured) >= stopped;
}

}  // namespace

double motor_rate(Axis axis, const VehicleState& state, const CommandValues& command,
                  const VehicleConfig& c) {
  // Rate mode drives the commanded rate whether or not the motor has reached it (the listing's
  // Q = XCMD, line 7774): inside the rate deadband the motor is running as asked.
  if (command.mode == CommandMode::rate) return command.value[axis];
  if (!outside_deadband(axis, state, command, c)) return 0.0;
  return axis_error(axis, state, command) / (3.0 * c.major_cycle);
}

std::optional<DacCounts> motor_counts(const VehicleState& state, const CommandValues& command,
                                      const VehicleConfig& c) {
  DacCounts counts{};
  for (std::size_t m = 0; m + 3 < static_cast<std::size_t>(c.dof); ++m) {
    const auto axis = static_cast<Axis>(z + m);
    double rate = motor_rate(axis, state, command, c);
    if (reverses(rate, state.velocity[axis], c.stopped_rate[m])) rate = 0.0;
    const double r = rate * c.daccal[m] + c.daccof[m];
    if (!std::isfinite(r)) return std::nullopt;
    counts[m] = static_cast<std::int16_t>(
        std::lround(std::clamp(r, double{-dac_limit}, double{dac_limit})));
  }
  return counts;
}

}  // namespace flatfloor::onboard
