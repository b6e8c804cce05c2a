#include "flatfloor/link/config.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace flatfloor::link {
namespace {

// Reads one file's tables, remembering which keys were used so that unknown ones are reported.
class Reader {
 public:
  Reader(const std::filesystem::path& path, toml::table table)
      : path_(path.string()), root_(std::move(table)) {}

  [[noreturn]] void fail(const toml::node& node, std::string_view field,
                         std::string_view problem) const {
    throw ConfigError(fmt::format("{}:{}: {}: {}", path_, node.source().begin.line, field,
                                  problem));
  }

  const toml::node* find(std::string_view section, std::string_view key) {
    used_.insert(fmt::format("{}.{}", section, key));
    const toml::node* node = root_.at_path(fmt::format("{}.{}", section, key)).node();
    return node;
  }

  std::int64_t integer(std::string_view section, std::string_view key, std::int64_t fallback,
                       std::int64_t min, std::int64_t max, std::string_view expected) {
    const toml::node* node = find(section, key);
    if (node == nullptr) return fallback;
    const auto value = node->value<std::int64_t>();
    if (!node->is_integer() || !value || *value < min || *value > max) {
      fail(*node, fmt::format("{}.{}", section, key), fmt::format("expected {}", expected));
    }
    return *value;
  }

  double real(std::string_view section, std::string_view key, double fallback, double min,
              double max, std::string_view expected) {
    const toml::node* node = find(section, key);
    if (node == nullptr) return fallback;
    const auto value = node->value<double>();
    if (!value || !std::isfinite(*value) || *value < min || *value > max) {
      fail(*node, fmt::format("{}.{}", section, key), fmt::format("expected {}", expected));
    }
    return *value;
  }

  std::string text(std::string_view section, std::string_view key, std::string fallback,
                   std::initializer_list<std::string_view> allowed, std::string_view expected) {
    const toml::node* node = find(section, key);
    if (node == nullptr) return fallback;
    const auto value = node->value<std::string>();
    bool ok = value.has_value() && !value->empty();
    if (ok && allowed.size() != 0) {
      ok = std::find(allowed.begin(), allowed.end(), *value) != allowed.end();
    }
    if (!ok) fail(*node, fmt::format("{}.{}", section, key), fmt::format("expected {}", expected));
    return *value;
  }

  bool boolean(std::string_view section, std::string_view key, bool fallback) {
    const toml::node* node = find(section, key);
    if (node == nullptr) return fallback;
    if (!node->is_boolean()) fail(*node, fmt::format("{}.{}", section, key), "expected true or false");
    return *node->value<bool>();
  }

  // Every key of every table must have been asked for.
  void reject_unknown() const { check_table(root_, ""); }

 private:
  void check_table(const toml::table& table, const std::string& prefix) const {
    for (const auto& [key, node] : table) {
      const std::string name = prefix.empty() ? std::string(key.str())
                                              : fmt::format("{}.{}", prefix, key.str());
      if (const toml::table* sub = node.as_table()) {
        check_table(*sub, name);
      } else if (used_.count(name) == 0) {
        fail(node, name, "unknown key (config/link.toml lists the known ones)");
      }
    }
  }

  std::string path_;
  toml::table root_;
  std::set<std::string> used_;
};

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

double to_seconds(std::chrono::nanoseconds d) { return std::chrono::duration<double>(d).count(); }

// outages = [[start, end], ...]: seconds of the emulator's time, from its start.
std::vector<Outage> read_outages(Reader& r, std::string_view section,
                                 const std::vector<Outage>& fallback) {
  const toml::node* node = r.find(section, "outages");
  if (node == nullptr) return fallback;
  const std::string field = fmt::format("{}.outages", section);
  const toml::array* windows = node->as_array();
  if (windows == nullptr) {
    r.fail(*node, field, "expected a list of [start, end] windows in s, e.g. [[20.0, 22.0]]");
  }
  std::vector<Outage> outages;
  for (std::size_t i = 0; i < windows->size(); ++i) {
    const toml::node& window = *windows->get(i);
    const std::string name = fmt::format("{}[{}]", field, i);
    const toml::array* pair = window.as_array();
    if (pair == nullptr || pair->size() != 2) {
      r.fail(window, name, "expected [start, end], two times in s");
    }
    const auto start = pair->get(0)->value<double>();
    const auto end = pair->get(1)->value<double>();
    // 1e9 s keeps the nanoseconds inside 64 bits.
    const auto valid = [](const std::optional<double>& v) {
      return v && std::isfinite(*v) && *v >= 0.0 && *v <= 1e9;
    };
    if (!valid(start) || !valid(end)) {
      r.fail(window, name, "expected [start, end] with times in s, finite, 0..1e9");
    }
    if (!(*start < *end)) {
      r.fail(window, name, fmt::format("expected start < end, got [{}, {}]", *start, *end));
    }
    outages.push_back({seconds(*start), seconds(*end)});
  }
  return outages;
}

ChannelConfig read_channel(Reader& r, std::string_view section, const ChannelConfig& fallback) {
  ChannelConfig c;
  c.delay = seconds(r.real(section, "delay", to_seconds(fallback.delay), 0.0, 60.0,
                           "a delay in s, 0..60"));
  c.jitter = seconds(r.real(section, "jitter", to_seconds(fallback.jitter), 0.0, 60.0,
                            "a jitter in s, 0..60"));
  c.rate_bps = r.real(section, "rate", fallback.rate_bps, 0.0, 1e9,
                      "a rate in bit/s, 0 (unlimited) .. 1e9");
  const auto probability = [&](std::string_view key, double fb) {
    return r.real(section, key, fb, 0.0, 1.0, "a probability, 0..1");
  };
  c.loss = probability("loss", fallback.loss);
  c.bit_error_rate = probability("bit_error_rate", fallback.bit_error_rate);
  c.duplicate = probability("duplicate", fallback.duplicate);
  c.reorder = probability("reorder", fallback.reorder);
  c.reorder_delay = seconds(r.real(section, "reorder_delay", to_seconds(fallback.reorder_delay),
                                   0.0, 60.0, "a delay in s, 0..60"));
  c.queue_limit = static_cast<std::size_t>(
      r.integer(section, "queue_limit", static_cast<std::int64_t>(fallback.queue_limit), 1,
                1'000'000, "a number of frames, 1..1000000"));
  c.outages = read_outages(r, section, fallback.outages);
  return c;
}

}  // namespace

Hello LinkConfig::hello(Role role) const {
  Hello h;
  h.role = role;
  h.scale = format.scale;
  h.major_cycle_ms = major_cycle_ms;
  h.mode = mode;
  h.profile = format.profile;
  return h;
}

IsoTpConfig LinkConfig::isotp(Role role) const {
  IsoTpConfig c;
  c.tx_id = role == Role::mainframe ? can.uplink_id : can.downlink_id;
  c.rx_id = role == Role::mainframe ? can.downlink_id : can.uplink_id;
  c.extended = can.extended;
  c.block_size = can.block_size;
  c.st_min = can.st_min;
  c.n_bs = can.n_bs;
  c.n_cr = can.n_cr;
  c.n_as = can.n_as;
  c.n_wft_max = can.n_wft_max;
  return c;
}

LinkConfig load_link_config(const std::filesystem::path& path) {
  toml::table table;
  try {
    table = toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: {}", path.string(), e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  Reader r(path, std::move(table));
  LinkConfig c;
  const LinkConfig d;
  c.format.scale.ul = static_cast<std::uint16_t>(
      r.integer("link", "ul", d.format.scale.ul, 1, 65535, "words per metre, 1..65535"));
  c.format.scale.ua = static_cast<std::uint16_t>(
      r.integer("link", "ua", d.format.scale.ua, 1, 65535, "words per radian, 1..65535"));
  c.format.profile = r.text("link", "profile", "flatfloor", {"flatfloor", "report"},
                            "\"flatfloor\" or \"report\"") == "report"
                         ? Profile::report
                         : Profile::flatfloor;
  c.major_cycle_ms = static_cast<std::uint16_t>(std::lround(
      1000.0 * r.real("link", "major_cycle", 0.1, 0.001, 65.535, "a period in s, 0.001..65.535")));
  c.mode = r.text("link", "command_mode", "position", {"position", "rate"},
                  "\"position\" or \"rate\"") == "rate"
               ? CommandMode::rate
               : CommandMode::position;

  c.serial.device = r.text("serial", "device", d.serial.device, {}, "a device path");
  c.serial.baud = static_cast<int>(
      r.integer("serial", "baud", d.serial.baud, 1, 3'000'000, "a standard baud rate"));
  if (baud_constant(c.serial.baud) == 0) {
    throw ConfigError(fmt::format("{}: serial.baud = {}: expected a standard rate (e.g. 9600, "
                                  "115200)",
                                  path.string(), c.serial.baud));
  }
  c.serial.data_bits = static_cast<int>(r.integer("serial", "data_bits", 8, 5, 8, "5..8"));
  const std::string parity =
      r.text("serial", "parity", "none", {"none", "even", "odd"}, "\"none\", \"even\" or \"odd\"");
  c.serial.parity = parity == "even" ? Parity::even : parity == "odd" ? Parity::odd : Parity::none;
  c.serial.stop_bits = static_cast<int>(r.integer("serial", "stop_bits", 1, 1, 2, "1 or 2"));
  c.reconnect_interval = std::chrono::milliseconds(std::lround(
      1000.0 * r.real("serial", "reconnect_interval", 0.5, 0.001, 60.0, "a period in s, 0.001..60")));

  c.can.interface = r.text("can", "interface", d.can.interface, {}, "an interface name");
  c.can.extended = r.boolean("can", "extended", false);
  const std::int64_t max_id = c.can.extended ? 0x1FFFFFFF : 0x7FF;
  const char* id_range = c.can.extended ? "a 29-bit identifier, 0..0x1FFFFFFF"
                                        : "an 11-bit identifier, 0..0x7FF";
  c.can.uplink_id =
      static_cast<std::uint32_t>(r.integer("can", "uplink_id", d.can.uplink_id, 0, max_id, id_range));
  c.can.downlink_id = static_cast<std::uint32_t>(
      r.integer("can", "downlink_id", d.can.downlink_id, 0, max_id, id_range));
  if (c.can.uplink_id == c.can.downlink_id) {
    throw ConfigError(fmt::format("{}: can.downlink_id = {:#x}: expected an identifier other than "
                                  "can.uplink_id",
                                  path.string(), c.can.downlink_id));
  }
  c.can.block_size =
      static_cast<std::uint8_t>(r.integer("can", "block_size", 0, 0, 255, "0..255 frames"));
  c.can.st_min = static_cast<std::uint8_t>(
      r.integer("can", "st_min", 0, 0, 127, "a minimum gap in ms, 0..127"));
  c.can.n_bs = std::chrono::milliseconds(
      std::lround(1000.0 * r.real("can", "n_bs", 1.0, 0.001, 60.0, "a timeout in s, 0.001..60")));
  c.can.n_cr = std::chrono::milliseconds(
      std::lround(1000.0 * r.real("can", "n_cr", 1.0, 0.001, 60.0, "a timeout in s, 0.001..60")));
  c.can.n_as = std::chrono::milliseconds(
      std::lround(1000.0 * r.real("can", "n_as", 1.0, 0.001, 60.0, "a timeout in s, 0.001..60")));
  c.can.n_wft_max = static_cast<std::uint8_t>(
      r.integer("can", "n_wft_max", 10, 0, 255, "0..255 wait frames"));

  c.emulator.seed = static_cast<std::uint64_t>(
      r.integer("emulator", "seed", 1, 0, std::numeric_limits<std::int64_t>::max(), "a seed >= 0"));
  c.emulator.uplink = read_channel(r, "emulator.uplink", d.emulator.uplink);
  c.emulator.downlink = read_channel(r, "emulator.downlink", d.emulator.downlink);
  r.reject_unknown();
  return c;
}

}  // namespace flatfloor::link
