#pragma once
// What a run did, from its logs (docs/scenarios.md, "The summary"): the plant's true state
// (plant.state) against the command TOM-B was executing, which is the mainframe's command
// (mainframe.command) delayed by the link's one-way delay; the thrusters' firings
// (plant.counters); the telemetry the mainframe received (mainframe.telemetry); propellant and
// the collision from the plant's summary JSON. Then each pass criterion of the scenario with its
// result.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "flatfloor/sim/scenario.hpp"

namespace flatfloor::sim {

// How the run ended, as the launcher saw the processes end.
enum class Outcome {
  complete,     // the plant ran the duration and every process finished cleanly
  abort,        // flatfloor-onboard ended on a hardware failure or an abort (exit 4 or 3)
  collision,    // flatfloor-plant stopped the run at the floor's edge (exit 6)
  failed,       // any other exit, or a process that could not start
  interrupted,  // SIGINT or SIGTERM to the launcher
};
const char* to_string(Outcome outcome);

// What the summary is computed from.
struct RunRecord {
  Outcome outcome = Outcome::failed;
  std::string failure;                   // why, for failed (empty otherwise)
  std::filesystem::path plant_log;       // plant.fflog
  std::filesystem::path mainframe_log;   // mainframe.fflog
  std::filesystem::path onboard_log;     // onboard.fflog: the commands TOM-B took
  std::filesystem::path plant_summary;   // the plant's --summary-json; may be missing
  double wall_seconds = 0.0;             // the launcher's wall clock from start to the last exit
  std::map<std::string, double> cpu_seconds;  // each process's user + system CPU time
  std::int64_t time_origin_ns = 0;  // the logs' time of the run's start: 0 in lockstep, the
                                    // launcher's CLOCK_MONOTONIC at the start in real time
};

struct Errors {
  double position = 0.0;  // m, distance from the commanded x, y
  double yaw = 0.0;       // rad, |commanded yaw - yaw| wrapped into [0, pi]
  double pitch = 0.0;     // rad, |commanded pitch - the pitch drive's angle| (Table 2-5's axis)
};

struct Tracking {
  double rms_position = 0.0;  // m
  double max_position = 0.0;  // m
  double rms_yaw = 0.0;       // rad
  double max_yaw = 0.0;       // rad
  double rms_pitch = 0.0;     // rad
  double max_pitch = 0.0;     // rad
  std::size_t samples = 0;
};

struct Collision {
  double t = 0.0;  // s
  double x = 0.0;  // m
  double y = 0.0;  // m
};

struct Criterion {
  std::string name;      // the scenario's key, e.g. "settle_position"
  std::string expected;  // in words with units, e.g. "<= 0.005 m"
  std::string measured;  // e.g. "0.0021 m", "never"
  bool passed = false;
};

struct Summary {
  std::string scenario;
  Outcome outcome = Outcome::failed;
  Expect expected = Expect::complete;
  std::string failure;
  double simulated_seconds = 0.0;  // the last true-state sample's time
  double wall_seconds = 0.0;
  std::map<std::string, double> cpu_seconds;  // by process
  std::size_t state_samples = 0;
  std::size_t command_samples = 0;

  std::optional<double> settling_time;         // s from the start; none: never settled
  std::optional<Errors> final_error;           // at the last true-state sample
  std::optional<Errors> worst_after_settling;  // from the settling time to the end
  std::optional<Tracking> tracking;            // from pass.track_from to the end
  std::uint64_t firings = 0;                   // thruster channels loaded with a non-zero count
  std::optional<double> propellant_used;       // kg
  std::optional<Collision> collision;
  std::optional<double> abort_telemetry_time;  // s: the first -99 telemetry at the mainframe
  std::optional<double> thrusters_off_after_fault;  // s from the first fault to every thruster off
  std::optional<double> thrusters_off_after_abort;  // s from TOM-B's first -99 telemetry to it
  std::optional<double> thrusters_off_at;            // s: every thruster off from then on
  std::optional<double> largest_jump;          // m, from the first outage's start to the end

  std::vector<std::string> notes;  // what could not be read (a missing log, a torn tail)
  std::vector<Criterion> criteria;

  bool passed() const;  // every criterion passed (and there is at least one: the outcome)
};

// Never throws for a damaged or missing log: what cannot be read becomes a note, and the
// criteria that needed it fail with "n/a".
Summary summarize(const Scenario& scenario, const RunRecord& run);

// The table the launcher prints.
std::string format_summary(const Summary& summary);
// The figures as a JSON document (docs/scenarios.md lists every key).
std::string summary_json(const Summary& summary);

}  // namespace flatfloor::sim
