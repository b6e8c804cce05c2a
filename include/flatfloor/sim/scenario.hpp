#pragma once
// A closed-loop scenario as a file (docs/scenarios.md, field by field): what the mainframe flies,
// what the link does to the bytes, which vehicle and plant, how long, and what counts as a pass.
// Lengths in m, times in s; every angle a person types is in degrees and its key says so (_deg),
// and is held here in radians.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace flatfloor::sim {

enum class ClockMode { lockstep, realtime };
// How the run is meant to end: the duration runs out, the vehicle aborts (a hardware failure),
// or the plant stops it at the floor's edge.
enum class Expect { complete, abort, collision };

const char* to_string(ClockMode mode);
const char* to_string(Expect expect);

struct MainframeSection {
  // Exactly one of the two: a TOM-B command sequence (ch. 4.5's kind of run) or a hand-controller
  // script flown through OMM and SVX (Tables 2-5, 2-6).
  std::filesystem::path commands;
  std::filesystem::path hand;
  std::filesystem::path config;   // optional: the mainframe's TOML
  std::filesystem::path dat;      // optional: a folder of the report's .DAT files
  std::string integrator;         // optional: "report" or "exact"
};

struct Outage {
  double start = 0.0;  // s
  double end = 0.0;    // s, > start
};

struct LinkSection {
  double delay = 0.0;           // s, one way, each direction
  double jitter = 0.0;          // s, uniform in [0, jitter] on top of the delay
  double bit_error_rate = 0.0;  // each direction
  std::vector<Outage> outages;  // the link carries nothing in [start, end)
  std::uint64_t seed = 1;       // the emulator's random draws
  std::filesystem::path config; // optional: the link's TOML for both ends ([link], [serial])

  // Anything for an emulator to do; otherwise the mainframe and TOM-B share one pty pair.
  bool emulated() const;
};

struct OnboardSection {
  std::filesystem::path vehicle;      // the executive's vehicle data
  std::filesystem::path calibration;  // optional: a calibration fragment over it
  // optional: flatfloor-calib's sensor fragment, given to flatfloor-onboard --calibration
  std::filesystem::path sensors;
  // optional (flatfloor run --onboard-program): the command, word by word, that runs
  // flatfloor-onboard, e.g. the vehicle's aarch64 build under qemu-aarch64; empty: the
  // flatfloor-onboard beside the launcher.
  std::vector<std::string> program;
};

// "kind@T", as flatfloor-plant --fault takes it: "dac-dies@30.0". The plant is the judge of
// which kinds exist; the launcher reports how long after it the thrusters were off.
struct Fault {
  std::string text;
  std::string kind;
  double time = 0.0;  // s
};

struct Pose {
  double x = 0.0;    // m, floor frame
  double y = 0.0;    // m
  double yaw = 0.0;  // rad (initial_yaw_deg in the file)
};

struct PlantSection {
  std::filesystem::path config;  // empty: the plant's built-in defaults
  std::vector<Fault> faults;
  std::optional<Pose> initial;   // none: the plant config's [initial]
};

// Each criterion is checked only if the file gives it.
struct PassCriteria {
  Expect expect = Expect::complete;
  std::optional<double> settle_position;  // m: |position error| band
  std::optional<double> settle_yaw;       // rad: |yaw error| band (settle_yaw_deg)
  std::optional<double> settle_within;    // s: settled no later than this
  std::optional<double> hold_for;         // s: in both bands from settling to the end, this long
  std::optional<double> max_rms_position; // m: RMS tracking error from track_from to the end
  std::optional<double> max_rms_yaw;      // rad (max_rms_yaw_deg)
  std::optional<double> max_position_error;  // m: worst tracking error from track_from
  std::optional<double> max_yaw_error;       // rad (max_yaw_error_deg)
  std::optional<double> max_rms_pitch;       // rad (max_rms_pitch_deg)
  std::optional<double> max_pitch_error;     // rad (max_pitch_error_deg)
  double track_from = 0.0;                   // s
  std::optional<double> thrusters_off_within;  // s after the abort: every thruster off
  std::optional<double> no_jump;  // m: largest move away from where the base was as the first
                                  // outage began, from then to the end
};

struct Scenario {
  std::filesystem::path file;  // where it was read from
  std::string name;            // also the default run folder: out/<name>
  std::string description;
  double duration = 0.0;       // s of simulated time
  ClockMode clock = ClockMode::lockstep;
  std::string bus = "udp";     // "udp" (a fresh loopback multicast bus per run) or a CAN interface
  MainframeSection mainframe;
  LinkSection link;
  OnboardSection onboard;
  PlantSection plant;
  PassCriteria pass;
};

// Reads and checks a scenario. Relative paths in it are taken from the scenario file's folder;
// [onboard] vehicle defaults to ../vehicle.toml from there (config/vehicle.toml for the scenarios
// in config/scenarios). Every file it names must exist. Throws config::ConfigError naming the
// file, the line and what was expected.
Scenario load_scenario(const std::filesystem::path& file);

// The vehicle config with a calibration fragment laid over it, as TOML text: the fragment is
// tables of the vehicle config's own keys ([initom] snrc = [...]), each value replacing the
// vehicle's. A key or table the vehicle config does not have, or a value of another type, is a
// config::ConfigError naming the fragment's file and line.
std::string calibrated_vehicle(const std::filesystem::path& vehicle,
                               const std::filesystem::path& fragment);

// Every file the scenario's processes will read (commands or hand script, the mainframe's config,
// the link config, the vehicle config with its calibration and sensor fragments, the plant
// config), loaded as the process will load it, so that a damaged one is found before anything
// starts. Throws (config::ConfigError or the loader's own error) naming the user's file and line:
// for a calibration fragment the fragment's, not the run's merged vehicle config.
void check_scenario_files(const Scenario& scenario);

// "udp", "udp:GROUP:PORT" (checked by the bus as it opens) or a CAN interface name ("vcan0").
bool valid_bus(const std::string& bus);

}  // namespace flatfloor::sim
