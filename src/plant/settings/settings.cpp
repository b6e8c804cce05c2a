#include "flatfloor/plant/settings.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "flatfloor/config/field_table.hpp"
#include "flatfloor/config/toml_table.hpp"

namespace flatfloor::plant {

namespace {

using config::Check;
using config::ConfigError;
using Field = config::Field<PlantSettings>;
using RealSlot = Field::RealSlot;
using IntegerSlot = Field::IntegerSlot;

bool integer_in(double v, double low, double high) {
  return std::trunc(v) == v && v >= low && v <= high;
}

const Check mass_property{"a number > 0 and <= 1e6", [](double v) { return v > 0.0 && v <= 1e6; }};
const Check lever_arm{"a length in m, > 0 and <= 10", [](double v) { return v > 0.0 && v <= 10.0; }};
// The nodes count in whole nanoseconds of the simulation's clock (docs/plant.md): 1e-12 s would be
// a tick of 0 ns. 1e-3 ns: a typed decimal is not exactly a whole number of ns as a double.
const Check counter_tick{"a tick in s, a whole number of ns from 1e-9 to 0.1", [](double v) {
  return v >= 1e-9 && v <= 0.1 && std::abs(v * 1e9 - std::round(v * 1e9)) <= 1e-3;
}};
const Check steps{"an integer from 1 to 100", [](double v) { return integer_in(v, 1, 100); }};
const Check specific_impulse{"a specific impulse in s, > 0 and <= 1000",
                             [](double v) { return v > 0.0 && v <= 1000.0; }};
const Check fraction{"a fraction from 0 to 1", [](double v) { return v >= 0.0 && v <= 1.0; }};
const Check offset_length{"a length in m within +/-10", [](double v) { return std::abs(v) <= 10.0; }};
const Check floor_length{"a length in m, > 0 and <= 1000",
                         [](double v) { return v > 0.0 && v <= 1000.0; }};
const Check floor_position{"a position in m within +/-1000",
                           [](double v) { return std::abs(v) <= 1000.0; }};
const Check tilt{"an acceleration in m/s^2 within +/-1", [](double v) { return std::abs(v) <= 1.0; }};
const Check heading{"an angle in rad within +/-2 pi",
                    [](double v) { return std::abs(v) <= 2.0 * std::numbers::pi; }};
const Check non_zero{"a finite number other than 0", [](double v) { return v != 0.0; }};
const Check converter_bits{"an integer from 2 to 16", [](double v) { return integer_in(v, 2, 16); }};
const Check resolver_bits{"an integer from 1 to 16", [](double v) { return integer_in(v, 1, 16); }};
const Check samples{"an integer from 1 to 16", [](double v) { return integer_in(v, 1, 16); }};
const Check node_id{"a node ID, an integer from 1 to 127",
                    [](double v) { return integer_in(v, 1, 127); }};

// Every slot writes, so the optional parts are made to exist; load_settings() drops the
// propellant again when it is not enabled.
Propellant& propellant(PlantSettings& c) {
  if (!c.body.propellant) c.body.propellant.emplace();
  return *c.body.propellant;
}
Floor& floor(PlantSettings& c) {
  if (!c.body.floor) c.body.floor.emplace();
  return *c.body.floor;
}

// The six keys of one inertial channel's section.
template <InertialChannelModel SensorModel::*member>
void add_channel(std::vector<Field>& table, std::string_view section) {
  table.push_back({section, "scale", 1, &non_zero, RealSlot{[](PlantSettings& c, std::size_t) -> double& {
                     return (c.sensors.*member).scale;
                   }}});
  table.push_back({section, "offset", 1, &config::finite,
                   RealSlot{[](PlantSettings& c, std::size_t) -> double& {
                     return (c.sensors.*member).offset;
                   }}});
  table.push_back({section, "noise", 1, &config::non_negative,
                   RealSlot{[](PlantSettings& c, std::size_t) -> double& {
                     return (c.sensors.*member).noise;
                   }}});
  table.push_back({section, "drift", 1, &config::non_negative,
                   RealSlot{[](PlantSettings& c, std::size_t) -> double& {
                     return (c.sensors.*member).drift;
                   }}});
  table.push_back({section, "vibration", 1, &config::non_negative,
                   RealSlot{[](PlantSettings& c, std::size_t) -> double& {
                     return (c.sensors.*member).vibration;
                   }}});
  table.push_back({section, "bits", 1, &converter_bits,
                   IntegerSlot{[](PlantSettings& c, std::size_t) -> int& {
                     return (c.sensors.*member).bits;
                   }}});
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    std::vector<Field> t = {
        {"vehicle", "mass", 1, &mass_property,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.body.mass; }}},
        {"vehicle", "jzz", 1, &mass_property,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.body.jzz; }}},
        {"vehicle", "thrust", 1, &mass_property,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.body.thrust; }}},
        {"vehicle", "lx", 1, &lever_arm,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.lx; }}},
        {"vehicle", "ly", 1, &lever_arm,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.ly; }}},
        {"vehicle", "counter_tick", 1, &counter_tick,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.body.counter_tick; }}},
        {"vehicle", "steps_per_tick", 1, &steps,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.body.steps_per_tick; }}},
        {"propellant", "gas", 1, &config::non_negative,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return propellant(c).gas; }}},
        {"propellant", "specific_impulse", 1, &specific_impulse,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& {
           return propellant(c).specific_impulse;
         }}},
        {"effects", "translational_friction", 1, &config::non_negative,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& {
           return c.body.translational_friction;
         }}},
        {"effects", "rotational_friction", 1, &config::non_negative,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& {
           return c.body.rotational_friction;
         }}},
        {"effects", "thrust_drop_after", 1, &config::non_negative,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.body.thrust_drop_after; }}},
        {"effects", "thrust_drop_factor", 1, &fraction,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& {
           return c.body.thrust_drop_factor;
         }}},
        {"effects", "cg_offset", 2, &offset_length,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.body.cg_offset[i]; }}},
        {"floor", "size", 2, &floor_length,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return floor(c).size[i]; }}},
        {"floor", "half_footprint", 2, &lever_arm,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& {
           return floor(c).half_footprint[i];
         }}},
        {"floor", "tilt", 2, &tilt,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.body.floor_tilt[i]; }}},
        {"initial", "position", 2, &floor_position,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.initial.position[i]; }}},
        {"initial", "yaw", 1, &heading,
         RealSlot{[](PlantSettings& c, std::size_t) -> double& { return c.initial.yaw; }}},
        {"motors", "rate_per_count", 3, &config::positive,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& {
           return c.body.motors[i].rate_per_count;
         }}},
        {"motors", "time_constant", 3, &config::positive,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& {
           return c.body.motors[i].time_constant;
         }}},
        // Roll is continuous (line 237): only Z and pitch have a limit.
        {"motors", "limit", 2, &config::positive,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.body.motors[i].limit; }}},
    };
    add_channel<&SensorModel::gyro>(t, "gyro");
    add_channel<&SensorModel::accel_x>(t, "accel_x");
    add_channel<&SensorModel::accel_y>(t, "accel_y");
    const std::vector<Field> rest = {
        {"navigation", "scale", 3, &non_zero,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.sensors.nav_scale[i]; }}},
        {"navigation", "offset", 3, &config::finite,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.sensors.nav_offset[i]; }}},
        {"navigation", "noise", 3, &config::non_negative,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.sensors.nav_noise[i]; }}},
        {"sensors", "inertial_samples", 1, &samples,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.inertial_samples; }}},
        {"resolvers", "scale", 3, &non_zero,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.resolvers.scale[i]; }}},
        {"resolvers", "offset", 3, &config::finite,
         RealSlot{[](PlantSettings& c, std::size_t i) -> double& { return c.resolvers.offset[i]; }}},
        {"resolvers", "bits", 1, &resolver_bits,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.resolvers.bits; }}},
        {"nodes", "counters", 1, &node_id,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.nodes.counters; }}},
        {"nodes", "dacs", 1, &node_id,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.nodes.dacs; }}},
        {"nodes", "resolvers", 1, &node_id,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.nodes.resolvers; }}},
        {"nodes", "inertial", 1, &node_id,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.nodes.inertial; }}},
        {"nodes", "navigation", 1, &node_id,
         IntegerSlot{[](PlantSettings& c, std::size_t) -> int& { return c.nodes.navigation; }}},
    };
    t.insert(t.end(), rest.begin(), rest.end());
    return t;
  }();
  return table;
}

constexpr std::string_view sections[] = {"vehicle", "propellant", "effects",   "floor",
                                         "initial", "motors",     "gyro",      "accel_x",
                                         "accel_y", "navigation", "sensors",   "resolvers",
                                         "nodes"};

bool read_bool(const std::filesystem::path& file, const toml::table& table, std::string_view section,
               std::string_view key) {
  const auto& node = config::require_key(file, table, section, key);
  if (!node.is_boolean())
    throw ConfigError(fmt::format("{}: {}.{}: expected true or false, got a {}",
                                  config::at(file, node), section, key, config::type_name(node)));
  return *node.value<bool>();
}

// The largest integer a TOML number carries exactly as a double.
constexpr double max_seed = 9007199254740992.0;  // 2^53

std::uint64_t read_seed(const std::filesystem::path& file, const toml::table& table) {
  const auto& node = config::require_key(file, table, "sensors", "seed");
  const double seed = config::toml_number(file, node, "sensors.seed", true);
  config::require_valid(Check{"an integer from 0 to 2^53", [](double v) { return v >= 0.0 && v <= max_seed; }},
                        "sensors.seed", seed, config::at(file, node));
  return static_cast<std::uint64_t>(seed);
}

// One range "x = [low, high]" of a tilt area.
void read_range(const std::filesystem::path& file, const toml::table& area, std::string_view key,
                const std::string& name, std::size_t axis, TiltArea& out) {
  const auto& node = config::require_key(file, area, name, key);
  const auto& range = config::toml_array(file, node, name + "." + std::string(key), 2, false);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& element = *range.get(i);
    const auto component = fmt::format("{}.{}[{}]", name, key, i);
    const double v = config::toml_number(file, element, component, false);
    config::require_valid(floor_position, component, v, config::at(file, element));
    (i == 0 ? out.min : out.max)[static_cast<Eigen::Index>(axis)] = v;
  }
  if (!(out.min[static_cast<Eigen::Index>(axis)] < out.max[static_cast<Eigen::Index>(axis)]))
    throw ConfigError(fmt::format("{}: {}.{}: expected [low, high] with low < high",
                                  config::at(file, node), name, key));
}

std::vector<TiltArea> read_tilt_areas(const std::filesystem::path& file, const toml::table& floor_table) {
  const auto& node = config::require_key(file, floor_table, "floor", "tilt_areas");
  const auto* list = node.as_array();
  if (list == nullptr)
    throw ConfigError(fmt::format("{}: floor.tilt_areas: expected an array of {{ x = [..], y = [..], "
                                  "tilt = [..] }} tables, got a {}",
                                  config::at(file, node), config::type_name(node)));
  std::vector<TiltArea> areas;
  for (std::size_t k = 0; k < list->size(); ++k) {
    const auto& element = *list->get(k);
    const auto name = fmt::format("floor.tilt_areas[{}]", k);
    const auto* area = element.as_table();
    if (area == nullptr)
      throw ConfigError(fmt::format("{}: {}: expected a table {{ x = [..], y = [..], tilt = [..] }}, "
                                    "got a {}",
                                    config::at(file, element), name, config::type_name(element)));
    config::reject_unknown_keys(file, *area, name, {"x", "y", "tilt"});
    TiltArea a;
    read_range(file, *area, "x", name, 0, a);
    read_range(file, *area, "y", name, 1, a);
    const auto& tilt_node = config::require_key(file, *area, name, "tilt");
    const auto& values = config::toml_array(file, tilt_node, name + ".tilt", 2, false);
    for (std::size_t i = 0; i < 2; ++i) {
      const auto& v = *values.get(i);
      const auto component = fmt::format("{}.tilt[{}]", name, i);
      const double value = config::toml_number(file, v, component, false);
      config::require_valid(tilt, component, value, config::at(file, v));
      a.tilt[static_cast<Eigen::Index>(i)] = value;
    }
    areas.push_back(a);
  }
  return areas;
}

}  // namespace

PlantSettings default_settings() {
  PlantSettings s;
  s.body = tom_b();
  s.body.propellant = Propellant{};
  s.body.translational_friction = 0.005;
  s.body.rotational_friction = 0.0005;
  s.body.thrust_drop_after = 0.5;
  s.body.thrust_drop_factor = 0.8;
  s.body.cg_offset = {0.0, 0.02};
  s.body.floor = Floor{};
  s.body.tilt_areas = {TiltArea{{6.0, -6.7056}, {13.1064, 6.7056}, {0.0, 0.0055}}};

  auto& m = s.sensors;
  m.gyro = {1e-5, 2e-4, 2e-5, 5e-6 * std::numbers::pi / 180.0, 0.0, 16};
  m.accel_x = {1e-5, 3e-3, 5e-4, 2e-5, 0.01, 16};
  m.accel_y = {1e-5, -2e-3, 5e-4, 2e-5, 0.01, 16};
  m.nav_scale = {0.0005, 0.0005, 0.0001};
  m.nav_offset = {0.0, 0.0, 0.0};
  m.nav_noise = {0.0003, 0.0003, 0.0001};
  m.seed = 1;
  return s;
}

void validate(const PlantSettings& s, const std::string& source) {
  config::validate_fields(fields(), s, source);
  try {
    validate(s.sensors);
    // The dynamics' own checks, and TOM-B's footprint inside the floor at the start.
    const Dynamics check(s.body, s.initial);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(fmt::format("{}: {}", source, e.what()));
  }
  const int ids[] = {s.nodes.counters, s.nodes.dacs, s.nodes.resolvers, s.nodes.inertial,
                     s.nodes.navigation};
  for (std::size_t i = 0; i < 5; ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (ids[i] == ids[j])
        throw ConfigError(fmt::format("{}: nodes: node ID {} is given to two nodes; expected five "
                                      "different IDs",
                                      source, ids[i]));
}

PlantSettings load_settings(const std::filesystem::path& file) {
  const toml::table root = config::parse_toml_file(file);
  config::reject_unknown_keys(file, root, "", {std::begin(sections), std::end(sections)});

  PlantSettings s;
  s.body = tom_b();
  for (const std::string_view name : sections) {
    const auto& table = config::section(file, root, name);
    auto known = config::read_toml_fields(file, table, name, fields(), s);
    if (name == "propellant") {
      known.push_back("enabled");
      if (!read_bool(file, table, name, "enabled")) s.body.propellant.reset();
    }
    if (name == "floor") {
      known.push_back("tilt_areas");
      s.body.tilt_areas = read_tilt_areas(file, table);
    }
    if (name == "sensors") {
      known.push_back("seed");
      s.sensors.seed = read_seed(file, table);
    }
    config::reject_unknown_keys(file, table, name, known);
  }
  s.body.thrusters = corner_thrusters(s.lx, s.ly);
  validate(s, file.string());
  return s;
}

}  // namespace flatfloor::plant
