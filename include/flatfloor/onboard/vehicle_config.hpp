#pragma once
// TOM-B's vehicle data: what INITOM reads from INITOM.DAT (report Appendix 7, lines 6859-6932)
// plus the executive settings the listing hard-codes or leaves out. SI units throughout; the
// defaults are config/vehicle.toml (INITOM's implementation notes, lines 6839-6849; Table 1-1's
// figures are in a comment there). docs/onboard.md says why each default was chosen.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "flatfloor/config/error.hpp"

namespace flatfloor::onboard {

// The axes of POSTN/VLCTY/CMDVAL in the listing's order (UPDATE, lines 7116-7123).
enum Axis : std::size_t { yaw = 0, x = 1, y = 2, z = 3, pitch = 4, roll = 5 };
constexpr std::size_t axis_count = 6;
constexpr std::size_t motor_count = 3;  // Z, pitch, roll: DC motors behind the DACs

// FRTBLX(20,2) and FRTBLY(20,2): at most 20 entries, 4 per thruster on a side.
constexpr int max_thrusters_per_side = 5;
constexpr std::size_t firing_table_capacity = 4 * max_thrusters_per_side;
constexpr int jet_channel_count = 40;  // JETBUF(40)

// Where the executive takes x, y and yaw rates from (ch. 4.5, line 1136: both were tried).
enum class RateSource { navigation, inertial };

// THRSTR's position-mode law: the report's (G aims at the target by the end of the cycle,
// whatever the speed there) or a speed profile that arrives at rest (docs/onboard.md, "Closed
// loop and the control law").
enum class ControlLaw { report, profile };

// The stage after the control law that chooses the jets: the report's firing tables (CTRLW,
// CHECK, TABLE) or the minimum-propellant allocator (allocation.hpp; docs/onboard.md, "The
// optimal allocator").
enum class ThrusterAllocation { table, optimal };

struct VehicleConfig {
  // ---- INITOM.DAT, in its record order ----
  double mass = 1132.77;      // MASS, kg
  double major_cycle = 0.1;   // MAJOR, s
  double jzz = 452.95;        // JZZ, kg m^2
  double thrust = 13.345;     // THRUST of one thruster, N
  double lx = 0.8128;         // LX, m: lever arm of the X thrusters about the c.g.
  double ly = 0.7874;         // LY, m: lever arm of the Y thrusters
  double epsl = 0.0025;       // EPSL, m: position deadband of X, Y, Z (docs/onboard.md)
  double epsa = 0.005;        // EPSA, rad: attitude deadband of yaw, pitch, roll
  double ul = 1000.0;         // UL, words per m (the link's word scaling)
  double ua = 10000.0;        // UA, words per rad
  int nthrx = 3;              // NTHRX: thrusters per side along body X
  int nthry = 3;              // NTHRY: thrusters per side along body Y
  int dof = 6;                // DOF: 3 (x, y, yaw) to 6 (with Z, pitch, roll)
  double sclx = 1000.0;       // SCLX: down-counter counts per major cycle, X thrusters
  double scly = 1000.0;       // SCLY: the same for the Y thrusters
  // SNRC/SNRB: scale and bias of gyro (rad/s per count), accelerometer X and Y (m/s^2 per
  // count): value = raw * SNRC + SNRB.
  std::array<double, 3> snrc{1.0, 1.0, 1.0};
  std::array<double, 3> snrb{0.0, 0.0, 0.0};
  // NAVCAL/NAVOFF: navigation x, y (m) and heading (rad) = raw * NAVCAL + NAVOFF.
  std::array<double, 3> navcal{1.0, 1.0, 1.0};
  std::array<double, 3> navoff{0.0, 0.0, 0.0};
  // MTRPCL/MTRPOF: resolver counts -> Z (m), pitch, roll (rad).
  std::array<double, motor_count> mtrpcl{1e-5, 1e-5, 1e-5};
  std::array<double, motor_count> mtrpof{0.0, 0.0, 0.0};
  // MTRVCL/MTRVOF: motor tachometers. Read for the layout's sake only: the listing derives motor
  // rates from the resolvers because rate feedback was unreliable (line 7130).
  std::array<double, motor_count> mtrvcl{1.0, 1.0, 1.0};
  std::array<double, motor_count> mtrvof{0.0, 0.0, 0.0};
  // DACCAL/DACCOF: DAC counts = rate * DACCAL + DACCOF (counts per m/s or per rad/s).
  std::array<double, motor_count> daccal{40940.0, 20470.0, 20470.0};
  std::array<double, motor_count> daccof{0.0, 0.0, 0.0};
  // POSTN(1..DOF) before the first reading: yaw (rad), x, y, z (m), pitch, roll (rad).
  std::array<double, axis_count> postn{};
  // FRTBLX(K,1), FRTBLY(K,1): the JETBUF channel (1..40) of each firing-table entry; 4*NTHR
  // entries used. Entry groups, NTHR each: side 1 forward, side 2 forward, side 1 reverse,
  // side 2 reverse (TABLE, lines 7536-7539).
  std::array<int, firing_table_capacity> frtblx{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  std::array<int, firing_table_capacity> frtbly{13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24};

  // ---- executive settings not in INITOM.DAT ----
  double epsl_rate = 1e-6;            // m/s: rate-mode deadband of X, Y, Z (line 7387)
  double epsa_rate = 1e-6;            // rad/s: rate-mode deadband of yaw, pitch, roll
  double z_limit = 0.508;             // m: Z travel, +/-20 in (ch. 1, line 237)
  double pitch_limit = 0.3490658504;  // rad: pitch travel, +/-20 deg
  // Motor rate below which a motor counts as stopped for the reversal guard: the listing's
  // IFIX(X * 100 + 0.5) (line 7787), per motor, m/s or rad/s.
  std::array<double, motor_count> stopped_rate{0.005, 0.005, 0.005};
  int link_watchdog_cycles = 3;       // K: major cycles without a valid command -> safe hold
  RateSource rate_source = RateSource::navigation;
  // The gyro and accelerometer node is on the bus (TOM-B carries them, ch. 1): the executive
  // reads it every major cycle for the record (the ACE runs' data, docs/calibration.md) and
  // waits for it at the cycle's start. Its reading not ready holds the vehicle only with the
  // inertial rates; its failure always. Without it the rates must come from the navigation.
  // INITOM.DAT has no such record: true, TOM-B's.
  bool inertial_node = true;
  ControlLaw control_law = ControlLaw::profile;
  ThrusterAllocation allocation = ThrusterAllocation::table;
  // s: the shortest firing a valve makes (the optimal allocator rounds a shorter one to none or
  // to this); 0 to 1 major cycle.
  double min_on_time = 0.002;
  // The jets known stuck off (bit k: JETBUF channel k + 1, each in a firing table): the optimal
  // allocator never fires them. The table logic cannot leave a jet out.
  std::uint64_t failed_jets = 0;

  bool operator==(const VehicleConfig&) const = default;
};

// Every config problem: the message names the file, the line or key, and what was expected.
using ConfigError = config::ConfigError;

// The project's format (TOML, documented in config/vehicle.toml). Every key is required; an
// unknown key, a wrong type, NaN/inf or an out-of-range value is a ConfigError.
VehicleConfig load_vehicle_config(const std::filesystem::path& file);

// A sensor calibration (flatfloor-calib --fragment, docs/calibration.md) laid over `config`:
// [initom] with snrc and snrb only, both required; anything else is a ConfigError naming the file
// and line. The result is validated as the whole config is.
void apply_calibration(VehicleConfig& config, const std::filesystem::path& fragment);

// INITOM.DAT in the listing's layout: one number per record, in READ order (lines 6862-6916).
// The executive settings keep their defaults.
VehicleConfig load_initom_dat(const std::filesystem::path& file);

// Throws ConfigError naming `source` if any value is NaN, infinite or out of range, if a JETBUF
// channel appears twice in the firing tables, or if the rates come from an inertial node the
// vehicle does not have.
void validate(const VehicleConfig& config, const std::string& source);

// ACC(1), ACC(2): acceleration of the base with all thrusters along body X (Y) firing the same
// way, m/s^2 (INITOM, lines 6930-6932, with NTHRX for the listing's undefined NTHR).
double acceleration_x(const VehicleConfig& config);
double acceleration_y(const VehicleConfig& config);

// Angular acceleration of one pair of X thrusters firing as a couple, rad/s^2 (THRSTR, line 7911).
double angular_acceleration(const VehicleConfig& config);

}  // namespace flatfloor::onboard
