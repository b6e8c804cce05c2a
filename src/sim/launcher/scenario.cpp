#include "flatfloor/sim/scenario.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>

#include "flatfloor/config/error.hpp"
#include "flatfloor/config/field_table.hpp"
#include "flatfloor/config/toml_table.hpp"

namespace flatfloor::sim {

namespace {

using config::ConfigError;
namespace fs = std::filesystem;

constexpr double degree = std::numbers::pi / 180.0;
// A day of simulated time is far beyond any floor run and keeps the logs' sizes sane.
constexpr double max_duration = 86400.0;

const config::Check duration_range{"a time in s, > 0 and <= 86400",
                                   [](double v) { return v > 0.0 && v <= max_duration; }};
const config::Check probability{"a probability from 0 to 1",
                                [](double v) { return v >= 0.0 && v <= 1.0; }};
// flatfloor-link-emu's own bound on a delay (config/link.toml).
const config::Check link_time{"a time in s from 0 to 60",
                              [](double v) { return v >= 0.0 && v <= 60.0; }};
const config::Check seed_range{"an integer from 0 to 2^53",
                               [](double v) { return v >= 0.0 && v <= 9007199254740992.0; }};
// The floor is 86 x 44 ft (26.2 x 13.4 m): a start beyond 100 m is a typing error.
const config::Check floor_coordinate{"a position in m within +/-100",
                                     [](double v) { return std::abs(v) <= 100.0; }};
const config::Check angle_deg{"an angle in degrees within +/-360",
                              [](double v) { return std::abs(v) <= 360.0; }};

// A file's view of a TOML table: its name for messages, and the keys read from it so far, so
// that whatever is left over is reported as unknown.
class Table {
 public:
  Table(const fs::path& file, const toml::table& table, std::string_view name)
      : file_(file), table_(table), name_(name) {}

  const toml::node* get(std::string_view key) {
    keys_.push_back(key);
    return table_.get(key);
  }

  std::string component(std::string_view key) const {
    return name_.empty() ? std::string(key) : fmt::format("{}.{}", name_, key);
  }

  std::optional<double> number(std::string_view key, const config::Check& check) {
    const auto* node = get(key);
    if (node == nullptr) return std::nullopt;
    const double v = config::toml_number(file_, *node, component(key), false);
    config::require_valid(check, component(key), v, config::at(file_, *node));
    return v;
  }

  double required_number(std::string_view key, const config::Check& check) {
    const auto v = number(key, check);
    if (!v)
      throw ConfigError(fmt::format("{}: missing key '{}' (expected {})", file_.string(),
                                    component(key), check.expected));
    return *v;
  }

  std::optional<std::string> string(std::string_view key) {
    const auto* node = get(key);
    if (node == nullptr) return std::nullopt;
    if (!node->is_string())
      throw ConfigError(fmt::format("{}: {}: expected a string, got a {}", config::at(file_, *node),
                                    component(key), config::type_name(*node)));
    return *node->value<std::string>();
  }

  // One of `allowed`, or `fallback` when absent.
  std::string choice(std::string_view key, const std::vector<std::string_view>& allowed,
                     std::string_view fallback) {
    const auto text = string(key);
    if (!text) return std::string(fallback);
    if (std::find(allowed.begin(), allowed.end(), *text) == allowed.end())
      throw ConfigError(fmt::format("{}: {}: expected one of \"{}\", got \"{}\"",
                                    config::at(file_, *table_.get(key)), component(key),
                                    fmt::join(allowed, "\", \""), *text));
    return *text;
  }

  // A path relative to the scenario's folder; it must exist (as a folder if `folder`).
  fs::path path(std::string_view key, bool folder = false) {
    const auto text = string(key);
    if (!text) return {};
    const auto where = config::at(file_, *table_.get(key));
    if (text->empty())
      throw ConfigError(fmt::format("{}: {}: expected a path, got an empty string", where,
                                    component(key)));
    const fs::path resolved = file_.parent_path() / *text;
    require_exists(resolved, folder, where, component(key));
    return resolved.lexically_normal();
  }

  void require_exists(const fs::path& p, bool folder, const std::string& where,
                      const std::string& what) const {
    std::error_code ec;
    if (folder ? fs::is_directory(p, ec) : fs::is_regular_file(p, ec)) return;
    throw ConfigError(fmt::format("{}: {}: {} is not {} (relative paths are taken from the "
                                  "scenario's folder)",
                                  where, what, p.string(), folder ? "a folder" : "a file"));
  }

  const toml::array* array(std::string_view key) {
    const auto* node = get(key);
    if (node == nullptr) return nullptr;
    const auto* a = node->as_array();
    if (a == nullptr)
      throw ConfigError(fmt::format("{}: {}: expected an array, got a {}", config::at(file_, *node),
                                    component(key), config::type_name(*node)));
    return a;
  }

  // The sub-table `key`, or nullptr; anything but a table is an error.
  const toml::table* subtable(std::string_view key) {
    const auto* node = get(key);
    if (node == nullptr) return nullptr;
    const auto* t = node->as_table();
    if (t == nullptr)
      throw ConfigError(fmt::format("{}: '{}' must be a table", config::at(file_, *node), key));
    return t;
  }

  void reject_unknown() const { config::reject_unknown_keys(file_, table_, name_, keys_); }

  const fs::path& file() const { return file_; }
  const toml::table& table() const { return table_; }

 private:
  const fs::path& file_;
  const toml::table& table_;
  std::string name_;
  std::vector<std::string_view> keys_;
};

bool valid_name(const std::string& name) {
  return !name.empty() && name.size() <= 64 && name != "." && name != ".." &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
         });
}

Fault parse_fault(const fs::path& file, const toml::node& node, double duration) {
  const auto where = config::at(file, node);
  if (!node.is_string())
    throw ConfigError(fmt::format("{}: plant.faults: expected strings \"kind@T\", got a {}", where,
                                  config::type_name(node)));
  Fault f;
  f.text = *node.value<std::string>();
  const auto at = f.text.find('@');
  const char* begin = f.text.data() + (at == std::string::npos ? 0 : at + 1);
  const char* end = f.text.data() + f.text.size();
  const auto [stop, ec] = std::from_chars(begin, end, f.time);
  if (at == 0 || at == std::string::npos || ec != std::errc() || stop != end ||
      !std::isfinite(f.time) || f.time < 0.0 || f.time >= duration)
    throw ConfigError(fmt::format(
        "{}: plant.faults: \"{}\": expected \"kind@T\" with T a time in s from 0 to the "
        "duration ({} s)",
        where, f.text, duration));
  f.kind = f.text.substr(0, at);
  // flatfloor-plant --fault's kinds (docs/plant.md): a typo is the scenario's error, not a plant
  // that refuses to start.
  const auto jet = [](const std::string& kind) {
    if (!kind.starts_with("jet-off:")) return false;
    int channel = 0;
    const char* first = kind.data() + 8;
    const char* last = kind.data() + kind.size();
    const auto [stop, ec] = std::from_chars(first, last, channel);
    return ec == std::errc() && stop == last && first != last &&
           channel >= 1 && channel <= 40;
  };
  if (f.kind != "dac-dies" && f.kind != "nav-lost" && f.kind != "counters-dead" && !jet(f.kind))
    throw ConfigError(fmt::format("{}: plant.faults: \"{}\": unknown fault '{}' (expected "
                                  "dac-dies, nav-lost, counters-dead or jet-off:N, N a JETBUF "
                                  "channel 1..40)",
                                  where, f.text, f.kind));
  return f;
}

void read_mainframe(Table& root, Scenario& s) {
  const auto* table = root.subtable("mainframe");
  if (table == nullptr)
    throw ConfigError(fmt::format("{}: missing table [mainframe] (commands or hand)",
                                  s.file.string()));
  Table t(s.file, *table, "mainframe");
  auto& m = s.mainframe;
  m.commands = t.path("commands");
  m.hand = t.path("hand");
  m.config = t.path("config");
  m.dat = t.path("dat", true);
  m.integrator = t.choice("integrator", {"report", "exact"}, "");
  t.reject_unknown();
  const auto line = config::at(s.file, *table);
  if (m.commands.empty() == m.hand.empty())
    throw ConfigError(fmt::format("{}: [mainframe]: expected exactly one of 'commands' (a TOM-B "
                                  "command sequence) and 'hand' (a hand-controller script)",
                                  line));
  if (!m.config.empty() && !m.dat.empty())
    throw ConfigError(fmt::format("{}: [mainframe]: 'config' and 'dat' exclude each other", line));
  // OMM's inputs mean nothing to a command sequence, and flatfloor-mainframe refuses them.
  if (!m.commands.empty() && (!m.config.empty() || !m.dat.empty() || !m.integrator.empty()))
    throw ConfigError(fmt::format("{}: [mainframe]: 'config', 'dat' and 'integrator' are OMM's "
                                  "and need 'hand', not 'commands'",
                                  line));
}

void read_link(Table& root, Scenario& s) {
  const auto* table = root.subtable("link");
  if (table == nullptr) return;
  Table t(s.file, *table, "link");
  auto& l = s.link;
  l.delay = t.number("delay", link_time).value_or(0.0);
  l.jitter = t.number("jitter", link_time).value_or(0.0);
  l.bit_error_rate = t.number("bit_error_rate", probability).value_or(0.0);
  if (const auto* seed = t.get("seed")) {
    const double v = config::toml_number(s.file, *seed, "link.seed", true);
    config::require_valid(seed_range, "link.seed", v, config::at(s.file, *seed));
    l.seed = static_cast<std::uint64_t>(v);
  }
  l.config = t.path("config");
  if (const auto* outages = t.array("outages")) {
    for (const auto& element : *outages) {
      const auto& pair = config::toml_array(s.file, element, "link.outages[]", 2, false);
      Outage o;
      o.start = config::toml_number(s.file, *pair.get(0), "link.outages[] start", false);
      o.end = config::toml_number(s.file, *pair.get(1), "link.outages[] end", false);
      if (!(o.start >= 0.0 && o.end > o.start && o.end <= s.duration))
        throw ConfigError(fmt::format("{}: link.outages: expected [start, end] in s with 0 <= "
                                      "start < end <= the duration ({} s), got [{}, {}]",
                                      config::at(s.file, element), s.duration, o.start, o.end));
      l.outages.push_back(o);
    }
    std::sort(l.outages.begin(), l.outages.end(),
              [](const Outage& a, const Outage& b) { return a.start < b.start; });
    for (std::size_t i = 1; i < l.outages.size(); ++i)
      if (l.outages[i].start < l.outages[i - 1].end)
        throw ConfigError(fmt::format("{}: link.outages: [{}, {}] overlaps [{}, {}]",
                                      config::at(s.file, *outages), l.outages[i].start,
                                      l.outages[i].end, l.outages[i - 1].start,
                                      l.outages[i - 1].end));
  }
  t.reject_unknown();
}

void read_onboard(Table& root, Scenario& s) {
  const auto* table = root.subtable("onboard");
  if (table != nullptr) {
    Table t(s.file, *table, "onboard");
    s.onboard.vehicle = t.path("vehicle");
    s.onboard.calibration = t.path("calibration");
    s.onboard.sensors = t.path("sensors");
    t.reject_unknown();
  }
  if (s.onboard.vehicle.empty()) {
    s.onboard.vehicle = (s.file.parent_path() / ".." / "vehicle.toml").lexically_normal();
    root.require_exists(s.onboard.vehicle, false, s.file.string(),
                        "onboard.vehicle (absent: ../vehicle.toml)");
  }
  // A fragment that does not fit the vehicle config is the scenario's mistake: found now.
  if (!s.onboard.calibration.empty())
    calibrated_vehicle(s.onboard.vehicle, s.onboard.calibration);
}

void read_plant(Table& root, Scenario& s) {
  const auto* table = root.subtable("plant");
  if (table == nullptr) return;
  Table t(s.file, *table, "plant");
  auto& p = s.plant;
  p.config = t.path("config");
  if (const auto* faults = t.array("faults"))
    for (const auto& element : *faults) p.faults.push_back(parse_fault(s.file, element, s.duration));
  std::sort(p.faults.begin(), p.faults.end(),
            [](const Fault& a, const Fault& b) { return a.time < b.time; });
  const auto* position = t.get("initial_position");
  const auto yaw = t.number("initial_yaw_deg", angle_deg);
  if (position != nullptr || yaw) {
    if (position == nullptr)
      throw ConfigError(fmt::format("{}: plant.initial_yaw_deg needs plant.initial_position",
                                    config::at(s.file, *table->get("initial_yaw_deg"))));
    const auto& xy = config::toml_array(s.file, *position, "plant.initial_position", 2, false);
    Pose pose;
    double* const slots[2] = {&pose.x, &pose.y};
    for (std::size_t i = 0; i < 2; ++i) {
      const auto name = fmt::format("plant.initial_position[{}]", i);
      *slots[i] = config::toml_number(s.file, *xy.get(i), name, false);
      config::require_valid(floor_coordinate, name, *slots[i], config::at(s.file, *xy.get(i)));
    }
    pose.yaw = yaw.value_or(0.0) * degree;
    p.initial = pose;
  }
  t.reject_unknown();
}

void read_pass(Table& root, Scenario& s) {
  const auto* table = root.subtable("pass");
  if (table == nullptr) return;
  Table t(s.file, *table, "pass");
  auto& c = s.pass;
  const auto expect = t.choice("expect", {"complete", "abort", "collision"}, "complete");
  c.expect = expect == "abort" ? Expect::abort
             : expect == "collision" ? Expect::collision
                                     : Expect::complete;
  const auto deg = [](std::optional<double> v) {
    return v ? std::optional<double>(*v * degree) : std::nullopt;
  };
  c.settle_position = t.number("settle_position", config::positive);
  c.settle_yaw = deg(t.number("settle_yaw_deg", config::positive));
  c.settle_within = t.number("settle_within", config::positive);
  c.hold_for = t.number("hold_for", config::positive);
  c.max_rms_position = t.number("max_rms_position", config::positive);
  c.max_rms_yaw = deg(t.number("max_rms_yaw_deg", config::positive));
  c.max_position_error = t.number("max_position_error", config::positive);
  c.max_yaw_error = deg(t.number("max_yaw_error_deg", config::positive));
  c.max_rms_pitch = deg(t.number("max_rms_pitch_deg", config::positive));
  c.max_pitch_error = deg(t.number("max_pitch_error_deg", config::positive));
  c.track_from = t.number("track_from", config::non_negative).value_or(0.0);
  c.thrusters_off_within = t.number("thrusters_off_within", config::positive);
  c.no_jump = t.number("no_jump", config::positive);
  t.reject_unknown();

  const auto line = config::at(s.file, *table);
  if ((c.settle_within || c.hold_for) && !c.settle_position && !c.settle_yaw)
    throw ConfigError(fmt::format("{}: [pass]: settle_within and hold_for need a band: "
                                  "settle_position and/or settle_yaw_deg",
                                  line));
  if (c.thrusters_off_within && s.plant.faults.empty())
    throw ConfigError(fmt::format("{}: [pass]: thrusters_off_within needs a fault in "
                                  "[plant] faults",
                                  line));
  if (c.no_jump && s.link.outages.empty())
    throw ConfigError(fmt::format("{}: [pass]: no_jump needs an outage in [link] outages", line));
  if (c.track_from >= s.duration)
    throw ConfigError(fmt::format("{}: pass.track_from: expected a time before the end of the run "
                                  "({} s), got {}",
                                  line, s.duration, c.track_from));
}

}  // namespace

const char* to_string(ClockMode mode) {
  return mode == ClockMode::lockstep ? "lockstep" : "realtime";
}

const char* to_string(Expect expect) {
  switch (expect) {
    case Expect::complete: return "complete";
    case Expect::abort: return "abort";
    case Expect::collision: return "collision";
  }
  return "?";
}

std::string calibrated_vehicle(const fs::path& vehicle, const fs::path& fragment) {
  toml::table merged = config::parse_toml_file(vehicle);
  const toml::table patch = config::parse_toml_file(fragment);
  std::size_t keys = 0;
  for (const auto& [name, node] : patch) {
    const auto* table = node.as_table();
    if (table == nullptr)
      throw ConfigError(fmt::format("{}: '{}': expected a table of {}'s, such as [initom]",
                                    config::at(fragment, node), name.str(), vehicle.string()));
    auto* target = merged.get_as<toml::table>(name.str());
    if (target == nullptr)
      throw ConfigError(fmt::format("{}: [{}] is not a table of {}", config::at(fragment, node),
                                    name.str(), vehicle.string()));
    for (const auto& [key, value] : *table) {
      const auto* old = target->get(key.str());
      if (old == nullptr)
        throw ConfigError(fmt::format("{}: {}.{} is not a key of {}", config::at(fragment, value),
                                      name.str(), key.str(), vehicle.string()));
      if (old->type() != value.type())
        throw ConfigError(fmt::format("{}: {}.{}: expected a {} as in {}, got a {}",
                                      config::at(fragment, value), name.str(), key.str(),
                                      config::type_name(*old), vehicle.string(),
                                      config::type_name(value)));
      target->insert_or_assign(key.str(), value);
      ++keys;
    }
  }
  // An empty file (or empty tables) would fly the uncalibrated vehicle under a calibrated name.
  if (keys == 0)
    throw ConfigError(fmt::format("{}: sets no key of {}: expected a calibration fragment such as "
                                  "flatfloor-calib --fragment writes ([initom] snrc, snrb)",
                                  fragment.string(), vehicle.string()));
  std::ostringstream out;
  out << fmt::format("# {} with the calibration of {} (written by `flatfloor run`)\n\n",
                     vehicle.string(), fragment.string())
      << merged << '\n';
  return out.str();
}

bool valid_bus(const std::string& bus) {
  if (bus.rfind("udp", 0) == 0) return bus == "udp" || bus.rfind("udp:", 0) == 0;
  // IFNAMSIZ: an interface name has at most 15 characters.
  return !bus.empty() && bus.size() < 16 &&
         std::none_of(bus.begin(), bus.end(), [](char c) {
           return c == '/' || c == ':' || std::isspace(static_cast<unsigned char>(c));
         });
}

bool LinkSection::emulated() const {
  return delay > 0.0 || jitter > 0.0 || bit_error_rate > 0.0 || !outages.empty();
}

Scenario load_scenario(const fs::path& file) {
  const toml::table document = config::parse_toml_file(file);
  Scenario s;
  s.file = file;
  Table root(s.file, document, "");

  const auto name = root.string("name");
  if (!name)
    throw ConfigError(fmt::format("{}: missing key 'name' (expected the scenario's name)",
                                  s.file.string()));
  s.name = *name;
  if (!valid_name(s.name))
    throw ConfigError(fmt::format("{}: name: expected letters, digits, '-', '_' or '.' (it names "
                                  "the run's folder), got \"{}\"",
                                  config::at(s.file, *document.get("name")), s.name));
  s.description = root.string("description").value_or("");
  s.duration = root.required_number("duration", duration_range);
  s.clock = root.choice("clock", {"lockstep", "realtime"}, "lockstep") == "realtime"
                ? ClockMode::realtime
                : ClockMode::lockstep;
  s.bus = root.string("bus").value_or("udp");
  if (!valid_bus(s.bus))
    throw ConfigError(fmt::format("{}: bus: expected \"udp\", \"udp:GROUP:PORT\" or a CAN "
                                  "interface name such as \"vcan0\", got \"{}\"",
                                  config::at(s.file, *document.get("bus")), s.bus));

  read_mainframe(root, s);
  read_link(root, s);
  read_onboard(root, s);
  read_plant(root, s);
  read_pass(root, s);
  root.reject_unknown();
  return s;
}

}  // namespace flatfloor::sim
