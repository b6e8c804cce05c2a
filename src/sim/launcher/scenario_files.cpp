#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <utility>

#include "flatfloor/config/error.hpp"
#include "flatfloor/config/toml_table.hpp"
#include "flatfloor/link/config.hpp"
#include "flatfloor/mainframe/command_sequence.hpp"
#include "flatfloor/mainframe/config.hpp"
#include "flatfloor/mainframe/hand_controller.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"
#include "flatfloor/plant/settings.hpp"
#include "flatfloor/sim/scenario.hpp"

namespace flatfloor::sim {

namespace {

namespace fs = std::filesystem;
using config::ConfigError;

// A file of the merged vehicle config, for the vehicle loader to read as flatfloor-onboard will;
// removed again at once.
class MergedFile {
 public:
  explicit MergedFile(const std::string& text) {
    std::string name = (fs::temp_directory_path() / "flatfloor-vehicle-XXXXXX").string();
    const int fd = mkstemp(name.data());
    if (fd < 0)
      throw std::runtime_error(fmt::format("{}: cannot create: {}", name, std::strerror(errno)));
    close(fd);
    path_ = name;
    std::ofstream(path_) << text;
  }
  MergedFile(const MergedFile&) = delete;
  MergedFile& operator=(const MergedFile&) = delete;
  ~MergedFile() { unlink(path_.c_str()); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The loader's words without its "FILE:LINE: " (or "FILE: ") prefix naming the merged file.
std::string without_location(const std::string& message, const fs::path& file) {
  const std::string prefix = file.string() + ":";
  if (message.rfind(prefix, 0) != 0) return message;
  const auto rest = message.find(": ", prefix.size() - 1);
  return rest == std::string::npos ? message : message.substr(rest + 2);
}

// A value of the fragment the vehicle loader refuses once laid over the vehicle config: named in
// the user's fragment (flatfloor-onboard reads the run's merged copy, whose lines are nobody's).
void check_calibrated_vehicle(const fs::path& vehicle, const fs::path& fragment) {
  const auto refused = [&](const std::string& text) -> std::optional<std::string> {
    const MergedFile merged(text);
    try {
      onboard::load_vehicle_config(merged.path());
      return std::nullopt;
    } catch (const ConfigError& e) {
      return without_location(e.what(), merged.path());
    }
  };
  const auto whole = refused(calibrated_vehicle(vehicle, fragment));
  if (!whole) return;
  // Which of the fragment's keys it is: each laid over the vehicle config alone.
  const toml::table patch = config::parse_toml_file(fragment);
  for (const auto& [section, node] : patch) {
    for (const auto& [key, value] : *node.as_table()) {
      toml::table inner;
      inner.insert_or_assign(key.str(), value);
      toml::table one;
      one.insert_or_assign(section.str(), std::move(inner));
      const MergedFile single([&] {
        std::ostringstream text;
        text << one << '\n';
        return text.str();
      }());
      if (refused(calibrated_vehicle(vehicle, single.path())))
        throw ConfigError(fmt::format("{}: {}.{} laid over {}: {}", config::at(fragment, value),
                                      section.str(), key.str(), vehicle.string(), *whole));
    }
  }
  throw ConfigError(
      fmt::format("{}: laid over {}: {}", fragment.string(), vehicle.string(), *whole));
}

}  // namespace

void check_scenario_files(const Scenario& s) {
  const auto& m = s.mainframe;
  if (!m.commands.empty()) mainframe::read_command_sequence(m.commands);
  if (!m.hand.empty()) mainframe::read_hand_file(m.hand);
  if (!m.config.empty()) mainframe::load_config(m.config);
  if (!m.dat.empty()) mainframe::load_dat_dir(m.dat);
  if (!s.link.config.empty()) link::load_link_config(s.link.config);
  auto vehicle = onboard::load_vehicle_config(s.onboard.vehicle);
  if (!s.onboard.calibration.empty())
    check_calibrated_vehicle(s.onboard.vehicle, s.onboard.calibration);
  if (!s.onboard.sensors.empty()) onboard::apply_calibration(vehicle, s.onboard.sensors);
  if (!s.plant.config.empty()) plant::load_settings(s.plant.config);
}

}  // namespace flatfloor::sim
