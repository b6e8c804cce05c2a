#include "flatfloor/onboard/thrusters.hpp"

#include <algorithm>
#include <cmath>

#include "flatfloor/onboard/frames.hpp"

namespace flatfloor::onboard {

namespace {

// The listing's threshold for an impulse (N s) or a yaw firing time (s) too small to act on
// (CHECK, line 8058; THRSTR, line 7927).
constexpr double negligible = 1e-4;

// FSIGN (line 7436): zero counts as positive.
double fsign(double v) { return v < 0.0 ? -1.0 : 1.0; }

// One pair's share: force f along its axis and torque q, at lever arm `arm` (CTRLW's
// F1 = F/2 + TORQ/(2L), F2 = F - F1), then CHECK.
SidePair split(double force, double torque, double arm, double limit) {
  const double f1 = force / 2.0 + torque / (2.0 * arm);
  return check_thrust_limit({f1, force - f1}, limit);
}

double pair_torque(const SidePair& p, double arm) { return (p.f1 - p.f2) * arm; }

// The most a side can deliver in one major cycle: every thruster of the side firing throughout.
double side_limit(int thrusters_per_side, const VehicleConfig& c) {
  return thrusters_per_side * c.thrust * c.major_cycle;
}

// The profile law's shape. Braking at half the authority leaves room for the yaw couple's share
// of each side (a third, see profile_impulses) and for thrust that falls short. The final
// approach is exponential with a time constant of 5 s, so that the speed on entering the deadband
// is small (EPSL / 5 s) and the base coasts slowly once every axis is inside; and at least 10
// major cycles, so that at long cycles each cycle still takes only a tenth of the remaining error.
constexpr double braking_share = 0.5;
constexpr double approach_time = 5.0;  // s
constexpr double approach_cycles = 10.0;

// What THRSTR asks of CTRLW: the impulse in the floor frame (N s) and the angular impulse (N m s).
struct Demand {
  Eigen::Vector2d floor_impulse;
  double torque = 0.0;
};

// Position mode, control_law = report: G's firing time along each axis (ch. 4.1).
Demand report_impulses(const VehicleState& state, const CommandValues& command,
                       const VehicleConfig& c) {
  const auto& p = state.position;
  const auto& v = state.velocity;
  const auto& cmd = command.value;
  const double a = std::min(acceleration_x(c), acceleration_y(c));
  const double alpha = angular_acceleration(c);
  const double t = c.major_cycle;
  const double tq = firing_time(v[yaw], wrap_angle(cmd[yaw] - p[yaw]), alpha, t);
  return {Eigen::Vector2d(firing_time(v[x], cmd[x] - p[x], a, t),
                         firing_time(v[y], cmd[y] - p[y], a, t)) *
              (c.mass * a),
          std::abs(tq) < negligible ? 0.0 : c.jzz * alpha * tq};
}

// Position mode, control_law = profile. Translation plans with a = min(ACC), every thruster of a
// pair; yaw with G's alpha, one thruster couple of the X pair (line 7911), so that the torque
// takes at most one of each side's NTHR thrusters and translation keeps the rest.
Demand profile_impulses(const VehicleState& state, const CommandValues& command,
                        const VehicleConfig& c) {
  const auto& p = state.position;
  const auto& v = state.velocity;
  const auto& cmd = command.value;
  const double a = std::min(acceleration_x(c), acceleration_y(c));
  const double alpha = angular_acceleration(c);
  const double t = c.major_cycle;
  return {Eigen::Vector2d(profile_velocity_change(v[x], cmd[x] - p[x], a, t),
                         profile_velocity_change(v[y], cmd[y] - p[y], a, t)) *
              c.mass,
          c.jzz * profile_velocity_change(v[yaw], wrap_angle(cmd[yaw] - p[yaw]), alpha, t)};
}

}  // namespace

double profile_velocity_change(double velocity, double displacement, double acceleration,
                               double major_cycle) {
  const double d = std::abs(displacement);
  const double speed = std::min(std::sqrt(2.0 * braking_share * acceleration * d),
                                d / std::max(approach_time, approach_cycles * major_cycle));
  const double most = acceleration * major_cycle;
  return std::clamp(std::copysign(speed, displacement) - velocity, -most, most);
}

double firing_time(double velocity, double displacement, double acceleration,
                   double major_cycle) {
  const double sd = fsign(displacement);
  const double d = std::abs(displacement);
  const double v = sd * velocity;  // in the frame where the target is ahead
  const double a = acceleration;
  const double t = major_cycle;
  const double coast = v * t;                        // X1: where coasting ends the cycle
  const double full = coast + a * t * t / 2.0;       // X2: firing toward it all cycle
  const double beyond = sd * (std::sqrt(v * v + 2.0 * a * d) - v) / a;  // more than a cycle
  if (d > full) return beyond;
  if (d > coast) {  // within it
    // At D = X2 rounding can leave the radicand an ulp below zero; the listing then takes the
    // long formula (line 8117), which meets this one there.
    const double radicand = t * t - 2.0 * (d - coast) / a;
    return radicand < 0.0 ? beyond : sd * (t - std::sqrt(radicand));
  }
  // Coasting overshoots: brake.
  const double within = t * t - 2.0 * (coast - d) / a;
  if (within >= 0.0) return -sd * (t - std::sqrt(within));
  // Cannot stop at the target in this cycle: brake until the base is back at it. Here
  // V T > D + a T^2 / 2, so V^2 > 2 a D: the radicand is negative only by rounding (V^2 = 2 a D,
  // braking exactly onto the target), where the listing (line 8109) took the root of it.
  return -sd * (v + std::sqrt(std::max(v * v - 2.0 * a * d, 0.0))) / a;
}

SidePair check_thrust_limit(SidePair pair, double limit) {
  const double s1 = fsign(pair.f1);
  const double s2 = fsign(pair.f2);
  double f1 = std::abs(pair.f1);
  double f2 = std::abs(pair.f2);
  if (s1 * s2 < 0.0) {
    f1 = std::min(f1, limit);
    f2 = std::min(f2, limit);
  } else {
    const double difference = std::abs(f1 - f2);
    if (difference <= negligible && f1 <= negligible) {
      f1 = 0.0;
      f2 = 0.0;
    } else {
      const double big = std::min(std::max(f1, f2), limit);
      const double rest = std::max(big - std::min(difference, limit), 0.0);
      const bool second_bigger = f2 > f1;
      f1 = second_bigger ? rest : big;
      f2 = second_bigger ? big : rest;
    }
  }
  return {s1 * f1, s2 * f2};
}

BodyImpulses control_law(double torque, const Eigen::Vector2d& impulse, const VehicleConfig& c) {
  const double limit_x = side_limit(c.nthrx, c);
  const double limit_y = side_limit(c.nthry, c);
  BodyImpulses out;
  if (std::abs(impulse.x()) <= std::abs(impulse.y())) {  // case 1
    out.y = split(impulse.y(), torque, c.ly, limit_y);
    out.x = split(impulse.x(), torque - pair_torque(out.y, c.ly), c.lx, limit_x);
  } else {  // case 2
    out.x = split(impulse.x(), torque, c.lx, limit_x);
    out.y = split(impulse.y(), torque - pair_torque(out.x, c.lx), c.ly, limit_y);
  }
  return out;
}

std::array<double, 2> symmetrise(std::array<double, 2> t, double tolerance) {
  const double a1 = std::abs(t[0]);
  const double a2 = std::abs(t[1]);
  if (std::abs(a1 - a2) > tolerance) return t;
  const double common = std::min(a1, a2);
  return {fsign(t[0]) * common, fsign(t[1]) * common};
}

int thrusters_to_use(double firing_time, double major_cycle, int available) {
  // The small margin keeps an exact multiple of the cycle from asking for one thruster more.
  const double cycles = std::abs(firing_time) / major_cycle - 1e-9;
  const double n = std::clamp(std::ceil(cycles), 1.0, static_cast<double>(available));
  return static_cast<int>(n);
}

FiringTable empty_firing_table(const std::array<int, firing_table_capacity>& channels,
                               int thrusters_per_side) {
  FiringTable table;
  table.size = 4 * thrusters_per_side;
  for (int k = 0; k < table.size; ++k)
    table.entries[static_cast<std::size_t>(k)].channel = channels[static_cast<std::size_t>(k)];
  return table;
}

void fill_firing_table(FiringTable& table, SidePair pair, int thrusters_per_side,
                       double counts_per_cycle, const VehicleConfig& c) {
  const double cycle = c.major_cycle;
  const int nt = thrusters_per_side;
  const auto single = symmetrise({pair.f1 / c.thrust, pair.f2 / c.thrust}, 0.001 * cycle);
  std::array<int, 2> base{};
  std::array<int, 2> used{};
  std::array<double, 2> counts{};
  for (std::size_t k = 0; k < 2; ++k) {
    base[k] = static_cast<int>(k) * nt + (single[k] < 0.0 ? 2 * nt : 0);
    used[k] = thrusters_to_use(single[k], cycle, nt);
    counts[k] = std::abs(single[k]) / used[k] * counts_per_cycle / cycle;
  }
  counts = symmetrise(counts, 0.001 * counts_per_cycle);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto count = static_cast<std::uint16_t>(std::lround(std::min(counts[k], 32767.0)));
    for (int j = 0; j < used[k]; ++j)
      table.entries[static_cast<std::size_t>(base[k] + j)].count = count;
  }
}

JetBuffer jet_buffer(const FiringTable& x_table, const FiringTable& y_table) {
  JetBuffer buffer{};
  for (const auto* table : {&x_table, &y_table})
    for (int k = 0; k < table->size; ++k) {
      const auto& entry = table->entries[static_cast<std::size_t>(k)];
      buffer[static_cast<std::size_t>(entry.channel - 1)] = entry.count;
    }
  return buffer;
}

Eigen::Vector3d body_demand(const VehicleState& state, const CommandValues& command,
                            const VehicleConfig& c) {
  const auto& v = state.velocity;
  const auto& cmd = command.value;
  Demand demand;
  if (command.mode == CommandMode::rate)
    demand = {Eigen::Vector2d(c.mass * (cmd[x] - v[x]) / 2.0, c.mass * (cmd[y] - v[y]) / 2.0),
              c.jzz * (cmd[yaw] - v[yaw]) / 2.0};
  else if (c.control_law == ControlLaw::report)
    demand = report_impulses(state, command, c);
  else
    demand = profile_impulses(state, command, c);
  const Eigen::Vector2d body = floor_to_body(demand.floor_impulse, state.position[yaw]);
  return {body.x(), body.y(), demand.torque};
}

BodyImpulses thruster_impulses(const VehicleState& state, const CommandValues& command,
                               const VehicleConfig& c) {
  const auto demand = body_demand(state, command, c);
  return control_law(demand.z(), demand.head<2>(), c);
}

FiringTables firing_tables(const BodyImpulses& impulses, const VehicleConfig& c) {
  FiringTables tables{empty_firing_table(c.frtblx, c.nthrx), empty_firing_table(c.frtbly, c.nthry)};
  fill_firing_table(tables.x, impulses.x, c.nthrx, c.sclx, c);
  fill_firing_table(tables.y, impulses.y, c.nthry, c.scly, c);
  return tables;
}

std::optional<JetBuffer> ace_jet_buffer(const Command& firing, const VehicleConfig& c) {
  const int fired = (firing.yaw != 0.0) + (firing.x != 0.0) + (firing.y != 0.0);
  if (fired > 1 || !std::isfinite(firing.yaw) || !std::isfinite(firing.x) || !std::isfinite(firing.y))
    return std::nullopt;
  FiringTables tables{empty_firing_table(c.frtblx, c.nthrx), empty_firing_table(c.frtbly, c.nthry)};
  // Side k of a pair fires all its thrusters for |t_k| s, forward or reverse by the sign.
  const auto fire = [&](FiringTable& table, int nt, double counts_per_cycle, double t1, double t2) {
    for (int k = 0; k < 2; ++k) {
      const double t = k == 0 ? t1 : t2;
      const double counts = std::round(std::abs(t) * counts_per_cycle / c.major_cycle);
      if (counts > 32767.0) return false;
      const int base = k * nt + (t < 0.0 ? 2 * nt : 0);
      for (int j = 0; j < nt; ++j)
        table.entries[static_cast<std::size_t>(base + j)].count = static_cast<std::uint16_t>(counts);
    }
    return true;
  };
  bool fits = true;
  if (firing.x != 0.0) fits = fire(tables.x, c.nthrx, c.sclx, firing.x, firing.x);
  if (firing.y != 0.0) fits = fire(tables.y, c.nthry, c.scly, firing.y, firing.y);
  if (firing.yaw != 0.0) fits = fire(tables.x, c.nthrx, c.sclx, firing.yaw, -firing.yaw);
  if (!fits) return std::nullopt;
  return jet_buffer(tables.x, tables.y);
}

}  // namespace flatfloor::onboard
