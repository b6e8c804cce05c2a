#pragma once
// TOM-B on the flat floor: x, y and yaw of a rigid body on air bearings, driven by its 24
// non-throttleable thrusters through the down counters, and the Z, pitch and roll motors driven
// by the DACs (report ch. 1.4.3, Table 1-1, ch. 4.4). SI units; floor frame x, y, yaw positive
// counter-clockwise; body frame x forward, y left. docs/onboard.md ("Closed loop and the
// control law") says where each default comes from.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace flatfloor::plant {

constexpr int channel_count = 40;  // JETBUF(40): the down counters
using CounterLoads = std::array<std::uint16_t, channel_count>;
constexpr int motor_count = 3;     // Z, pitch, roll
using DacLoads = std::array<std::int16_t, motor_count>;

// One thruster: where it sits and which way it pushes, in the body frame about the geometric
// centre, and the down-counter channel (1..40) that fires it.
struct Thruster {
  Eigen::Vector2d position{0.0, 0.0};   // m
  Eigen::Vector2d direction{1.0, 0.0};  // unit vector of the force on the base
  int channel = 1;
};

// One of the Z, pitch, roll drives: a DC motor through a gear train, rate-driven from its DAC with
// a first-order lag, its travel limited unless `continuous`.
struct MotorDrive {
  double rate_per_count = 0.0;  // m/s or rad/s per DAC count at steady state
  double time_constant = 0.05;  // s
  double limit = 0.0;           // m or rad: travel +/-limit
  bool continuous = false;      // roll: no limit, the angle wrapped to (-pi, pi]
};

struct PlantConfig {
  double mass = 0.0;    // kg
  double jzz = 0.0;     // kg m^2
  double thrust = 0.0;  // N, each thruster
  std::vector<Thruster> thrusters;
  double counter_tick = 1e-4;  // s: one down-counter count (MAJOR / SCLX)
  int steps_per_tick = 2;      // integration steps per counter tick (>= 1)

  // Effects of ch. 4.4, each off at its default.
  double translational_friction = 0.0;  // m/s^2: kinetic friction's deceleration (mu g)
  double rotational_friction = 0.0;     // rad/s^2
  double thrust_drop_after = 0.5;       // s of continuous firing before the plenum falls behind
  double thrust_drop_factor = 1.0;      // thrust after that, as a fraction (1: no drop)
  Eigen::Vector2d cg_offset{0.0, 0.0};  // m, body frame: the c.g. off the geometric centre
  Eigen::Vector2d floor_tilt{0.0, 0.0};  // m/s^2, floor frame: g times the floor's slope

  std::array<MotorDrive, motor_count> motors{};
};

// The executive's vehicle (config/vehicle.toml, INITOM's implementation notes: 1132.77 kg,
// 452.95 kg m^2, 13.345 N, LX 32 in, LY 31 in) with its firing tables' thruster layout: channels
// 1-12 the X pair, 13-24 the Y pair, in groups of three: side 1 forward, side 2 forward, side 1
// reverse, side 2 reverse. Each corner carries two sets of three (Table 1-1), pushing away from
// the corner's two outer faces.
PlantConfig tom_b();

// The same layout with Table 1-1's figures: 1360.5 kg, 100 kg m^2, 13.2 N (lines 239-245).
PlantConfig table_1_1();

// x, y (m), yaw (rad) in the floor frame and their rates.
struct BodyState {
  Eigen::Vector2d position{0.0, 0.0};
  double yaw = 0.0;
  Eigen::Vector2d velocity{0.0, 0.0};
  double yaw_rate = 0.0;
};

struct MotorState {
  std::array<double, motor_count> position{};  // Z (m), pitch, roll (rad)
  std::array<double, motor_count> rate{};
};

// Throws std::invalid_argument naming the bad value.
void validate(const PlantConfig& config);

class Dynamics {
 public:
  explicit Dynamics(PlantConfig config, const BodyState& initial = {});

  // LDCTR: the channels with a non-zero count restart with that count; the others run on.
  void load(const CounterLoads& counts);
  void all_off();
  const CounterLoads& remaining() const { return remaining_; }

  void set_dacs(const DacLoads& counts) { dacs_ = counts; }
  const DacLoads& dacs() const { return dacs_; }

  // Runs `ticks` down-counter ticks: every loaded channel fires for the tick and counts down.
  void advance_ticks(std::int64_t ticks);

  const BodyState& state() const { return state_; }
  const MotorState& motors() const { return motors_; }
  const PlantConfig& config() const { return config_; }

  // For the run: thruster firings (each non-zero count loaded into a channel) and the impulse
  // the thrusters delivered, N s.
  std::int64_t firings() const { return firings_; }
  double total_impulse() const { return total_impulse_; }

 private:
  void step_motors(double dt);

  PlantConfig config_;
  BodyState state_;
  MotorState motors_;
  CounterLoads remaining_{};
  DacLoads dacs_{};
  std::int64_t drop_after_ticks_ = 0;  // thrust_drop_after in ticks
  std::vector<std::int64_t> firing_for_;  // ticks of continuous firing, per thruster
  std::int64_t firings_ = 0;
  double total_impulse_ = 0.0;
};

}  // namespace flatfloor::plant
