#include "flatfloor/plant/process.hpp"

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <charconv>
#include <chrono>
#include <csignal>
#include <fstream>
#include <ostream>
#include <stdexcept>

#include "flatfloor/config/error.hpp"
#include "flatfloor/log/output.hpp"
#include "flatfloor/sim/lockstep.hpp"
#include "plant_run.hpp"

namespace flatfloor::plant {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;  // CLOCK_MONOTONIC

// How long the plant waits for a follower's done, and for the host's frames once its follower
// said it sent them; past either the peer is dead or hung.
constexpr auto follower_timeout = 60s;
constexpr auto frames_timeout = 10s;
// The longest wait on the buses before the loop looks around again.
constexpr auto poll_slice = 20ms;
// Real time: the longest the base goes unintegrated between frames (20 counter ticks).
constexpr auto realtime_slice = 2ms;

std::atomic<bool> stop_requested{false};
// Also ends the lockstep waits: in one the plant would otherwise wait out a stopped follower.
extern "C" void on_stop(int) {
  stop_requested = true;
  sim::request_stop();
}

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::int64_t to_ns(double seconds) { return std::llround(seconds * 1e9); }

std::chrono::milliseconds until(Clock::time_point t) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(t - Clock::now());
  return std::clamp(left, 0ms, std::chrono::milliseconds(poll_slice));
}

// Sends "end" to every follower however the run ends.
struct Ending {
  sim::Leader* leader = nullptr;
  ~Ending() {
    if (leader != nullptr) leader->end_all();
  }
};

void wait_for_done(PlantRun& run, sim::Leader& leader, std::size_t i, std::uint64_t cycle) {
  const auto give_up = Clock::now() + follower_timeout;
  const auto& name = leader.follower(i).name;
  for (;;) {
    try {
      if (leader.poll_done(i, cycle)) return;
    } catch (const std::runtime_error& e) {
      throw Failure(fmt::format("follower {}, tick {}: {}", name, cycle, e.what()));
    }
    run.serve(run.now_ns());
    if (stop_requested)
      throw Failure(fmt::format("stopped (SIGTERM or SIGINT) while waiting for follower {}'s answer "
                                "to tick {}", name, cycle));
    if (Clock::now() > give_up)
      throw Failure(fmt::format("follower {} did not answer tick {} within {} s", name, cycle,
                                follower_timeout.count()));
    run.wait(leader.done_fd(i), until(give_up));
  }
}

void wait_for_host_frames(PlantRun& run, std::uint64_t want, const std::string& key,
                          std::uint64_t cycle) {
  const auto give_up = Clock::now() + frames_timeout;
  while (run.host_frames() < want) {
    run.serve(run.now_ns());
    if (run.host_frames() >= want) break;
    if (stop_requested)
      throw Failure(fmt::format("stopped (SIGTERM or SIGINT) at tick {} while waiting for {}'s CAN "
                                "frames", cycle, key));
    if (Clock::now() > give_up)
      throw Failure(fmt::format("tick {}: {} = {} CAN frames sent, but the bus brought {} within "
                                "{} s",
                                cycle, key, want, run.host_frames(), frames_timeout.count()));
    run.wait(-1, until(give_up));
  }
  run.serve(run.now_ns());
}

bool finished(const PlantRun& run, const std::optional<std::int64_t>& duration_ns) {
  return run.dynamics().collision() || stop_requested ||
         (duration_ns && run.now_ns() >= *duration_ns);
}

// Lockstep (docs/simulation.md): [0, t_1) first, then for each cycle k the followers' ticks at
// t_k, the host's frames, and [t_k, t_k+1).
void run_lockstep(PlantRun& run, const ProcessOptions& o, std::optional<std::int64_t> duration_ns) {
  std::vector<sim::Endpoint> endpoints;
  for (const auto& f : o.followers) endpoints.push_back(sim::parse_endpoint(f, "--follower"));
  sim::Leader leader(std::move(endpoints));
  Ending ending{&leader};
  run.integrate_cycle();
  for (std::uint64_t k = 1; !finished(run, duration_ns); ++k) {
    run.apply_faults();
    for (std::size_t i = 0; i < leader.size(); ++i) {
      try {
        leader.tick(i, k, std::chrono::nanoseconds(run.now_ns()));
      } catch (const std::runtime_error& e) {
        throw Failure(fmt::format("follower {}, tick {}: {}", leader.follower(i).name, k, e.what()));
      }
      wait_for_done(run, leader, i, k);
    }
    if (!o.can_input.empty())
      wait_for_host_frames(run, sim::count_of(leader.counts(), o.can_input), o.can_input, k);
    run.integrate_cycle();
  }
}

// Real time: on CLOCK_MONOTONIC, the base integrated up to each frame as it comes, so that a load
// fires from the tick it arrived in and a SYNC finds the nodes' readings of that instant. Between
// frames it is kept within a slice of the clock: a SYNC then finds at most a slice to integrate
// before the nodes answer it, as a real node answers at once (a span's worth took 2-5 ms in the
// vcan rig's emulated machine, and a tenth of the cycles missed the executive's 10 ms budget).
// The log is written once the nodes have answered the SYNC that closed a cycle.
void run_realtime(PlantRun& run, Clock::time_point start, std::optional<std::int64_t> duration_ns) {
  run.set_synchronous();
  const auto now = [&] { return (Clock::now() - start).count(); };
  while (!finished(run, duration_ns) && !stop_requested) {
    const auto cycles = run.cycles();
    run.advance_to(now());
    run.serve(now());
    if (run.cycles() != cycles) run.flush();
    const auto due = std::min(start + std::chrono::nanoseconds(run.span_close_ns()),
                              Clock::now() + realtime_slice);
    if (Clock::now() < due) run.wait(-1, until(due));
  }
  run.flush();
}

nlohmann::json summary(const PlantRun& run) {
  const auto& d = run.dynamics();
  const auto& s = d.state();
  const auto& m = run.motor_positions();
  nlohmann::json j;
  j["time"] = static_cast<double>(run.now_ns()) * 1e-9;
  j["cycles"] = run.cycles();
  j["final"] = {{"x", s.position.x()},   {"y", s.position.y()},   {"yaw", s.yaw},
                {"vx", s.velocity.x()},  {"vy", s.velocity.y()},  {"yaw_rate", s.yaw_rate},
                {"z", m[0]},             {"pitch", m[1]},         {"roll", m[2]},
                {"mass", d.mass()}};
  if (const auto& c = d.collision())
    j["collision"] = {{"t", c->time},
                      {"x", c->state.position.x()},
                      {"y", c->state.position.y()},
                      {"yaw", c->state.yaw},
                      {"edge", to_string(c->edge)},
                      {"corner", c->corner_name},
                      {"corner_x", c->corner.x()},
                      {"corner_y", c->corner.y()}};
  else
    j["collision"] = nullptr;
  j["firings"] = run.firings();
  j["impulse"] = d.total_impulse();
  j["propellant_used"] = d.propellant_used();
  j["propellant_left"] = d.config().propellant ? nlohmann::json(d.propellant_left()) : nullptr;
  j["tank_empty_at"] = d.tank_empty_at() ? nlohmann::json(*d.tank_empty_at()) : nullptr;
  j["dry_thruster_time"] = d.dry_thruster_time();
  j["sensor_saturations"] = run.saturations();
  j["can_frames"] = run.frames();
  j["host_frames"] = run.host_frames();
  auto faults = nlohmann::json::array();
  for (const auto& f : run.faults()) faults.push_back({{"kind", to_string(f.kind)}, {"t", f.time}});
  j["faults"] = faults;
  return j;
}

// `error`: why the run ended early (a follower gone, frames missing), empty when it did not.
void write_summary(const std::string& file, const PlantRun& run, const std::string& error) {
  auto j = summary(run);
  j["error"] = error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error);
  try {
    log::write_output(file, [&](std::ostream& out) { out << j.dump(2) << '\n'; });
  } catch (const std::runtime_error& e) {
    throw Failure(fmt::format("cannot write the summary: {}", e.what()));
  }
}

PlantSettings settings_of(const ProcessOptions& o) {
  auto s = o.config.empty() ? default_settings() : load_settings(o.config);
  if (o.initial) {
    s.initial.position = {(*o.initial)[0], (*o.initial)[1]};
    s.initial.yaw = (*o.initial)[2];
    validate(s, "--initial");
  }
  return s;
}

}  // namespace

const char* to_string(FaultKind kind) {
  switch (kind) {
    case FaultKind::dac_dies: return "dac-dies";
    case FaultKind::nav_lost: return "nav-lost";
    case FaultKind::counters_dead: return "counters-dead";
    case FaultKind::jet_off: return "jet-off";
  }
  return "?";
}

FaultSpec parse_fault(const std::string& text) {
  const auto expected = [&](const std::string& what) {
    return std::invalid_argument(fmt::format(
        "--fault {}: expected KIND@T, KIND one of dac-dies, nav-lost, counters-dead, jet-off:N "
        "(N a JETBUF channel 1..40) and T a time in s >= 0; {}",
        text, what));
  };
  const auto at = text.find('@');
  if (at == std::string::npos) throw expected("there is no '@'");
  const auto kind = text.substr(0, at);
  FaultSpec f;
  if (kind == "dac-dies") {
    f.kind = FaultKind::dac_dies;
  } else if (kind == "nav-lost") {
    f.kind = FaultKind::nav_lost;
  } else if (kind == "counters-dead") {
    f.kind = FaultKind::counters_dead;
  } else if (kind.starts_with("jet-off:")) {
    f.kind = FaultKind::jet_off;
    const auto channel = kind.substr(8);
    const auto [end, ec] = std::from_chars(channel.data(), channel.data() + channel.size(), f.channel);
    if (channel.empty() || ec != std::errc() || end != channel.data() + channel.size() ||
        f.channel < 1 || f.channel > 40)
      throw expected(fmt::format("'{}' is not a JETBUF channel 1..40", channel));
  } else {
    throw expected(fmt::format("'{}' is not a kind", kind));
  }
  const auto time = text.substr(at + 1);
  std::size_t used = 0;
  try {
    f.time = std::stod(time, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (time.empty() || used != time.size() || !std::isfinite(f.time) || f.time < 0.0)
    throw expected(fmt::format("'{}' is not a time", time));
  return f;
}

void add_options(CLI::App& app, ProcessOptions& o) {
  app.add_option("--config", o.config, "plant configuration (config/plant.toml); defaults built in")
      ->check(CLI::ExistingFile);
  app.add_option("--bus", o.bus, "the devices' CAN bus: vcan0, can0 or udp:GROUP:PORT")->required();
  app.add_option("--period", o.period, "major cycle, s (the executive's MAJOR)")
      ->check(CLI::Range(1e-3, 60.0));
  app.add_option("--duration", o.duration, "simulated time to run, s (default: until stopped)")
      ->check(CLI::PositiveNumber);
  app.add_option("--log", o.log, "run log to create (docs/log.md)");
  app.add_option("--follower", o.followers,
                 "NAME:IN_FD:OUT_FD: a lockstep follower, ticked in the order given");
  app.add_option("--can-input", o.can_input,
                 "lockstep: the total of the host's CAN frames to wait for, e.g. onboard.can_tx");
  app.add_option("--fault", o.faults, "KIND@T: dac-dies, nav-lost, counters-dead or jet-off:N from T s on");
  app.add_option("--summary-json", o.summary_json, "write the run's figures here as JSON");
  app.add_option("--initial", o.initial, "X,Y,YAW: TOM-B's start, m, m, rad (replaces the config's)")
      ->delimiter(',');
}

int run_plant(const ProcessOptions& o, std::ostream& err) {
  std::unique_ptr<PlantRun> run;
  const auto start = Clock::now();
  try {
    std::vector<FaultSpec> faults;
    for (const auto& f : o.faults) faults.push_back(parse_fault(f));
    if (!o.can_input.empty() && o.followers.empty())
      throw std::invalid_argument("--can-input needs --follower (it is the lockstep's)");
    if (o.initial)
      for (const double v : *o.initial)
        if (!std::isfinite(v)) throw std::invalid_argument("--initial: expected three finite numbers");
    const auto settings = settings_of(o);
    const auto period = std::chrono::nanoseconds(to_ns(o.period));
    const bool lockstep = !o.followers.empty();
    run = std::make_unique<PlantRun>(settings, o.bus, period, std::move(faults), o.log,
                                     log::loop_log_options(lockstep),
                                     lockstep ? 0 : start.time_since_epoch().count());
  } catch (const std::invalid_argument& e) {
    err << "flatfloor-plant: " << e.what() << '\n';
    return exit_usage;
  } catch (const config::ConfigError& e) {
    err << "flatfloor-plant: " << e.what() << '\n';
    return exit_usage;
  } catch (const std::exception& e) {
    err << "flatfloor-plant: " << e.what() << '\n';
    return exit_failure;
  }

  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  const std::optional<std::int64_t> duration_ns =
      o.duration ? std::optional<std::int64_t>(to_ns(*o.duration)) : std::nullopt;
  try {
    if (!o.followers.empty()) {
      run_lockstep(*run, o, duration_ns);
    } else {
      run_realtime(*run, start, duration_ns);
    }
    run->flush();
    if (!o.summary_json.empty()) write_summary(o.summary_json, *run, "");
  } catch (const std::exception& e) {
    err << "flatfloor-plant: " << e.what() << '\n';
    // The figures up to the failure still tell what happened (an aborting onboard ends the run
    // this way).
    try {
      run->flush();
      if (!o.summary_json.empty()) write_summary(o.summary_json, *run, e.what());
    } catch (const std::exception& again) {
      err << "flatfloor-plant: " << again.what() << '\n';
    }
    return exit_failure;
  }
  if (const auto& c = run->dynamics().collision()) {
    err << fmt::format("flatfloor-plant: collision with the floor edge at t = {:.4f} s, x = {:.4f} m, "
                       "y = {:.4f} m (edge {}: the {} corner at x = {:.4f} m, y = {:.4f} m)\n",
                       c->time, c->state.position.x(), c->state.position.y(), to_string(c->edge),
                       c->corner_name, c->corner.x(), c->corner.y());
    return exit_collision;
  }
  return exit_complete;
}

}  // namespace flatfloor::plant
