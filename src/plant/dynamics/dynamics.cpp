#include "flatfloor/plant/dynamics.hpp"

#include <Eigen/Geometry>
#include <cmath>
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

// Two sets of three at each corner (+/-ly, +/-lx), each set pushing away from one of the corner's
// outer faces, channels as the executive's FRTBLX/FRTBLY in config/vehicle.toml.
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
    : config_(std::move(config)), state_(initial), firing_for_(config_.thrusters.size(), 0) {
  validate(config_);
  drop_after_ticks_ = std::llround(config_.thrust_drop_after / config_.counter_tick);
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
  for (std::int64_t tick = 0; tick < ticks; ++tick) {
    // The thrusters' force and torque about the c.g. are constant over a tick, in the body frame.
    Eigen::Vector2d force{0.0, 0.0};
    double torque = 0.0;
    for (std::size_t k = 0; k < c.thrusters.size(); ++k) {
      const auto& t = c.thrusters[k];
      if (remaining_[static_cast<std::size_t>(t.channel - 1)] == 0) {
        firing_for_[k] = 0;
        continue;
      }
      const double level =
          firing_for_[k] >= drop_after_ticks_ ? c.thrust * c.thrust_drop_factor : c.thrust;
      const Eigen::Vector2d f = level * t.direction;
      force += f;
      torque += cross(t.position - c.cg_offset, f);
      total_impulse_ += level * c.counter_tick;
      ++firing_for_[k];
    }
    const Eigen::Vector2d body_acceleration = force / c.mass;
    const double angular_acceleration = torque / c.jzz;

    // RK4 on (position, yaw, velocity, yaw rate); only the turning of the body force with yaw
    // makes it more than a polynomial.
    struct Rate {
      Eigen::Vector2d dp;
      double dyaw;
      Eigen::Vector2d dv;
      double dw;
    };
    const auto rate = [&](const Eigen::Vector2d& v, double yaw, double w) {
      return Rate{v, w, Eigen::Rotation2Dd(yaw) * body_acceleration + c.floor_tilt,
                  angular_acceleration};
    };
    for (int step = 0; step < c.steps_per_tick; ++step) {
      auto& s = state_;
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

}  // namespace flatfloor::plant
