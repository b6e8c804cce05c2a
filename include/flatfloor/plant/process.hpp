#pragma once
// flatfloor-plant (docs/plant.md, docs/simulation.md): TOM-B's dynamics and sensors behind the
// five device-node emulators on a CAN bus, the true-state log, and in lockstep the clock of the
// whole simulation (sim::Leader). The program's main only parses the command line.

#include <array>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace flatfloor::plant {

// --fault KIND@T: from simulated time T (s) on,
//   dac-dies       the DAC node is dead: no heartbeat, no answers, its outputs de-energised
//   nav-lost       the navigation node reports "no fix"
//   counters-dead  the down-counter node is dead: no heartbeat, no answers, every valve closed
//   jet-off:N      the jet of JETBUF channel N (1..40) is stuck off: its valve stays closed while
//                  the node counts its loads as any other
enum class FaultKind { dac_dies, nav_lost, counters_dead, jet_off };
struct FaultSpec {
  FaultKind kind = FaultKind::dac_dies;
  double time = 0.0;  // s
  int channel = 0;    // jet_off: the JETBUF channel
};
// Throws std::invalid_argument naming the text and what was expected.
FaultSpec parse_fault(const std::string& text);
const char* to_string(FaultKind kind);

struct ProcessOptions {
  std::string config;                  // config/plant.toml; empty: the built-in defaults
  std::string bus;                     // can::open_bus spec: vcan0, udp:GROUP:PORT
  double period = 0.1;                 // s: the major cycle (the executive's MAJOR)
  std::optional<double> duration;      // s of simulated time; none: until stopped
  std::string log;                     // run log; empty: none
  std::vector<std::string> followers;  // NAME:IN_FD:OUT_FD, ticked in this order (lockstep)
  std::string can_input;               // lockstep: the total of the host's CAN frames
  std::vector<std::string> faults;     // KIND@T
  std::string summary_json;            // empty: none
  std::optional<std::array<double, 3>> initial;  // x (m), y (m), yaw (rad): replaces the config's
};

// Exit statuses.
inline constexpr int exit_complete = 0;   // the duration ran out, or stopped by SIGINT/SIGTERM
inline constexpr int exit_failure = 1;    // a follower died, frames never came, an I/O error
inline constexpr int exit_usage = 2;      // a bad command line or config
inline constexpr int exit_collision = 6;  // TOM-B reached the floor's edge

// plant.events codes; the value says which or how much.
enum class EventCode {
  collision = 1,      // value: the edge, 0 -x, 1 +x, 2 -y, 3 +y
  tank_empty = 2,     // value: propellant used, kg
  dac_dies = 3,       // value: the fault's time, s
  nav_lost = 4,       // value: the fault's time, s
  counters_dead = 5,  // value: the fault's time, s
  saturation = 6,     // a channel began to saturate; value: 0 gyro, 1 accel x, 2 accel y,
                      // 3 nav x, 4 nav y, 5 nav heading
  jet_off = 7,        // value: the channel
};

// The command-line options of flatfloor-plant, into `options`.
void add_options(CLI::App& app, ProcessOptions& options);

// Runs the plant to its end; messages (one line each) go to `err`. Returns the exit status.
int run_plant(const ProcessOptions& options, std::ostream& err);

}  // namespace flatfloor::plant
