#pragma once
// One run of the plant, whatever drives its clock: the dynamics, the sensors, the device nodes
// and the log, advanced a sample span at a time in lockstep (a major cycle is inertial_samples
// spans), and up to each frame in real time. The lockstep and real-time loops (process.cpp)
// decide when.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/process.hpp"
#include "flatfloor/plant/sensors.hpp"
#include "flatfloor/plant/settings.hpp"
#include "node_set.hpp"
#include "run_log.hpp"

namespace flatfloor::plant {

class PlantRun {
 public:
  // Throws std::invalid_argument if the period is not a whole number of counter ticks, or has
  // fewer ticks than inertial samples. `log_base_ns` is added to every logged time (0 in
  // lockstep, the start on CLOCK_MONOTONIC in real time).
  PlantRun(const PlantSettings& settings, const std::string& bus, std::chrono::nanoseconds period,
           std::vector<FaultSpec> faults, const std::string& log, log::WriterOptions log_options,
           std::int64_t log_base_ns);

  // The host's frames and the nodes' answers: what is waiting is handled, and logged at `t_ns`
  // (simulation time, before the base is added).
  void serve(std::int64_t t_ns);
  void wait(int fd, std::chrono::milliseconds timeout) { nodes_.wait(fd, timeout); }
  // Frames the monitor has seen from the host (SYNC and the commands to nodes).
  std::uint64_t host_frames() const { return host_frames_; }

  // The faults due by now come into force.
  void apply_faults();
  // Lockstep: integrates the next sample span; true when it closed a major cycle (the resolvers
  // and the navigation fix then read the base for the next SYNC).
  bool step_span();
  void integrate_cycle();

  // Real time (docs/plant.md, "Real time"): the nodes are synchronous, as CANopen's are. Once
  // set, every SYNC ends the cycle at its tick before the nodes answer it: the open span closes (so the
  // sampler sends what it took since the last SYNC) and the resolvers and the navigation fix
  // read the base then. The spans before the last close by time, and so does the last if the
  // SYNC is more than a span late.
  void set_synchronous();
  // Integrates up to `t_ns` (whole ticks): whatever the nodes hold now (a load that has just
  // come) is in force from here.
  void advance_to(std::int64_t t_ns);
  // When the open span closes by time (once SYNCs come, the last one a span after it is due).
  std::int64_t span_close_ns() const;

  std::int64_t now_ns() const { return now_ns_; }  // simulation time
  std::uint64_t cycles() const { return cycles_; }
  const Dynamics& dynamics() const { return dynamics_; }
  std::uint64_t firings() const { return nodes_.counters().loads(); }
  std::uint64_t saturations() const { return sensors_.saturations(); }
  std::uint64_t frames() const { return frames_; }
  const std::array<double, motor_count>& motor_positions() const { return motors_; }
  const std::vector<FaultSpec>& faults() const { return faults_; }
  void flush() { log_.flush(); }

 private:
  void integrate_ticks(std::int64_t ticks, bool cycle_start);
  void close_span();
  void close_cycle();
  void on_sync(std::int64_t t_ns);
  void log_actuators(bool cycle_start);
  void note_saturation(const std::array<bool, 3>& saturated, std::size_t first_channel);

  PlantSettings settings_;
  Dynamics dynamics_;
  Sensors sensors_;
  NodeSet nodes_;
  RunLog log_;
  std::int64_t log_base_ns_;
  std::int64_t tick_ns_;
  std::int64_t ticks_per_cycle_;
  std::int64_t samples_;
  std::vector<FaultSpec> faults_;
  std::vector<bool> applied_;
  bool dacs_dead_ = false;
  bool counters_dead_ = false;
  bool nav_lost_ = false;
  std::uint64_t jets_off_ = 0;  // bit k: the jet of channel k + 1 is stuck off

  std::int64_t now_ns_ = 0;
  std::int64_t span_ = 0;  // the open span of the current cycle
  std::int64_t open_ticks_ = 0;  // integrated of it so far
  std::int64_t cycle_start_ns_ = 0;
  std::int64_t serving_ns_ = 0;  // the time serve() handles frames at
  bool cycle_began_at_sync_ = false;
  std::uint64_t cycles_ = 0;
  std::uint64_t host_frames_ = 0;
  std::uint64_t frames_ = 0;
  std::uint64_t loads_logged_ = 0;
  std::optional<DacLoads> dacs_logged_;
  std::array<bool, 6> saturated_{};  // gyro, accel x, accel y, nav x, nav y, heading
  bool tank_reported_ = false;
  bool collision_reported_ = false;
  // The motors' positions without roll's wrap: the resolvers read the shaft, which turns on.
  std::array<double, motor_count> motors_{};
  SpanSensing sensing_;  // of the open span
};

}  // namespace flatfloor::plant
