#include "flatfloor/mainframe/config.hpp"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <optional>
#include <variant>
#include <algorithm>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace flatfloor::mainframe {

namespace {

// The OMV's design range (report line 396) is 150-1500 nautical miles, yet the report's own
// MDLPRM.DAT (line 3142) and §2.6 (line 535: "200 kilometers ... the lowest design orbit") use
// 200 km, which is 108 nmi. The lower bound is read as 150 km so that the report's files run; the
// upper bound stays 1500 nmi. docs/omm-svx.md records the choice.
constexpr double min_altitude_km = 150.0;
constexpr double max_altitude_km = 1500.0 * 1.852;

struct Check {
  std::string_view expected;
  std::function<bool(double)> ok;
};

const Check finite{"a finite number", [](double) { return true; }};
const Check non_negative{"a finite number >= 0", [](double v) { return v >= 0.0; }};
const Check positive{"a finite number > 0", [](double v) { return v > 0.0; }};
const Check major_cycle_range{"a period in s, > 0 and <= 60",
                              [](double v) { return v > 0.0 && v <= 60.0; }};
const Check integer{"an integer", [](double v) { return std::trunc(v) == v; }};
const Check minor_step_count{"an integer from 1 to 10000", [](double v) {
                               return std::trunc(v) == v && v >= 1.0 && v <= 10000.0;
                             }};
const Check altitude_range{
    "an altitude in km from 150 to 2778 (1500 nmi)",
    [](double v) { return v >= min_altitude_km && v <= max_altitude_km; }};

using RealSlot = double& (*)(MainframeConfig&, int component);
using IntegerSlot = int& (*)(MainframeConfig&);

// One configuration value (a scalar or a 3-vector), where it lives in both file formats, and what
// a valid value is. Both loaders and validate() walk the same table, so they cannot disagree.
// Integer fields are read and checked as doubles, so every field goes through the same path.
struct Field {
  std::string_view section;   // TOML table
  std::string_view key;       // TOML key
  std::string_view dat_file;  // report file holding it, empty if the report has none
  int count;                  // 1 or 3 components, one .DAT record each
  const Check* check;
  std::variant<RealSlot, IntegerSlot> slot;

  bool is_integer() const { return std::holds_alternative<IntegerSlot>(slot); }
};

const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      {"initcon", "position", "INITCON.DAT", 3, &finite,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.initial.position[i]; }}},
      {"initcon", "velocity", "INITCON.DAT", 3, &finite,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.initial.velocity[i]; }}},
      {"initcon", "euler", "INITCON.DAT", 3, &finite,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.initial.euler[i]; }}},
      {"mdlprm", "acceleration", "MDLPRM.DAT", 3, &non_negative,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.model.acceleration[i]; }}},
      {"mdlprm", "body_rate", "MDLPRM.DAT", 3, &non_negative,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.model.body_rate[i]; }}},
      {"mdlprm", "inertia", "MDLPRM.DAT", 3, &positive,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.model.inertia[i]; }}},
      {"mdlprm", "mass", "MDLPRM.DAT", 1, &positive,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.model.mass; }}},
      {"mdlprm", "major_cycle", "MDLPRM.DAT", 1, &major_cycle_range,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.model.major_cycle; }}},
      {"mdlprm", "mode", "MDLPRM.DAT", 1, &integer,
       IntegerSlot{[](MainframeConfig& c) -> int& { return c.model.mode; }}},
      {"mdlprm", "minor_steps", "MDLPRM.DAT", 1, &minor_step_count,
       IntegerSlot{[](MainframeConfig& c) -> int& { return c.model.minor_steps; }}},
      {"mdlprm", "altitude", "MDLPRM.DAT", 1, &altitude_range,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.model.altitude; }}},
      {"svxint", "c", "SVXINT.DAT", 1, &finite,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.svx.c; }}},
      {"svxint", "l", "SVXINT.DAT", 1, &finite,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.svx.l; }}},
      {"svxint", "a", "SVXINT.DAT", 1, &finite,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.svx.a; }}},
      {"svxint", "h", "SVXINT.DAT", 1, &finite,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.svx.h; }}},
      {"svxint", "inertia", "SVXINT.DAT", 3, &positive,
       RealSlot{[](MainframeConfig& c, int i) -> double& { return c.svx.inertia[i]; }}},
      {"orbit", "gm", "", 1, &positive,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.orbit.gm; }}},
      {"orbit", "earth_radius", "", 1, &positive,
       RealSlot{[](MainframeConfig& c, int) -> double& { return c.orbit.earth_radius; }}},
  };
  return table;
}

double read_component(const Field& f, MainframeConfig& c, int i) {
  if (f.is_integer()) return std::get<IntegerSlot>(f.slot)(c);
  return std::get<RealSlot>(f.slot)(c, i);
}

void write_component(const Field& f, MainframeConfig& c, int i, double v) {
  if (f.is_integer())
    std::get<IntegerSlot>(f.slot)(c) = static_cast<int>(v);
  else
    std::get<RealSlot>(f.slot)(c, i) = v;
}

std::string full_key(const Field& f) { return fmt::format("{}.{}", f.section, f.key); }

// Checks one value and, if good, stores it; `where` is "file:line" or "file".
void accept(const Field& f, MainframeConfig& c, int i, double v, const std::string& where) {
  if (!std::isfinite(v) || !f.check->ok(v))
    throw ConfigError(fmt::format("{}: {}{}: expected {}, got {}", where, full_key(f),
                                  f.count > 1 ? fmt::format("[{}]", i) : "", f.check->expected,
                                  v));
  // Range checks keep integer fields far inside int, so the conversion below cannot wrap.
  write_component(f, c, i, v);
}

void require_readable(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the file for reading", file.string()));
}

// ---- the project's TOML format ----

std::string at(const std::filesystem::path& file, const toml::node& node) {
  return fmt::format("{}:{}", file.string(), node.source().begin.line);
}

double toml_number(const std::filesystem::path& file, const Field& f, const toml::node& node,
                   int i) {
  const auto where = at(file, node);
  const auto name = full_key(f) + (f.count > 1 ? fmt::format("[{}]", i) : "");
  if (f.is_integer()) {
    if (!node.is_integer())
      throw ConfigError(fmt::format("{}: {}: expected an integer, got a {}", where, name,
                                    toml::impl::node_type_friendly_names[static_cast<int>(
                                        node.type())]));
    return static_cast<double>(*node.value<int64_t>());
  }
  if (!node.is_number())
    throw ConfigError(fmt::format("{}: {}: expected a number, got a {}", where, name,
                                  toml::impl::node_type_friendly_names[static_cast<int>(
                                      node.type())]));
  return *node.value<double>();
}

void reject_unknown_keys(const std::filesystem::path& file, const toml::table& table,
                         std::string_view prefix, const std::vector<std::string_view>& known) {
  for (const auto& [key, node] : table) {
    if (std::find(known.begin(), known.end(), key.str()) == known.end())
      throw ConfigError(fmt::format("{}: unknown key '{}{}'", at(file, node), prefix, key.str()));
  }
}

const toml::table& section(const std::filesystem::path& file, const toml::table& root,
                           std::string_view name) {
  const auto* node = root.get(name);
  if (node == nullptr)
    throw ConfigError(fmt::format("{}: missing table [{}]", file.string(), name));
  const auto* table = node->as_table();
  if (table == nullptr)
    throw ConfigError(fmt::format("{}: '{}' must be a table", at(file, *node), name));
  return *table;
}

void read_toml_field(const std::filesystem::path& file, const toml::table& table, const Field& f,
                     MainframeConfig& c) {
  const auto* node = table.get(f.key);
  if (node == nullptr)
    throw ConfigError(fmt::format("{}:{}: missing key '{}' in [{}]", file.string(),
                                  table.source().begin.line, f.key, f.section));
  if (f.count == 1) {
    accept(f, c, 0, toml_number(file, f, *node, 0), at(file, *node));
    return;
  }
  const auto* array = node->as_array();
  if (array == nullptr || array->size() != static_cast<std::size_t>(f.count))
    throw ConfigError(fmt::format("{}: {}: expected an array of {} numbers", at(file, *node),
                                  full_key(f), f.count));
  for (int i = 0; i < f.count; ++i) {
    const auto& element = *array->get(static_cast<std::size_t>(i));
    accept(f, c, i, toml_number(file, f, element, i), at(file, element));
  }
}

bool read_toml_bool(const std::filesystem::path& file, const toml::table& table,
                    std::string_view key) {
  const auto* node = table.get(key);
  if (node == nullptr)
    throw ConfigError(fmt::format("{}:{}: missing key '{}' in [report_emulation]",
                                  file.string(), table.source().begin.line, key));
  if (!node->is_boolean())
    throw ConfigError(fmt::format("{}: report_emulation.{}: expected true or false",
                                  at(file, *node), key));
  return *node->value<bool>();
}

Integrator parse_integrator(std::string_view name, const std::string& where) {
  if (name == "report") return Integrator::report;
  if (name == "exact") return Integrator::exact;
  throw ConfigError(
      fmt::format("{}: integrator: expected \"report\" or \"exact\", got \"{}\"", where, name));
}

// ---- the report's .DAT layouts (Appendix 3) ----

// A record is "number [anything]": FORTRAN's F15.8/I1/I2 reads took the leading field and ignored
// the comment after it. A D exponent (FORTRAN's double precision) is accepted as E.
std::optional<double> leading_number(std::string_view line) {
  const auto begin = line.find_first_not_of(" \t");
  if (begin == std::string_view::npos) return std::nullopt;
  auto end = line.find_first_of(" \t\r", begin);
  std::string token(line.substr(begin, end == std::string_view::npos ? end : end - begin));
  for (auto& ch : token)
    if (ch == 'D' || ch == 'd') ch = 'E';
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size()) return std::nullopt;
  return value;
}

void read_dat_file(const std::filesystem::path& dir, std::string_view name, MainframeConfig& c) {
  const auto file = dir / name;
  require_readable(file);
  std::ifstream in(file);
  std::vector<const Field*> in_file;
  int records = 0;
  for (const auto& f : fields())
    if (f.dat_file == name) {
      in_file.push_back(&f);
      records += f.count;
    }

  std::string line;
  int line_number = 0;
  int record = 0;
  std::size_t field_index = 0;
  int component = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto where = fmt::format("{}:{}", file.string(), line_number);
    if (record == records) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      throw ConfigError(fmt::format("{}: unexpected record; {} holds {} values", where, name,
                                    records));
    }
    const Field& f = *in_file[field_index];
    const auto value = leading_number(line);
    if (!value)
      throw ConfigError(fmt::format("{}: {}{}: expected a number first on the line, got \"{}\"",
                                    where, full_key(f),
                                    f.count > 1 ? fmt::format("[{}]", component) : "", line));
    accept(f, c, component, *value, where);
    ++record;
    if (++component == f.count) {
      component = 0;
      ++field_index;
    }
  }
  if (record < records)
    throw ConfigError(fmt::format("{}: ends after {} values; expected {} ({} is next)",
                                  file.string(), record, records,
                                  full_key(*in_file[field_index])));
}

}  // namespace

double orbit_rate_from_altitude(double altitude_km, const OrbitConstants& orbit) {
  const double r = orbit.earth_radius + altitude_km;
  return std::sqrt(orbit.gm / (r * r * r));
}

double orbit_rate(const MainframeConfig& config) {
  return config.orbit_rate ? *config.orbit_rate
                           : orbit_rate_from_altitude(config.model.altitude, config.orbit);
}

void validate(const MainframeConfig& config, const std::string& source) {
  MainframeConfig scratch = config;
  for (const auto& f : fields())
    for (int i = 0; i < f.count; ++i) accept(f, scratch, i, read_component(f, scratch, i), source);
  if (config.orbit_rate && !(std::isfinite(*config.orbit_rate) && *config.orbit_rate >= 0.0))
    throw ConfigError(fmt::format("{}: orbit_rate: expected a rate in rad/s >= 0, got {}", source,
                                  *config.orbit_rate));
}

MainframeConfig load_config(const std::filesystem::path& file) {
  require_readable(file);
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}: {}", file.string(), e.source().begin.line,
                                  e.description()));
  }
  reject_unknown_keys(file, root, "",
                      {"integrator", "orbit_rate", "initcon", "mdlprm", "svxint", "orbit",
                       "report_emulation"});

  MainframeConfig c;
  for (std::string_view name : {"initcon", "mdlprm", "svxint", "orbit"}) {
    const auto& table = section(file, root, name);
    std::vector<std::string_view> known;
    for (const auto& f : fields())
      if (f.section == name) {
        known.push_back(f.key);
        read_toml_field(file, table, f, c);
      }
    reject_unknown_keys(file, table, fmt::format("{}.", name), known);
  }

  const auto& emulation = section(file, root, "report_emulation");
  reject_unknown_keys(file, emulation, "report_emulation.",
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
                                  at(file, *integrator)));
  c.integrator = parse_integrator(*integrator->value<std::string>(), at(file, *integrator));

  if (const auto* rate = root.get("orbit_rate")) {
    if (!rate->is_number() || !std::isfinite(*rate->value<double>()) ||
        *rate->value<double>() < 0.0)
      throw ConfigError(
          fmt::format("{}: orbit_rate: expected a rate in rad/s >= 0", at(file, *rate)));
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
  for (std::string_view name : {"INITCON.DAT", "MDLPRM.DAT", "SVXINT.DAT"})
    read_dat_file(dir, name, c);
  return c;
}

Integrator integrator_from_name(std::string_view name, const std::string& where) {
  return parse_integrator(name, where);
}

}  // namespace flatfloor::mainframe
