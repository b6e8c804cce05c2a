#include "flatfloor/plant/dynamics.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace flatfloor::plant {

namespace {

constexpr double pi = std::numbers::pi;
constexpr double inch = 0.0254;

// The plant keeps yaw and roll in (-pi, pi] as the navigation and the resolver report them.
double wrap(double angle) {
  const double wrapped = std::remainder(angle, 2.0 * pi);
  return wrapped <= -pi ? wrapped + 2.0 * pi : wrapped;
}

std::array<MotorDrive, motor_count> motor_drives() {
  // Full scale (2047 counts) at 0.05 m/s and 0.1 rad/s: the executive's DACCAL.
  return {MotorDrive{0.05 / 2047.0, 0.05, 20.0 * inch, false},
          MotorDrive{0.1 / 2047.0, 0.05, 20.0 * pi / 180.0, false},
          MotorDrive{0.1 / 2047.0, 0.05, 0.0, true}};
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("plant config: " + what);
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Moves `value` toward zero by `amount`, stopping at zero: kinetic friction cannot reverse motion.
double toward_zero(double value, double amount) {
  return std::abs(value) <= amount ? 0.0 : value - std::copysign(amount, value);
}

}  // namespace

std::vector<Thruster> corner_thrusters(double lx, double ly) {
  struct Set {
    Eigen::Vector2d corner;
    Eigen::Vector2d direction;
    int first_channel;
  };
  const Set sets[] = {
      {{-ly, -lx}, {1, 0}, 1},    // X side 1 forward: rear right corner
      {{-ly, +lx}, {1, 0}, 4},    // X side 2 forward: rear left
      {{+ly, -lx}, {-1, 0}, 7},   // X side 1 reverse: front right
      {{+ly, +lx}, {-1, 0}, 10},  // X side 2 reverse: front left
      {{+ly, -lx}, {0, 1}, 13},   // Y side 1 forward: front right
      {{-ly, -lx}, {0, 1}, 16},   // Y side 2 forward: rear right
      {{+ly, +lx}, {0, -1}, 19},  // Y side 1 reverse: front left
      {{-ly, +lx}, {0, -1}, 22},  // Y side 2 reverse: rear left
  };
  std::vector<Thruster> out;
  for (const auto& set : sets)
    for (int k = 0; k < 3; ++k) out.push_back({set.corner, set.direction, set.first_channel + k});
  return out;
}

const char* to_string(Edge edge) {
  switch (edge) {
    case Edge::x_min: return "-x";
    case Edge::x_max: return "+x";
    case Edge::y_min: return "-y";
    case Edge::y_max: return "+y";
  }
  return "?";
}

PlantConfig tom_b() {
  PlantConfig c;
  c.mass = 1132.77;
  c.jzz = 452.95;
  c.thrust = 13.345;
  c.thrusters = corner_thrusters(32.0 * inch, 31.0 * inch);
  c.motors = motor_drives();
  return c;
}

PlantConfig table_1_1() {
  PlantConfig c = tom_b();
  c.mass = 1360.5;
  c.jzz = 100.0;
  c.thrust = 13.2;
  return c;
}

void validate(const PlantConfig& c) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto finite = [](const Eigen::Vector2d& v) { return v.allFinite(); };
  require(positive(c.mass), "mass must be > 0 kg");
  require(positive(c.jzz), "jzz must be > 0 kg m^2");
  require(positive(c.thrust), "thrust must be > 0 N");
  require(positive(c.counter_tick), "counter_tick must be > 0 s");
  require(c.steps_per_tick >= 1, "steps_per_tick must be >= 1");
  require(std::isfinite(c.translational_friction) && c.translational_friction >= 0.0,
          "translational_friction must be >= 0 m/s^2");
  require(std::isfinite(c.rotational_friction) && c.rotational_friction >= 0.0,
          "rotational_friction must be >= 0 rad/s^2");
  require(std::isfinite(c.thrust_drop_after) && c.thrust_drop_after >= 0.0,
          "thrust_drop_after must be >= 0 s");
  require(std::isfinite(c.thrust_drop_factor) && c.thrust_drop_factor >= 0.0 &&
              c.thrust_drop_factor <= 1.0,
          "thrust_drop_factor must be in [0, 1]");
  require(finite(c.cg_offset) && finite(c.floor_tilt), "cg_offset and floor_tilt must be finite");
  for (std::size_t k = 0; k < c.tilt_areas.size(); ++k) {
    const auto& a = c.tilt_areas[k];
    require(finite(a.min) && finite(a.max) && finite(a.tilt) && (a.min.array() < a.max.array()).all(),
            "tilt area " + std::to_string(k) + ": finite, with min < max on both axes");
  }
  if (c.propellant) {
    require(std::isfinite(c.propellant->gas) && c.propellant->gas >= 0.0 &&
                c.propellant->gas < c.mass,
            "propellant gas must be >= 0 kg and less than the mass");
    require(positive(c.propellant->specific_impulse), "specific_impulse must be > 0 s");
  }
  if (c.floor)
    require(finite(c.floor->size) && (c.floor->size.array() > 0.0).all() &&
                finite(c.floor->half_footprint) && (c.floor->half_footprint.array() > 0.0).all() &&
                (c.floor->half_footprint.array() * 2.0 < c.floor->size.array()).all(),
            "floor size and footprint must be > 0, the footprint smaller than the floor");
  std::array<bool, channel_count + 1> used{};
  for (std::size_t k = 0; k < c.thrusters.size(); ++k) {
    const auto& t = c.thrusters[k];
    const auto name = "thruster " + std::to_string(k);
    require(finite(t.position) && finite(t.direction) &&
                std::abs(t.direction.norm() - 1.0) < 1e-9,
            name + ": position finite and direction a unit vector");
    require(t.channel >= 1 && t.channel <= channel_count, name + ": channel must be 1..40");
    require(!used[static_cast<std::size_t>(t.channel)],
            name + ": channel " + std::to_string(t.channel) + " is used twice");
    used[static_cast<std::size_t>(t.channel)] = true;
  }
  for (const auto& m : c.motors)
    require(std::isfinite(m.rate_per_count) && positive(m.time_constant) &&
                (m.continuous || positive(m.limit)),
            "motor drives need a finite rate per count, a time constant > 0 and a limit > 0");
}

Dynamics::Dynamics(PlantConfig config, const BodyState& initial)
    : config_(std::move(config)), state_(initial), firing_for_(config_.thrusters.size(), 0),
      level_(config_.thrusters.size(), 0.0) {
  validate(config_);
  require(initial.position.allFinite() && std::isfinite(initial.yaw) &&
              initial.velocity.allFinite() && std::isfinite(initial.yaw_rate),
          "the initial state must be finite");
  drop_after_ticks_ = std::llround(config_.thrust_drop_after / config_.counter_tick);
  check_floor();
  require(!collision_, std::string("the footprint at the initial position reaches the floor's ") +
                           (collision_ ? to_string(collision_->edge) : "") + " edge");
}

Eigen::Vector2d Dynamics::tilt_at(const Eigen::Vector2d& p) const {
  for (const auto& a : config_.tilt_areas)
    if ((p.array() >= a.min.array()).all() && (p.array() <= a.max.array()).all()) return a.tilt;
  return config_.floor_tilt;
}

double Dynamics::propellant_left() const {
  return config_.propellant ? config_.propellant->gas - propellant_used_
                            : std::numeric_limits<double>::infinity();
}

void Dynamics::load(const CounterLoads& counts) {
  for (std::size_t k = 0; k < counts.size(); ++k)
    if (counts[k] != 0) {
      remaining_[k] = counts[k];
      ++firings_;
    }
}

void Dynamics::all_off() { remaining_ = {}; }

void Dynamics::advance_ticks(std::int64_t ticks) {
  const auto& c = config_;
  const double dt = c.counter_tick / c.steps_per_tick;
  for (std::int64_t tick = 0; tick < ticks && !collision_; ++tick) {
    // Thrust levels of the loaded thrusters; the gas this tick needs at those levels.
    double level_sum = 0.0;
    int commanded = 0;
    for (std::size_t k = 0; k < c.thrusters.size(); ++k) {
      if (remaining_[static_cast<std::size_t>(c.thrusters[k].channel - 1)] == 0) {
        firing_for_[k] = 0;
        level_[k] = 0.0;
        continue;
      }
      level_[k] = firing_for_[k] >= drop_after_ticks_ ? c.thrust * c.thrust_drop_factor : c.thrust;
      level_sum += level_[k];
      ++commanded;
      ++firing_for_[k];
    }
    // The tick that empties the tank gives the thrust its gas can: impulse stays Isp g0 per kg.
    // The mass over the tick is its start's.
    const double mass_now = mass();
    double supplied = 1.0;
    if (c.propellant && level_sum > 0.0) {
      const double demand = level_sum * c.counter_tick / (c.propellant->specific_impulse * g0);
      const double left = propellant_left();
      supplied = left >= demand ? 1.0 : left / demand;
      propellant_used_ = supplied == 1.0 ? propellant_used_ + demand : c.propellant->gas;
      if (supplied < 1.0 && !tank_empty_at_) tank_empty_at_ = time() + c.counter_tick;
      if (supplied == 0.0) dry_ticks_ += commanded;
    }
    // The thrusters' force and torque about the c.g. are constant over a tick, in the body frame.
    Eigen::Vector2d force{0.0, 0.0};
    double torque = 0.0;
    for (std::size_t k = 0; k < c.thrusters.size(); ++k) {
      if (level_[k] == 0.0 || supplied == 0.0) continue;
      const auto& t = c.thrusters[k];
      const Eigen::Vector2d f = level_[k] * supplied * t.direction;
      force += f;
      torque += cross(t.position - c.cg_offset, f);
      total_impulse_ += level_[k] * supplied * c.counter_tick;
      ++thrust_ticks_;
    }
    const Eigen::Vector2d body_acceleration = force / mass_now;
    const double angular_acceleration = torque / c.jzz;

    // RK4 on (position, yaw, velocity, yaw rate); only the turning of the body force with yaw
    // makes it more than a polynomial. The tilt is the step's start's: an area's edge is felt
    // within one step.
    struct Rate {
      Eigen::Vector2d dp;
      double dyaw;
      Eigen::Vector2d dv;
      double dw;
    };
    for (int step = 0; step < c.steps_per_tick; ++step) {
      auto& s = state_;
      const Eigen::Vector2d tilt = tilt_at(s.position);
      const auto rate = [&](const Eigen::Vector2d& v, double yaw, double w) {
        return Rate{v, w, Eigen::Rotation2Dd(yaw) * body_acceleration + tilt, angular_acceleration};
      };
      // Kinetic friction holds a base at rest while the push on it is no larger: it stays put
      // (static friction), rather than creeping a step's worth before friction stops it again.
      const BodyState start = s;
      const bool held = c.translational_friction > 0.0 && s.velocity.isZero(0.0) &&
                        (Eigen::Rotation2Dd(s.yaw) * body_acceleration + tilt).norm() <=
                            c.translational_friction;
      const bool held_turning = c.rotational_friction > 0.0 && s.yaw_rate == 0.0 &&
                                std::abs(angular_acceleration) <= c.rotational_friction;
      const Rate k1 = rate(s.velocity, s.yaw, s.yaw_rate);
      const Rate k2 = rate(s.velocity + dt / 2 * k1.dv, s.yaw + dt / 2 * k1.dyaw,
                           s.yaw_rate + dt / 2 * k1.dw);
      const Rate k3 = rate(s.velocity + dt / 2 * k2.dv, s.yaw + dt / 2 * k2.dyaw,
                           s.yaw_rate + dt / 2 * k2.dw);
      const Rate k4 =
          rate(s.velocity + dt * k3.dv, s.yaw + dt * k3.dyaw, s.yaw_rate + dt * k3.dw);
      s.position += dt / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
      s.yaw += dt / 6 * (k1.dyaw + 2 * k2.dyaw + 2 * k3.dyaw + k4.dyaw);
      s.velocity += dt / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
      s.yaw_rate += dt / 6 * (k1.dw + 2 * k2.dw + 2 * k3.dw + k4.dw);
      s.yaw = wrap(s.yaw);
      if (held) {
        s.position = start.position;
        s.velocity = start.velocity;
      }
      if (held_turning) {
        s.yaw = start.yaw;
        s.yaw_rate = start.yaw_rate;
      }
      tilt_velocity_ += tilt * dt;
      if (c.translational_friction > 0.0) {
        const double speed = s.velocity.norm();
        const double slower = toward_zero(speed, c.translational_friction * dt);
        s.velocity = speed > 0.0 ? Eigen::Vector2d(s.velocity * (slower / speed)) : s.velocity;
      }
      s.yaw_rate = toward_zero(s.yaw_rate, c.rotational_friction * dt);
      step_motors(dt);
    }
    for (auto& count : remaining_)
      if (count != 0) --count;
    ++ticks_;
    check_floor();
  }
}

void Dynamics::check_floor() {
  if (!config_.floor || collision_) return;
  const Eigen::Vector2d half = config_.floor->size / 2.0;
  const Eigen::Vector2d& foot = config_.floor->half_footprint;
  const Eigen::Rotation2Dd to_floor(state_.yaw);
  for (const double front : {1.0, -1.0})
    for (const double left : {1.0, -1.0}) {
      const Eigen::Vector2d corner =
          state_.position +
          to_floor * (Eigen::Vector2d(front * foot.x(), left * foot.y()) - config_.cg_offset);
      std::optional<Edge> edge;
      if (corner.x() >= half.x()) edge = Edge::x_max;
      if (corner.x() <= -half.x()) edge = Edge::x_min;
      if (corner.y() >= half.y()) edge = Edge::y_max;
      if (corner.y() <= -half.y()) edge = Edge::y_min;
      if (!edge) continue;
      collision_ = Collision{time(), state_, *edge, corner,
                             std::string(front > 0 ? "front " : "rear ") + (left > 0 ? "left" : "right")};
      // The base stops against the edge.
      state_.velocity.setZero();
      state_.yaw_rate = 0.0;
      return;
    }
}

void Dynamics::step_motors(double dt) {
  for (std::size_t k = 0; k < motor_count; ++k) {
    const auto& drive = config_.motors[k];
    auto& position = motors_.position[k];
    auto& rate = motors_.rate[k];
    const double target = dacs_[k] * drive.rate_per_count;
    rate += (target - rate) * -std::expm1(-dt / drive.time_constant);
    position += rate * dt;
    if (drive.continuous) {
      position = wrap(position);
    } else if (std::abs(position) >= drive.limit) {
      // The end stop: held there, and only a rate back inside moves it.
      position = std::copysign(drive.limit, position);
      if (rate * position > 0.0) rate = 0.0;
    }
  }
}

SpanSensing::SpanSensing(const Dynamics& plant)
    : before_(plant.state()),
      tilt_before_(plant.tilt_velocity()),
      thrust_before_(plant.thrust_ticks()) {}

SensedSpan SpanSensing::read(const Dynamics& plant, std::int64_t ticks) const {
  const BodyState& after = plant.state();
  SensedSpan span;
  span.seconds = static_cast<double>(ticks) * plant.config().counter_tick;
  const Eigen::Vector2d felt =
      (after.velocity - before_.velocity) - (plant.tilt_velocity() - tilt_before_);
  const double turn = std::remainder(after.yaw - before_.yaw, 2.0 * pi);
  span.yaw_rate = turn / span.seconds;
  span.body_acceleration = Eigen::Rotation2Dd(-(before_.yaw + turn / 2.0)) * felt / span.seconds;
  span.firing = plant.thrust_ticks() > thrust_before_;
  return span;
}

SensedSpan advance_sensed(Dynamics& plant, std::int64_t ticks) {
  const SpanSensing sensing(plant);
  plant.advance_ticks(ticks);
  return sensing.read(plant, ticks);
}

std::int64_t span_ticks(std::int64_t ticks, std::int64_t n, std::int64_t k) {
  return (k + 1) * ticks / n - k * ticks / n;
}

}  // namespace flatfloor::plant
