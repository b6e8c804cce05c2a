#include "flatfloor/calib/ace_plan.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "flatfloor/config/error.hpp"
#include "flatfloor/config/toml_table.hpp"

namespace flatfloor::calib {
namespace {

using config::ConfigError;

// The keys [defaults] and a [[run]] may both set.
struct Common {
  double still_before = 2.0;
  double still_after = 2.0;
  double coast_limit = 30.0;
  int thrusters = 1;
};
const std::vector<std::string_view> common_keys{"still_before", "still_after", "coast_limit",
                                                "thrusters"};

void read_common(const std::filesystem::path& file, const toml::table& table,
                 const std::string& where, Common& c) {
  const auto seconds = [&](std::string_view key, double& value) {
    const auto* node = table.get(key);
    if (!node) return;
    value = config::toml_number(file, *node, fmt::format("{}.{}", where, key), false);
    if (!(std::isfinite(value) && value >= 0.0))
      throw ConfigError(fmt::format("{}: {}.{} is {}; expected a finite number of seconds >= 0",
                                    config::at(file, *node), where, key, value));
  };
  seconds("still_before", c.still_before);
  seconds("still_after", c.still_after);
  seconds("coast_limit", c.coast_limit);
  if (const auto* node = table.get("thrusters")) {
    const double n = config::toml_number(file, *node, where + ".thrusters", true);
    if (n < 1 || n > onboard::max_thrusters_per_side)
      throw ConfigError(fmt::format("{}: {}.thrusters is {}; expected 1..{} per side",
                                    config::at(file, *node), where, n,
                                    onboard::max_thrusters_per_side));
    c.thrusters = static_cast<int>(n);
  }
}

std::string text_of(const std::filesystem::path& file, const toml::table& table,
                    const std::string& where, std::string_view key) {
  const auto& node = config::require_key(file, table, where, key);
  const auto value = node.value<std::string>();
  if (!value)
    throw ConfigError(fmt::format("{}: {}.{}: expected a string, got a {}", config::at(file, node),
                                  where, key, config::type_name(node)));
  return *value;
}

AceRun read_run(const std::filesystem::path& file, const toml::table& table, std::size_t index,
                const Common& defaults) {
  const std::string where = fmt::format("run[{}]", index);
  std::vector<std::string_view> known{"type", "direction", "firing_time", "heading"};
  known.insert(known.end(), common_keys.begin(), common_keys.end());
  config::reject_unknown_keys(file, table, where, known);

  AceRun run;
  const auto type = text_of(file, table, where, "type");
  const auto& type_node = *table.get("type");
  if (type == "rotation") {
    run.type = RunKind::rotation;
  } else if (type == "translation_x") {
    run.type = RunKind::translation_x;
  } else if (type == "translation_y") {
    run.type = RunKind::translation_y;
  } else {
    throw ConfigError(fmt::format("{}: {}.type is \"{}\"; expected \"rotation\", "
                                  "\"translation_x\" or \"translation_y\"",
                                  config::at(file, type_node), where, type));
  }
  const auto direction = text_of(file, table, where, "direction");
  const bool rotation = run.type == RunKind::rotation;
  const std::string_view positive = rotation ? "ccw" : "forward";
  const std::string_view negative = rotation ? "cw" : "reverse";
  if (direction == positive) {
    run.direction = 1;
  } else if (direction == negative) {
    run.direction = -1;
  } else {
    throw ConfigError(fmt::format("{}: {}.direction is \"{}\"; a {} goes \"{}\" or \"{}\"",
                                  config::at(file, *table.get("direction")), where, direction, type,
                                  positive, negative));
  }
  const auto& firing = config::require_key(file, table, where, "firing_time");
  run.firing_time = config::toml_number(file, firing, where + ".firing_time", false);
  if (!(std::isfinite(run.firing_time) && run.firing_time > 0.0 && run.firing_time <= 60.0))
    throw ConfigError(fmt::format("{}: {}.firing_time is {}; expected seconds in (0, 60]",
                                  config::at(file, firing), where, run.firing_time));
  const auto& heading = config::require_key(file, table, where, "heading");
  run.heading = config::toml_number(file, heading, where + ".heading", false);
  if (!std::isfinite(run.heading))
    throw ConfigError(fmt::format("{}: {}.heading: expected a finite angle in rad",
                                  config::at(file, heading), where));
  Common c = defaults;
  read_common(file, table, where, c);
  run.still_before = c.still_before;
  run.still_after = c.still_after;
  run.coast_limit = c.coast_limit;
  run.thrusters = c.thrusters;
  return run;
}

}  // namespace

AcePlan load_ace_plan(const std::filesystem::path& file) {
  const toml::table root = config::parse_toml_file(file);
  config::reject_unknown_keys(file, root, "", {"defaults", "run"});
  Common defaults;
  if (root.contains("defaults")) {
    const auto& table = config::section(file, root, "defaults");
    config::reject_unknown_keys(file, table, "defaults", common_keys);
    read_common(file, table, "defaults", defaults);
  }
  const auto* runs = root.get("run");
  if (!runs) throw ConfigError(fmt::format("{}: no [[run]]; expected at least one", file.string()));
  const auto* array = runs->as_array();
  if (!array || !array->is_array_of_tables())
    throw ConfigError(fmt::format("{}: 'run' must be an array of tables ([[run]])",
                                  config::at(file, *runs)));
  AcePlan plan;
  for (std::size_t k = 0; k < array->size(); ++k)
    plan.runs.push_back(read_run(file, *array->get(k)->as_table(), k, defaults));
  if (plan.runs.empty())
    throw ConfigError(fmt::format("{}: no [[run]]; expected at least one", file.string()));
  return plan;
}

std::vector<int> ace_channels(const AceRun& run, const onboard::VehicleConfig& vehicle) {
  const bool y_pair = run.type == RunKind::translation_y;
  const int per_side = y_pair ? vehicle.nthry : vehicle.nthrx;
  if (run.thrusters < 1 || run.thrusters > per_side)
    throw std::invalid_argument(fmt::format("ACE run: {} thrusters per side asked for; the vehicle "
                                            "has {} ({})",
                                            run.thrusters, per_side, y_pair ? "NTHRY" : "NTHRX"));
  const auto& table = y_pair ? vehicle.frtbly : vehicle.frtblx;
  // Firing-table groups: 0 side 1 forward, 1 side 2 forward, 2 side 1 reverse, 3 side 2 reverse.
  int groups[2];
  if (run.type == RunKind::rotation) {
    groups[0] = run.direction > 0 ? 0 : 2;
    groups[1] = run.direction > 0 ? 3 : 1;
  } else {
    groups[0] = run.direction > 0 ? 0 : 2;
    groups[1] = run.direction > 0 ? 1 : 3;
  }
  std::vector<int> channels;
  for (const int group : groups)
    for (int k = 0; k < run.thrusters; ++k)
      channels.push_back(table[static_cast<std::size_t>(group * per_side + k)]);
  return channels;
}

std::vector<ChannelCounts> ace_counter_loads(const AceRun& run,
                                             const onboard::VehicleConfig& vehicle) {
  const double per_cycle = run.type == RunKind::translation_y ? vehicle.scly : vehicle.sclx;
  const auto cycle = static_cast<long long>(std::llround(per_cycle));
  auto left = std::llround(run.firing_time * per_cycle / vehicle.major_cycle);
  const auto channels = ace_channels(run, vehicle);
  std::vector<ChannelCounts> loads;
  while (left > 0) {
    const auto count = static_cast<std::uint16_t>(std::min(left, cycle));
    ChannelCounts c{};
    for (const int ch : channels) c[static_cast<std::size_t>(ch - 1)] = count;
    loads.push_back(c);
    left -= count;
  }
  return loads;
}

}  // namespace flatfloor::calib
