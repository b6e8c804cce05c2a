#pragma once
// The mainframe's configuration: the report's INITCON.DAT, MDLPRM.DAT and SVXINT.DAT (Appendix 3),
// plus the orbit constants ANGFRE hard-codes and the choice of integrator.

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "flatfloor/config/error.hpp"

namespace flatfloor::mainframe {

// INITCON.DAT: the OMV's initial state relative to the target, LVF.
struct InitialConditions {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // POS, m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // VEL, m/s
  Eigen::Vector3d euler = Eigen::Vector3d::Zero();     // EUL: roll, pitch, yaw, rad
};

// MDLPRM.DAT: the OMV model's parameters.
struct ModelParameters {
  Eigen::Vector3d acceleration{0.075, 0.075, 0.075};            // ACC, m/s^2 along body 1, 2, 3
  Eigen::Vector3d body_rate{0.52359878, 0.52359878, 0.52359878};  // WVB, rad/s about body 1, 2, 3
  Eigen::Vector3d inertia{7048.37, 3713.95, 3713.95};           // III, principal moments, kg m^2
  double mass = 3282.75;                                        // kg
  double major_cycle = 0.1;                                     // CYCLE, s
  int mode = 1;                                                 // MODE: 1 position, 0 rate control
  int minor_steps = 10;                                         // STEP: minor steps per major cycle
  double altitude = 200.0;                                      // ORBIT, km
};

// SVXINT.DAT: the flat floor's geometry at the start (ch. 3.3, Figures 3-5 and 3-6).
struct SvxParameters {
  double c = 0.5588;   // CC, m
  double l = 0.762;    // LL, m
  double a = 11.668;   // AA, m
  double h = 2.4384;   // HH, m
  // IINV: the file holds the principal moments I (kg m^2); SVX inverts them.
  Eigen::Vector3d inertia{7048.37, 3713.95, 3713.95};
};

// ANGFRE's constants (listing lines 187-189): W = sqrt(GM / (R + H)^3).
struct OrbitConstants {
  double gm = 398.86e3;         // km^3/s^2; the listing's 398.86 (true GM is 398.6004e3)
  double earth_radius = 6370.0;  // km
};

enum class Integrator { report, exact };

// What the printed FORTRAN really does, reproduced only by Integrator::report (docs/omm-svx.md).
struct ReportEmulation {
  bool single_precision_minor_step = true;  // H is REAL*4 in MOTION/SOLVE and ADAM
  bool innit_zeroes_first_acceleration = true;  // INNIT's DO J = 1,6 writes past the 3-row AA
};

struct MainframeConfig {
  InitialConditions initial;
  ModelParameters model;
  SvxParameters svx;
  OrbitConstants orbit;
  Integrator integrator = Integrator::exact;
  ReportEmulation report_emulation;
  std::optional<double> orbit_rate;  // rad/s; replaces the rate computed from the altitude
};

// Every config problem: the message names the file, the line or key, and what was expected.
using ConfigError = config::ConfigError;

// Orbit rate from altitude by ANGFRE's formula, in double, rad/s.
double orbit_rate_from_altitude(double altitude_km, const OrbitConstants& orbit);
// The same as the listing evaluates it (lines 184-189): ALT, R3 and W are REAL*8, but the
// constants 0.001, 6.370 (R) and 398.86 (GM) are REAL*4 literals, each widened from single
// precision. At 200 km: 0.0011859386175920282, 6.3e-11 above the double value.
double orbit_rate_as_listed(double altitude_km, const OrbitConstants& orbit);

// The rate the model uses: the override if given, else ANGFRE's: as listed for
// Integrator::report (so that it reproduces the 1984 code), in double for Integrator::exact.
double orbit_rate(const MainframeConfig& config);

// The project's own format (TOML, documented in config/mainframe.toml). Every key is required
// but orbit_rate; a missing or unknown key, a wrong type or an out-of-range value is an error.
MainframeConfig load_config(const std::filesystem::path& file);

// A folder with INITCON.DAT, MDLPRM.DAT and SVXINT.DAT in the report's layouts (Appendix 3).
MainframeConfig load_dat_dir(const std::filesystem::path& dir);

// "report" or "exact"; anything else is a ConfigError naming `where`.
Integrator integrator_from_name(std::string_view name, const std::string& where);

// Throws ConfigError naming `source` if any value is NaN, infinite or out of range.
void validate(const MainframeConfig& config, const std::string& source);

}  // namespace flatfloor::mainframe
