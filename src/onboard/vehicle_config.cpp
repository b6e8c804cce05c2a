#include "flatfloor/onboard/vehicle_config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <string_view>
#include <vector>

#include "flatfloor/config/dat_records.hpp"
#include "flatfloor/config/field_table.hpp"
#include "flatfloor/config/toml_table.hpp"

namespace flatfloor::onboard {

namespace {

constexpr double pi = 3.14159265358979323846;

using config::Check;
using config::finite;
using config::major_cycle_period;
using config::non_negative;
using config::positive;
using Field = config::Field<VehicleConfig>;
using RealSlot = Field::RealSlot;
using IntegerSlot = Field::IntegerSlot;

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

// The lengths of postn, frtblx and frtbly, which the table therefore lists after DOF and NTHR.
std::size_t dof_count(const VehicleConfig& c) { return static_cast<std::size_t>(c.dof); }
std::size_t x_table(const VehicleConfig& c) { return 4 * static_cast<std::size_t>(c.nthrx); }
std::size_t y_table(const VehicleConfig& c) { return 4 * static_cast<std::size_t>(c.nthry); }

#define REAL(member) RealSlot{[](VehicleConfig& c, std::size_t) -> double& { return c.member; }}
#define REALS(member) \
  RealSlot{[](VehicleConfig& c, std::size_t i) -> double& { return c.member[i]; }}
#define INTEGER(member) IntegerSlot{[](VehicleConfig& c, std::size_t) -> int& { return c.member; }}
#define INTEGERS(member) \
  IntegerSlot{[](VehicleConfig& c, std::size_t i) -> int& { return c.member[i]; }}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      {"initom", "mass", 1, &positive, REAL(mass)},
      {"initom", "major_cycle", 1, &major_cycle_period, REAL(major_cycle)},
      {"initom", "jzz", 1, &positive, REAL(jzz)},
      {"initom", "thrust", 1, &positive, REAL(thrust)},
      {"initom", "lx", 1, &positive, REAL(lx)},
      {"initom", "ly", 1, &positive, REAL(ly)},
      {"initom", "epsl", 1, &non_negative, REAL(epsl)},
      {"initom", "epsa", 1, &non_negative, REAL(epsa)},
      {"initom", "ul", 1, &positive, REAL(ul)},
      {"initom", "ua", 1, &positive, REAL(ua)},
      {"initom", "nthrx", 1, &thrusters_per_side, INTEGER(nthrx)},
      {"initom", "nthry", 1, &thrusters_per_side, INTEGER(nthry)},
      {"initom", "dof", 1, &degrees_of_freedom, INTEGER(dof)},
      {"initom", "sclx", 1, &counts_per_cycle, REAL(sclx)},
      {"initom", "scly", 1, &counts_per_cycle, REAL(scly)},
      {"initom", "snrc", 3, &finite, REALS(snrc)},
      {"initom", "snrb", 3, &finite, REALS(snrb)},
      {"initom", "navcal", 3, &finite, REALS(navcal)},
      {"initom", "navoff", 3, &finite, REALS(navoff)},
      {"initom", "mtrpcl", 3, &finite, REALS(mtrpcl)},
      {"initom", "mtrpof", 3, &finite, REALS(mtrpof)},
      {"initom", "mtrvcl", 3, &finite, REALS(mtrvcl)},
      {"initom", "mtrvof", 3, &finite, REALS(mtrvof)},
      {"initom", "daccal", 3, &finite, REALS(daccal)},
      {"initom", "daccof", 3, &finite, REALS(daccof)},
      {"initom", "postn", dof_count, &finite, REALS(postn)},
      {"initom", "frtblx", x_table, &jet_channel, INTEGERS(frtblx)},
      {"initom", "frtbly", y_table, &jet_channel, INTEGERS(frtbly)},
      {"executive", "epsl_rate", 1, &non_negative, REAL(epsl_rate)},
      {"executive", "epsa_rate", 1, &non_negative, REAL(epsa_rate)},
      {"executive", "z_limit", 1, &positive, REAL(z_limit)},
      {"executive", "pitch_limit", 1, &pitch_range, REAL(pitch_limit)},
      {"executive", "stopped_rate", 3, &non_negative, REALS(stopped_rate)},
      {"executive", "link_watchdog_cycles", 1, &watchdog_range,
       INTEGER(link_watchdog_cycles)},
      {"executive", "min_on_time", 1, &non_negative, REAL(min_on_time)},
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

// Every failed jet must be a firing-table entry's channel.
void check_failed_jets(const VehicleConfig& c, const std::string& source) {
  std::uint64_t tables = 0;
  for (std::size_t i = 0; i < x_table(c); ++i) tables |= std::uint64_t{1} << (c.frtblx[i] - 1);
  for (std::size_t i = 0; i < y_table(c); ++i) tables |= std::uint64_t{1} << (c.frtbly[i] - 1);
  const auto stray = c.failed_jets & ~tables;
  if (stray != 0)
    throw ConfigError(fmt::format("{}: executive.failed_jets: channel {} is in no firing table; "
                                  "expected a channel of frtblx or frtbly",
                                  source, std::countr_zero(stray) + 1));
}

// ---- TOML ----

// An [executive] key whose value is one of two names, `first` or `second`: true for `second`.
bool second_of_two_names(const std::filesystem::path& file, const toml::table& table,
                         std::string_view key, std::string_view first, std::string_view second) {
  const auto& node = config::require_key(file, table, "executive", key);
  const auto name = node.value<std::string>();
  if (name == first) return false;
  if (name == second) return true;
  throw ConfigError(fmt::format("{}: executive.{}: expected \"{}\" or \"{}\", got {}",
                                config::at(file, node), key, first, second,
                                name ? fmt::format("\"{}\"", *name)
                                     : fmt::format("a {}", config::type_name(node))));
}

// executive.failed_jets: a list of JETBUF channels, any length; the firing tables are checked in
// validate().
std::uint64_t read_failed_jets(const std::filesystem::path& file, const toml::table& table) {
  const auto& node = config::require_key(file, table, "executive", "failed_jets");
  const auto* list = node.as_array();
  if (list == nullptr)
    throw ConfigError(fmt::format("{}: executive.failed_jets: expected a list of JETBUF channels, "
                                  "got a {}",
                                  config::at(file, node), config::type_name(node)));
  std::uint64_t mask = 0;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const auto& element = *list->get(i);
    const auto name = fmt::format("executive.failed_jets[{}]", i);
    const double v = config::toml_number(file, element, name, true);
    if (!jet_channel.ok(v))
      throw ConfigError(fmt::format("{}: {}: expected {}, got {}", config::at(file, element), name,
                                    jet_channel.expected, v));
    mask |= std::uint64_t{1} << (static_cast<int>(v) - 1);
  }
  return mask;
}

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
  config::validate_fields(fields(), config, source);
  check_channels_unique(config, source);
  check_failed_jets(config, source);
  if (config.min_on_time > config.major_cycle)
    throw ConfigError(fmt::format("{}: executive.min_on_time is {} s; expected at most the major "
                                  "cycle ({} s)",
                                  source, config.min_on_time, config.major_cycle));
  if (config.rate_source == RateSource::inertial && !config.inertial_node)
    throw ConfigError(fmt::format("{}: executive.rate_source is \"inertial\" but "
                                  "executive.inertial_node is false; expected an inertial node "
                                  "for inertial rates",
                                  source));
}

VehicleConfig load_vehicle_config(const std::filesystem::path& file) {
  const toml::table root = config::parse_toml_file(file);
  config::reject_unknown_keys(file, root, "", {"initom", "executive"});

  VehicleConfig c;
  for (std::string_view name : {"initom", "executive"}) {
    const auto& table = config::section(file, root, name);
    auto known = config::read_toml_fields(file, table, name, fields(), c);
    if (name == "executive") {
      known.insert(known.end(),
                   {"rate_source", "inertial_node", "control_law", "allocation", "failed_jets"});
      c.rate_source = second_of_two_names(file, table, "rate_source", "navigation", "inertial")
                          ? RateSource::inertial
                          : RateSource::navigation;
      const auto& node = config::require_key(file, table, "executive", "inertial_node");
      const auto inertial_node = node.value<bool>();
      if (!node.is_boolean() || !inertial_node)
        throw ConfigError(fmt::format("{}: executive.inertial_node: expected true or false, got a {}",
                                      config::at(file, node), config::type_name(node)));
      c.inertial_node = *inertial_node;
      c.control_law = second_of_two_names(file, table, "control_law", "profile", "report")
                          ? ControlLaw::report
                          : ControlLaw::profile;
      c.allocation = second_of_two_names(file, table, "allocation", "table", "optimal")
                         ? ThrusterAllocation::optimal
                         : ThrusterAllocation::table;
      c.failed_jets = read_failed_jets(file, table);
    }
    config::reject_unknown_keys(file, table, name, known);
  }
  validate(c, file.string());
  return c;
}

void apply_calibration(VehicleConfig& c, const std::filesystem::path& file) {
  const toml::table root = config::parse_toml_file(file);
  config::reject_unknown_keys(file, root, "", {"initom"});
  const auto& table = config::section(file, root, "initom");
  std::vector<Field> sensors;
  for (const auto& f : fields())
    if (f.key == "snrc" || f.key == "snrb") sensors.push_back(f);
  config::reject_unknown_keys(file, table, "initom",
                              config::read_toml_fields(file, table, "initom", sensors, c));
  validate(c, file.string());
}

VehicleConfig load_initom_dat(const std::filesystem::path& file) {
  config::DatReader reader(file);
  VehicleConfig c;
  const auto read = [&](const Field& f, std::size_t i) {
    if (!reader.read(f, c, i))
      throw ConfigError(fmt::format("{}: ends after {} records; expected {} next", file.string(),
                                    reader.records_read(), f.component_name(i)));
  };
  for (const auto& group : dat_layout()) {
    const Field& first = field_named(group.first);
    for (std::size_t i = 0; i < first.count.of(c); ++i) {
      read(first, i);
      if (!group.second.empty()) read(field_named(group.second), i);
    }
  }
  if (const auto line = reader.line_of_extra_record())
    throw ConfigError(fmt::format("{}:{}: unexpected record after the last firing-table entry",
                                  file.string(), *line));
  check_channels_unique(c, file.string());
  return c;
}

}  // namespace flatfloor::onboard
