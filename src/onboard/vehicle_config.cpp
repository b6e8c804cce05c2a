#include "flatfloor/onboard/vehicle_config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <string_view>
#include <variant>
#include <vector>

#include <toml++/toml.h>

namespace flatfloor::onboard {

namespace {

constexpr double pi = 3.14159265358979323846;

struct Check {
  std::string_view expected;
  bool (*ok)(double);
};

const Check finite{"a finite number", [](double) { return true; }};
const Check non_negative{"a finite number >= 0", [](double v) { return v >= 0.0; }};
const Check positive{"a finite number > 0", [](double v) { return v > 0.0; }};
const Check major_cycle_range{"a period in s, > 0 and <= 60",
                              [](double v) { return v > 0.0 && v <= 60.0; }};
const Check thrusters_per_side{"an integer from 1 to 5 (FRTBLX(20,2) holds 4 per thruster)",
                               [](double v) { return std::trunc(v) == v && v >= 1 && v <= 5; }};
const Check degrees_of_freedom{"an integer from 3 (x, y, yaw) to 6",
                               [](double v) { return std::trunc(v) == v && v >= 3 && v <= 6; }};
// CHECK keeps every firing within one major cycle, and a count is INTEGER*2 (JETBUF).
const Check counts_per_cycle{"counts per major cycle, > 0 and <= 32767",
                             [](double v) { return v > 0.0 && v <= 32767.0; }};
const Check jet_channel{"a JETBUF channel, an integer from 1 to 40",
                        [](double v) { return std::trunc(v) == v && v >= 1 && v <= 40; }};
const Check pitch_range{"an angle in rad, > 0 and <= pi/2",
                        [](double v) { return v > 0.0 && v <= pi / 2; }};
const Check watchdog_range{"a number of major cycles, an integer from 1 to 1000",
                           [](double v) { return std::trunc(v) == v && v >= 1 && v <= 1000; }};

using RealSlot = double& (*)(VehicleConfig&, std::size_t component);
using IntegerSlot = int& (*)(VehicleConfig&, std::size_t component);
using Count = std::size_t (*)(const VehicleConfig&);

std::size_t scalar(const VehicleConfig&) { return 1; }
std::size_t triple(const VehicleConfig&) { return 3; }
std::size_t dof_count(const VehicleConfig& c) { return static_cast<std::size_t>(c.dof); }
std::size_t x_table(const VehicleConfig& c) { return 4 * static_cast<std::size_t>(c.nthrx); }
std::size_t y_table(const VehicleConfig& c) { return 4 * static_cast<std::size_t>(c.nthry); }

// One configuration value (scalar or array), where it lives in TOML and whether INITOM.DAT holds
// it, and what a valid value is. The TOML loader, the .DAT loader and validate() walk this one
// table. An array's length may depend on a field before it (DOF, NTHRX, NTHRY), so order matters.
struct Field {
  std::string_view section;
  std::string_view key;
  Count count;
  bool array;
  const Check* check;
  std::variant<RealSlot, IntegerSlot> slot;

  bool is_integer() const { return std::holds_alternative<IntegerSlot>(slot); }
};

#define REAL(member) RealSlot{[](VehicleConfig& c, std::size_t) -> double& { return c.member; }}
#define REALS(member) \
  RealSlot{[](VehicleConfig& c, std::size_t i) -> double& { return c.member[i]; }}
#define INTEGER(member) IntegerSlot{[](VehicleConfig& c, std::size_t) -> int& { return c.member; }}
#define INTEGERS(member) \
  IntegerSlot{[](VehicleConfig& c, std::size_t i) -> int& { return c.member[i]; }}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      {"initom", "mass", scalar, false, &positive, REAL(mass)},
      {"initom", "major_cycle", scalar, false, &major_cycle_range, REAL(major_cycle)},
      {"initom", "jzz", scalar, false, &positive, REAL(jzz)},
      {"initom", "thrust", scalar, false, &positive, REAL(thrust)},
      {"initom", "lx", scalar, false, &positive, REAL(lx)},
      {"initom", "ly", scalar, false, &positive, REAL(ly)},
      {"initom", "epsl", scalar, false, &non_negative, REAL(epsl)},
      {"initom", "epsa", scalar, false, &non_negative, REAL(epsa)},
      {"initom", "ul", scalar, false, &positive, REAL(ul)},
      {"initom", "ua", scalar, false, &positive, REAL(ua)},
      {"initom", "nthrx", scalar, false, &thrusters_per_side, INTEGER(nthrx)},
      {"initom", "nthry", scalar, false, &thrusters_per_side, INTEGER(nthry)},
      {"initom", "dof", scalar, false, &degrees_of_freedom, INTEGER(dof)},
      {"initom", "sclx", scalar, false, &counts_per_cycle, REAL(sclx)},
      {"initom", "scly", scalar, false, &counts_per_cycle, REAL(scly)},
      {"initom", "snrc", triple, true, &finite, REALS(snrc)},
      {"initom", "snrb", triple, true, &finite, REALS(snrb)},
      {"initom", "navcal", triple, true, &finite, REALS(navcal)},
      {"initom", "navoff", triple, true, &finite, REALS(navoff)},
      {"initom", "mtrpcl", triple, true, &finite, REALS(mtrpcl)},
      {"initom", "mtrpof", triple, true, &finite, REALS(mtrpof)},
      {"initom", "mtrvcl", triple, true, &finite, REALS(mtrvcl)},
      {"initom", "mtrvof", triple, true, &finite, REALS(mtrvof)},
      {"initom", "daccal", triple, true, &finite, REALS(daccal)},
      {"initom", "daccof", triple, true, &finite, REALS(daccof)},
      {"initom", "postn", dof_count, true, &finite, REALS(postn)},
      {"initom", "frtblx", x_table, true, &jet_channel, INTEGERS(frtblx)},
      {"initom", "frtbly", y_table, true, &jet_channel, INTEGERS(frtbly)},
      {"executive", "epsl_rate", scalar, false, &non_negative, REAL(epsl_rate)},
      {"executive", "epsa_rate", scalar, false, &non_negative, REAL(epsa_rate)},
      {"executive", "z_limit", scalar, false, &positive, REAL(z_limit)},
      {"executive", "pitch_limit", scalar, false, &pitch_range, REAL(pitch_limit)},
      {"executive", "stopped_rate", triple, true, &non_negative, REALS(stopped_rate)},
      {"executive", "link_watchdog_cycles", scalar, false, &watchdog_range,
       INTEGER(link_watchdog_cycles)},
  };
  return table;
}

#undef REAL
#undef REALS
#undef INTEGER
#undef INTEGERS

const Field& field_named(std::string_view key) {
  const auto& table = fields();
  return *std::find_if(table.begin(), table.end(), [&](const Field& f) { return f.key == key; });
}

// INITOM reads SNRC(K), SNRB(K) with one F15.8 per READ, so FORTRAN's format reversion puts
// each value on a record of its own, pairs interleaved (lines 6880-6898).
struct DatGroup {
  std::string_view first;
  std::string_view second;  // empty: not interleaved
};
const std::vector<DatGroup>& dat_layout() {
  static const std::vector<DatGroup> layout = {
      {"mass", ""},    {"major_cycle", ""}, {"jzz", ""},     {"thrust", ""},  {"lx", ""},
      {"ly", ""},      {"epsl", ""},        {"epsa", ""},    {"ul", ""},      {"ua", ""},
      {"nthrx", ""},   {"nthry", ""},       {"dof", ""},     {"sclx", ""},    {"scly", ""},
      {"snrc", "snrb"}, {"navcal", "navoff"}, {"mtrpcl", "mtrpof"}, {"mtrvcl", "mtrvof"},
      {"daccal", "daccof"}, {"postn", ""},  {"frtblx", ""},  {"frtbly", ""},
  };
  return layout;
}

double read_component(const Field& f, VehicleConfig& c, std::size_t i) {
  if (f.is_integer()) return std::get<IntegerSlot>(f.slot)(c, i);
  return std::get<RealSlot>(f.slot)(c, i);
}

std::string component_name(const Field& f, std::size_t i) {
  return f.array ? fmt::format("{}.{}[{}]", f.section, f.key, i)
                 : fmt::format("{}.{}", f.section, f.key);
}

// Checks one value and, if good, stores it; `where` is "file:line" or "file".
void accept(const Field& f, VehicleConfig& c, std::size_t i, double v, const std::string& where) {
  if (!std::isfinite(v) || !f.check->ok(v))
    throw ConfigError(fmt::format("{}: {}: expected {}, got {}", where, component_name(f, i),
                                  f.check->expected, v));
  // The checks keep integer fields far inside int, so the conversion cannot wrap.
  if (f.is_integer())
    std::get<IntegerSlot>(f.slot)(c, i) = static_cast<int>(v);
  else
    std::get<RealSlot>(f.slot)(c, i) = v;
}

void check_channels_unique(const VehicleConfig& c, const std::string& source) {
  std::array<bool, jet_channel_count + 1> used{};
  const auto claim = [&](const auto& table, std::size_t n, std::string_view key) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto channel = static_cast<std::size_t>(table[i]);
      if (used[channel])
        throw ConfigError(fmt::format("{}: initom.{}[{}]: JETBUF channel {} is already used by "
                                      "another firing-table entry; expected each channel once",
                                      source, key, i, channel));
      used[channel] = true;
    }
  };
  claim(c.frtblx, x_table(c), "frtblx");
  claim(c.frtbly, y_table(c), "frtbly");
}

std::ifstream open_for_reading(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(fmt::format("{}: cannot open the file for reading", file.string()));
  return in;
}

// ---- TOML ----

std::string at(const std::filesystem::path& file, const toml::node& node) {
  return fmt::format("{}:{}", file.string(), node.source().begin.line);
}

std::string_view type_name(const toml::node& node) {
  return toml::impl::node_type_friendly_names[static_cast<int>(node.type())];
}

double toml_number(const std::filesystem::path& file, const Field& f, const toml::node& node,
                   std::size_t i) {
  if (f.is_integer()) {
    if (!node.is_integer())
      throw ConfigError(fmt::format("{}: {}: expected an integer, got a {}", at(file, node),
                                    component_name(f, i), type_name(node)));
    return static_cast<double>(*node.value<int64_t>());
  }
  if (!node.is_number())
    throw ConfigError(fmt::format("{}: {}: expected a number, got a {}", at(file, node),
                                  component_name(f, i), type_name(node)));
  return *node.value<double>();
}

void reject_unknown_keys(const std::filesystem::path& file, const toml::table& table,
                         std::string_view prefix, const std::vector<std::string_view>& known) {
  for (const auto& [key, node] : table)
    if (std::find(known.begin(), known.end(), key.str()) == known.end())
      throw ConfigError(fmt::format("{}: unknown key '{}{}'", at(file, node), prefix, key.str()));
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
                     VehicleConfig& c) {
  const auto* node = table.get(f.key);
  if (node == nullptr)
    throw ConfigError(fmt::format("{}:{}: missing key '{}' in [{}]", file.string(),
                                  table.source().begin.line, f.key, f.section));
  if (!f.array) {
    accept(f, c, 0, toml_number(file, f, *node, 0), at(file, *node));
    return;
  }
  const auto n = f.count(c);
  const auto* array = node->as_array();
  if (array == nullptr || array->size() != n)
    throw ConfigError(fmt::format("{}: {}.{}: expected an array of {} {}", at(file, *node),
                                  f.section, f.key, n, f.is_integer() ? "integers" : "numbers"));
  for (std::size_t i = 0; i < n; ++i) {
    const auto& element = *array->get(i);
    accept(f, c, i, toml_number(file, f, element, i), at(file, element));
  }
}

RateSource parse_rate_source(const std::filesystem::path& file, const toml::table& table) {
  const auto* node = table.get("rate_source");
  if (node == nullptr)
    throw ConfigError(fmt::format("{}:{}: missing key 'rate_source' in [executive]",
                                  file.string(), table.source().begin.line));
  const auto name = node->value<std::string>();
  if (name == "navigation") return RateSource::navigation;
  if (name == "inertial") return RateSource::inertial;
  throw ConfigError(fmt::format("{}: executive.rate_source: expected \"navigation\" or "
                                "\"inertial\", got {}",
                                at(file, *node),
                                name ? fmt::format("\"{}\"", *name)
                                     : fmt::format("a {}", type_name(*node))));
}

// ---- INITOM.DAT ----

// A record is "number [anything]": F15.8 and I2 took the leading field. A D exponent (FORTRAN's
// double precision) is read as E.
std::optional<double> leading_number(std::string_view line) {
  const auto begin = line.find_first_not_of(" \t");
  if (begin == std::string_view::npos) return std::nullopt;
  const auto end = line.find_first_of(" \t\r", begin);
  std::string token(line.substr(begin, end == std::string_view::npos ? end : end - begin));
  std::replace_if(token.begin(), token.end(), [](char ch) { return ch == 'D' || ch == 'd'; },
                  'E');
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size()) return std::nullopt;
  return value;
}

class DatReader {
 public:
  explicit DatReader(const std::filesystem::path& file)
      : file_(file), in_(open_for_reading(file)) {}

  void read(const Field& f, VehicleConfig& c, std::size_t i) {
    std::string line;
    if (!std::getline(in_, line))
      throw ConfigError(fmt::format("{}: ends after {} records; expected {} next", file_.string(),
                                    line_, component_name(f, i)));
    ++line_;
    const auto where = fmt::format("{}:{}", file_.string(), line_);
    const auto value = leading_number(line);
    if (!value)
      throw ConfigError(fmt::format("{}: {}: expected a number first on the line, got \"{}\"",
                                    where, component_name(f, i), line));
    accept(f, c, i, *value, where);
  }

  void expect_end() {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_;
      if (line.find_first_not_of(" \t\r") != std::string::npos)
        throw ConfigError(fmt::format("{}:{}: unexpected record after the last firing-table "
                                      "entry",
                                      file_.string(), line_));
    }
  }

 private:
  std::filesystem::path file_;
  std::ifstream in_;
  int line_ = 0;
};

}  // namespace

double acceleration_x(const VehicleConfig& config) {
  return 2.0 * config.nthrx * config.thrust / config.mass;
}

double acceleration_y(const VehicleConfig& config) {
  return 2.0 * config.nthry * config.thrust / config.mass;
}

double angular_acceleration(const VehicleConfig& config) {
  return 2.0 * config.thrust * config.lx / config.jzz;
}

void validate(const VehicleConfig& config, const std::string& source) {
  VehicleConfig scratch = config;
  for (const auto& f : fields())
    for (std::size_t i = 0; i < f.count(scratch); ++i)
      accept(f, scratch, i, read_component(f, scratch, i), source);
  check_channels_unique(config, source);
}

VehicleConfig load_vehicle_config(const std::filesystem::path& file) {
  open_for_reading(file);  // our message for a missing file, not toml++'s
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}: {}", file.string(), e.source().begin.line,
                                  e.description()));
  }
  reject_unknown_keys(file, root, "", {"initom", "executive"});

  VehicleConfig c;
  for (std::string_view name : {"initom", "executive"}) {
    const auto& table = section(file, root, name);
    std::vector<std::string_view> known;
    for (const auto& f : fields())
      if (f.section == name) {
        known.push_back(f.key);
        read_toml_field(file, table, f, c);
      }
    if (name == "executive") {
      known.push_back("rate_source");
      c.rate_source = parse_rate_source(file, table);
    }
    reject_unknown_keys(file, table, fmt::format("{}.", name), known);
  }
  check_channels_unique(c, file.string());
  return c;
}

VehicleConfig load_initom_dat(const std::filesystem::path& file) {
  DatReader reader(file);
  VehicleConfig c;
  for (const auto& group : dat_layout()) {
    const Field& first = field_named(group.first);
    const std::size_t n = first.count(c);
    for (std::size_t i = 0; i < n; ++i) {
      reader.read(first, c, i);
      if (!group.second.empty()) reader.read(field_named(group.second), c, i);
    }
  }
  reader.expect_end();
  check_channels_unique(c, file.string());
  return c;
}

}  // namespace flatfloor::onboard
