#include "flatfloor/onboard/motors.hpp"

#include <algorithm>
#include <cmath>

#include "flatfloor/onboard/decision.hpp"

namespace flatfloor::onboard {

namespace {

// A motor still turning against the requested direction is stopped first (line 7799): the
// reversal comes a cycle later, once the resolvers show it has stopped.
bool reverses(double requested, double measured, double stopped) {
  return std::abs(measured) >= stopped && requested != 0.0 &&
         std::signbit(requested) != std::signbit(measured);
}

}  // namespace

double motor_rate(Axis axis, const VehicleState& state, const CommandValues& command,
                  const VehicleConfig& c) {
  if (!outside_deadband(axis, state, command, c)) return 0.0;
  const double error = axis_error(axis, state, command);
  return command.mode == CommandMode::rate ? command.value[axis]
                                           : error / (3.0 * c.major_cycle);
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
