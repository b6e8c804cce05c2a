#include "flatfloor/mainframe/config.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string_view>
#include <vector>

#include "flatfloor/config/dat_records.hpp"
#include "flatfloor/config/field_table.hpp"
#include "flatfloor/config/toml_table.hpp"

namespace flatfloor::mainframe {

namespace {

using config::Check;
using Field = config::Field<MainframeConfig>;
using RealSlot = Field::RealSlot;
using IntegerSlot = Field::IntegerSlot;

// The OMV's design range (report line 396) is 150-1500 nautical miles, yet the report's own
// MDLPRM.DAT (line 3142) and §2.6 (line 535: "200 kilometers ... the lowest design orbit") use
// 200 km, which is 108 nmi. The lower bound is read as 150 km so that the report's files run; the
// upper bound stays 1500 nmi. docs/omm-svx.md records the choice.
constexpr double min_altitude_km = 150.0;
constexpr double max_altitude_km = 1500.0 * 1.852;

// MODE travels as a 16-bit word (ch. 3.1); any value but 0 means position control.
const Check mode_word{"an integer from -32768 to 32767 (0 rate, otherwise position control)",
                      [](double v) { return std::trunc(v) == v && v >= -32768 && v <= 32767; }};
const Check minor_step_count{"an integer from 1 to 10000", [](double v) {
                               return std::trunc(v) == v && v >= 1.0 && v <= 10000.0;
                             }};
// Bounds that keep every finite input inside what the model can integrate: the CW equations are a
// proximity model, and exp(hM) needs a finite |M|. Generous by orders of magnitude over the OMV's
// own figures (Table 2-1, MDLPRM.DAT).
const Check lvf_position{"a position in m within +/-1e6",
                         [](double v) { return std::abs(v) <= 1e6; }};
const Check lvf_velocity{"a velocity in m/s within +/-1e4",
                         [](double v) { return std::abs(v) <= 1e4; }};
const Check euler_angle{"an angle in rad within +/-1000",
                        [](double v) { return std::abs(v) <= 1e3; }};
const Check body_acceleration{"an acceleration in m/s^2 from 0 to 100",
                              [](double v) { return v >= 0.0 && v <= 100.0; }};
const Check body_rate{"a rate in rad/s from 0 to 10", [](double v) { return v >= 0.0 && v <= 10.0; }};
const Check mass_property{"a number > 0 and <= 1e9", [](double v) { return v > 0.0 && v <= 1e9; }};
const Check floor_length{"a length in m within +/-1000",
                         [](double v) { return std::abs(v) <= 1e3; }};
const Check gravitational_parameter{"a GM in km^3/s^2, > 0 and <= 1e9",
                                    [](double v) { return v > 0.0 && v <= 1e9; }};
const Check planet_radius{"a radius in km, > 0 and <= 1e6",
                          [](double v) { return v > 0.0 && v <= 1e6; }};

const Check altitude_range{
    "an altitude in km from 150 to 2778 (1500 nmi)",
    [](double v) { return v >= min_altitude_km && v <= max_altitude_km; }};

// Each scalar or 3-vector is one .DAT record per component.
const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      {"initcon", "position", 3, &lvf_position,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& {
         return c.initial.position[i];
       }}},
      {"initcon", "velocity", 3, &lvf_velocity,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& {
         return c.initial.velocity[i];
       }}},
      {"initcon", "euler", 3, &euler_angle,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& { return c.initial.euler[i]; }}},
      {"mdlprm", "acceleration", 3, &body_acceleration,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& {
         return c.model.acceleration[i];
       }}},
      {"mdlprm", "body_rate", 3, &body_rate,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& { return c.model.body_rate[i]; }}},
      {"mdlprm", "inertia", 3, &mass_property,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& { return c.model.inertia[i]; }}},
      {"mdlprm", "mass", 1, &mass_property,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.model.mass; }}},
      {"mdlprm", "major_cycle", 1, &config::major_cycle_period,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.model.major_cycle; }}},
      {"mdlprm", "mode", 1, &mode_word,
       IntegerSlot{[](MainframeConfig& c, std::size_t) -> int& { return c.model.mode; }}},
      {"mdlprm", "minor_steps", 1, &minor_step_count,
       IntegerSlot{[](MainframeConfig& c, std::size_t) -> int& { return c.model.minor_steps; }}},
      {"mdlprm", "altitude", 1, &altitude_range,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.model.altitude; }}},
      {"svxint", "c", 1, &floor_length,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.svx.c; }}},
      {"svxint", "l", 1, &floor_length,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.svx.l; }}},
      {"svxint", "a", 1, &floor_length,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.svx.a; }}},
      {"svxint", "h", 1, &floor_length,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.svx.h; }}},
      {"svxint", "inertia", 3, &mass_property,
       RealSlot{[](MainframeConfig& c, std::size_t i) -> double& { return c.svx.inertia[i]; }}},
      {"orbit", "gm", 1, &gravitational_parameter,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.orbit.gm; }}},
      {"orbit", "earth_radius", 1, &planet_radius,
       RealSlot{[](MainframeConfig& c, std::size_t) -> double& { return c.orbit.earth_radius; }}},
  };
  return table;
}

// Each report file holds one TOML table's fields, in table order; [orbit] has no file.
struct DatFile {
  std::string_view name;
  std::string_view section;
};
constexpr std::array<DatFile, 3> dat_files{
    {{"INITCON.DAT", "initcon"}, {"MDLPRM.DAT", "mdlprm"}, {"SVXINT.DAT", "svxint"}}};

// ---- the project's TOML format ----

bool read_toml_bool(const std::filesystem::path& file, const toml::table& table,
                    std::string_view key) {
  const auto& node = config::require_key(file, table, "report_emulation", key);
  if (!node.is_boolean())
    throw ConfigError(fmt::format("{}: report_emulation.{}: expected true or false",
                                  config::at(file, node), key));
  return *node.value<bool>();
}

Integrator parse_integrator(std::string_view name, const std::string& where) {
  if (name == "report") return Integrator::report;
  if (name == "exact") return Integrator::exact;
  throw ConfigError(
      fmt::format("{}: integrator: expected \"report\" or \"exact\", got \"{}\"", where, name));
}

// ---- the report's .DAT layouts (Appendix 3) ----

void read_dat_file(const std::filesystem::path& dir, const DatFile& dat, MainframeConfig& c) {
  const auto file = dir / dat.name;
  config::DatReader reader(file);
  int records = 0;
  for (const auto& f : fields())
    if (f.section == dat.section) records += static_cast<int>(f.count.of(c));

  for (const auto& f : fields()) {
    if (f.section != dat.section) continue;
    for (std::size_t i = 0; i < f.count.of(c); ++i)
      if (!reader.read(f, c, i))
        throw ConfigError(fmt::format("{}: ends after {} values; expected {} ({} is next)",
                                      file.string(), reader.records_read(), records, f.name()));
  }
  if (const auto line = reader.line_of_extra_record())
    throw ConfigError(fmt::format("{}:{}: unexpected record; {} holds {} values", file.string(),
                                  *line, dat.name, records));
}

}  // namespace

double orbit_rate_from_altitude(double altitude_km, const OrbitConstants& orbit) {
  const double r = orbit.earth_radius + altitude_km;
  return std::sqrt(orbit.gm / (r * r * r));
}

double orbit_rate_as_listed(double altitude_km, const OrbitConstants& orbit) {
  const auto real4 = [](double literal) { return static_cast<double>(static_cast<float>(literal)); };
  // The listing's units: ALT and R in 10^3 km, GM in 10^9 km^3/s^2, the 0.001 back to rad/s.
  const double alt = altitude_km * real4(0.001);
  const double r = real4(orbit.earth_radius * 1e-3) + alt;
  const double r3 = r * r * r;
  return std::sqrt(real4(orbit.gm * 1e-3) / r3) * real4(0.001);
}

double orbit_rate(const MainframeConfig& config) {
  if (config.orbit_rate) return *config.orbit_rate;
  return config.integrator == Integrator::report
             ? orbit_rate_as_listed(config.model.altitude, config.orbit)
             : orbit_rate_from_altitude(config.model.altitude, config.orbit);
}

namespace {
// The override replaces ANGFRE's rate; ch. 2.6 (line 556) tried 1.0 rad/s, ten times that is
// still integrable, and a bound keeps exp(hM) finite.
bool valid_orbit_rate(double w) { return std::isfinite(w) && w >= 0.0 && w <= 10.0; }
}  // namespace

void validate(const MainframeConfig& config, const std::string& source) {
  config::validate_fields(fields(), config, source);
  if (config.orbit_rate && !valid_orbit_rate(*config.orbit_rate))
    throw ConfigError(fmt::format("{}: orbit_rate: expected a rate in rad/s >= 0 and <= 10, got {}",
                                  source, *config.orbit_rate));
}

MainframeConfig load_config(const std::filesystem::path& file) {
  const toml::table root = config::parse_toml_file(file);
  config::reject_unknown_keys(file, root, "",
                              {"integrator", "orbit_rate", "initcon", "mdlprm", "svxint", "orbit",
                               "report_emulation"});

  MainframeConfig c;
  for (std::string_view name : {"initcon", "mdlprm", "svxint", "orbit"}) {
    const auto& table = config::section(file, root, name);
    config::reject_unknown_keys(file, table, name,
                                config::read_toml_fields(file, table, name, fields(), c));
  }

  const auto& emulation = config::section(file, root, "report_emulation");
  config::reject_unknown_keys(file, emulation, "report_emulation",
                              {"single_precision_minor_step", "innit_zeroes_first_acceleration"});
  c.report_emulation.single_precision_minor_step =
      read_toml_bool(file, emulation, "single_precision_minor_step");
  c.report_emulation.innit_zeroes_first_acceleration =
      read_toml_bool(file, emulation, "innit_zeroes_first_acceleration");

  const auto* integrator = root.get("integrator");
  if (integrator == nullptr)
    throw ConfigError(fmt::format("{}: missing key 'integrator'", file.string()));
  if (!integrator->is_string())
    throw ConfigError(fmt::format("{}: integrator: expected \"report\" or \"exact\"",
                                  config::at(file, *integrator)));
  c.integrator =
      parse_integrator(*integrator->value<std::string>(), config::at(file, *integrator));

  if (const auto* rate = root.get("orbit_rate")) {
    if (!rate->is_number() || !valid_orbit_rate(*rate->value<double>()))
      throw ConfigError(fmt::format("{}: orbit_rate: expected a rate in rad/s >= 0 and <= 10",
                                    config::at(file, *rate)));
    c.orbit_rate = *rate->value<double>();
  }
  return c;
}

MainframeConfig load_dat_dir(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir))
    throw ConfigError(fmt::format("{}: not a directory (expected one holding INITCON.DAT, "
                                  "MDLPRM.DAT and SVXINT.DAT)",
                                  dir.string()));
  MainframeConfig c;
  for (const auto& dat : dat_files) read_dat_file(dir, dat, c);
  return c;
}

Integrator integrator_from_name(std::string_view name, const std::string& where) {
  return parse_integrator(name, where);
}

}  // namespace flatfloor::mainframe
