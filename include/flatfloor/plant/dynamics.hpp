#pragma once
// TOM-B on the flat floor: x, y and yaw of a rigid body on air bearings, driven by its 24
// non-throttleable thrusters through the down counters, and the Z, pitch and roll motors driven
// by the DACs (report ch. 1.4.3, Table 1-1, ch. 4.4). SI units; floor frame x, y, yaw positive
// counter-clockwise; body frame x forward, y left. A PlantConfig's own defaults are the ideal
// body (every effect off); docs/plant.md gives the models and config/plant.toml the plant's
// defaults, with the report's lines.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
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
  friend bool operator==(const Thruster&, const Thruster&) = default;
};

// One of the Z, pitch, roll drives: a DC motor through a gear train, rate-driven from its DAC with
// a first-order lag, its travel limited unless `continuous`.
struct MotorDrive {
  double rate_per_count = 0.0;  // m/s or rad/s per DAC count at steady state
  double time_constant = 0.05;  // s
  double limit = 0.0;           // m or rad: travel +/-limit
  bool continuous = false;      // roll: no limit, the angle wrapped to (-pi, pi]
  friend bool operator==(const MotorDrive&, const MotorDrive&) = default;
};

// Standard gravity, m/s^2: a specific impulse in seconds times g0 is the exhaust speed.
inline constexpr double g0 = 9.80665;

// Cold gas (Table 1-1, line 243; "cold compressed air at 3500 psi", line 247): each firing
// thruster uses thrust / (specific_impulse g0) kg/s; the vehicle's mass falls by what is used and
// an empty tank gives no thrust.
struct Propellant {
  double gas = 136.4;             // kg aboard at the start, part of PlantConfig::mass
  double specific_impulse = 65.0;  // s
  friend bool operator==(const Propellant&, const Propellant&) = default;
};

// An area of the floor whose slope differs from the rest (ch. 4.4 c, line 1114): inside
// [min, max] (floor frame, m) the floor's slope gives `tilt` instead of PlantConfig::floor_tilt.
struct TiltArea {
  Eigen::Vector2d min{0.0, 0.0};
  Eigen::Vector2d max{0.0, 0.0};
  Eigen::Vector2d tilt{0.0, 0.0};  // m/s^2, floor frame: g times the slope
  friend bool operator==(const TiltArea&, const TiltArea&) = default;
};

// The flat floor, centred on the floor frame's origin, x along its length (86 x 44 ft, line 205),
// and TOM-B's footprint: a corner of it reaching an edge is a collision.
struct Floor {
  Eigen::Vector2d size{26.2128, 13.4112};  // m: 86 ft along x, 44 ft along y
  Eigen::Vector2d half_footprint{31 * 0.0254, 32 * 0.0254};  // m: body x, body y, about the centre
  friend bool operator==(const Floor&, const Floor&) = default;
};

struct PlantConfig {
  double mass = 0.0;    // kg at the start: dry mass plus the propellant's gas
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
  std::vector<TiltArea> tilt_areas;      // the first that holds the c.g. replaces floor_tilt

  std::optional<Propellant> propellant;  // none: the mass stays and the gas never runs out
  std::optional<Floor> floor;            // none: no edge

  std::array<MotorDrive, motor_count> motors{};

  friend bool operator==(const PlantConfig&, const PlantConfig&) = default;
};

// Two sets of three thrusters at each corner (+/-ly, +/-lx) (Table 1-1, line 247), each set
// pushing away from one of the corner's outer faces, channels as the executive's FRTBLX/FRTBLY:
// 1-12 the X pair, 13-24 the Y pair, in groups of three (side 1 forward, side 2 forward, side 1
// reverse, side 2 reverse).
std::vector<Thruster> corner_thrusters(double lx, double ly);

// The executive's vehicle (config/vehicle.toml, INITOM's implementation notes: 1132.77 kg,
// 452.95 kg m^2, 13.345 N, LX 32 in, LY 31 in) with its firing tables' thruster layout: channels
// 1-12 the X pair, 13-24 the Y pair, in groups of three: side 1 forward, side 2 forward, side 1
// reverse, side 2 reverse. Each corner carries two sets of three (Table 1-1), pushing away from
// the corner's two outer faces.
PlantConfig tom_b();

// The same layout with Table 1-1's figures: 1360.5 kg, 100 kg m^2, 13.2 N (lines 239-245).
PlantConfig table_1_1();

// x, y (m) of the c.g., yaw (rad) in the floor frame and their rates.
struct BodyState {
  Eigen::Vector2d position{0.0, 0.0};
  double yaw = 0.0;
  Eigen::Vector2d velocity{0.0, 0.0};
  double yaw_rate = 0.0;
  friend bool operator==(const BodyState&, const BodyState&) = default;
};

struct MotorState {
  std::array<double, motor_count> position{};  // Z (m), pitch, roll (rad)
  std::array<double, motor_count> rate{};
};

// Throws std::invalid_argument naming the bad value.
void validate(const PlantConfig& config);

enum class Edge { x_min, x_max, y_min, y_max };
// "-x", "+x", "-y", "+y"
const char* to_string(Edge edge);

// Where and when the footprint first reached the floor's edge.
struct Collision {
  double time = 0.0;              // s since the plant started
  BodyState state;                // the c.g. at that tick
  Edge edge = Edge::x_max;
  Eigen::Vector2d corner{0.0, 0.0};  // the corner that touched, floor frame, m
  std::string corner_name;        // "front left", ... (body +x front, +y left)
};

class Dynamics {
 public:
  explicit Dynamics(PlantConfig config, const BodyState& initial = {});

  // LDCTR: the channels with a non-zero count restart with that count; the others run on.
  void load(const CounterLoads& counts);
  void all_off();
  // The counters live in a device node (the process's DownCounterNode): every channel takes the
  // node's count, and the node counts the firings.
  void follow(const CounterLoads& node_counts) { remaining_ = node_counts; }
  const CounterLoads& remaining() const { return remaining_; }

  void set_dacs(const DacLoads& counts) { dacs_ = counts; }
  const DacLoads& dacs() const { return dacs_; }

  // Runs `ticks` down-counter ticks: every loaded channel fires for the tick and counts down.
  // After a collision nothing moves any more.
  void advance_ticks(std::int64_t ticks);

  const BodyState& state() const { return state_; }
  const MotorState& motors() const { return motors_; }
  const PlantConfig& config() const { return config_; }
  double time() const { return static_cast<double>(ticks_) * config_.counter_tick; }  // s
  // The floor's along-floor acceleration at `position` (floor frame, m/s^2).
  Eigen::Vector2d tilt_at(const Eigen::Vector2d& position) const;

  double mass() const { return config_.mass - propellant_used_; }  // kg
  double propellant_used() const { return propellant_used_; }      // kg
  double propellant_left() const;  // kg; infinity without a propellant model
  // When the tank ran dry (s), and the thruster time commanded since: loaded channels that
  // produced nothing.
  std::optional<double> tank_empty_at() const { return tank_empty_at_; }
  double dry_thruster_time() const { return static_cast<double>(dry_ticks_) * config_.counter_tick; }
  const std::optional<Collision>& collision() const { return collision_; }

  // For the run: thruster firings (each non-zero count loaded into a channel) and the impulse
  // the thrusters delivered, N s.
  std::int64_t firings() const { return firings_; }
  double total_impulse() const { return total_impulse_; }
  // Thruster-ticks that gave thrust, and the velocity the floor's tilt added (floor frame, m/s),
  // since the start: what an accelerometer does not sense.
  std::int64_t thrust_ticks() const { return thrust_ticks_; }
  const Eigen::Vector2d& tilt_velocity() const { return tilt_velocity_; }

 private:
  void step_motors(double dt);
  void check_floor();

  PlantConfig config_;
  BodyState state_;
  MotorState motors_;
  CounterLoads remaining_{};
  DacLoads dacs_{};
  std::int64_t drop_after_ticks_ = 0;  // thrust_drop_after in ticks
  std::vector<std::int64_t> firing_for_;  // ticks of continuous firing, per thruster
  std::vector<double> level_;             // this tick's thrust, per thruster (N)
  std::int64_t firings_ = 0;
  double total_impulse_ = 0.0;
  std::int64_t ticks_ = 0;
  std::int64_t thrust_ticks_ = 0;
  std::int64_t dry_ticks_ = 0;
  double propellant_used_ = 0.0;
  std::optional<double> tank_empty_at_;
  std::optional<Collision> collision_;
  Eigen::Vector2d tilt_velocity_{0.0, 0.0};
};

// What an ideal gyro and accelerometer pair at the c.g. sense over a span of ticks, as
// integrating converters deliver it: the mean yaw rate, the mean specific force in the body frame
// at the span's middle heading (the change of velocity less the floor tilt's part, which an
// accelerometer does not feel), and whether any thruster fired.
struct SensedSpan {
  double seconds = 0.0;
  double yaw_rate = 0.0;
  Eigen::Vector2d body_acceleration{0.0, 0.0};
  bool firing = false;
};
// What the sensors see over a span that may be integrated in pieces: taken where the span
// starts, read where it ends (`ticks` >= 1 after the start).
class SpanSensing {
 public:
  explicit SpanSensing(const Dynamics& plant);
  SensedSpan read(const Dynamics& plant, std::int64_t ticks) const;

 private:
  BodyState before_;
  Eigen::Vector2d tilt_before_;
  std::int64_t thrust_before_;
};
// Runs `ticks` (>= 1) and says what the sensors saw.
SensedSpan advance_sensed(Dynamics& plant, std::int64_t ticks);
// The ticks of span k (0..n-1) when a major cycle's `ticks` are cut into n near-equal spans
// (sample k closes span k).
std::int64_t span_ticks(std::int64_t ticks, std::int64_t n, std::int64_t k);

}  // namespace flatfloor::plant
