#include "flatfloor/sim/summary.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "flatfloor/log/log.hpp"

namespace flatfloor::sim {

namespace {

namespace fs = std::filesystem;
constexpr double degree = std::numbers::pi / 180.0;
// Sample times are whole nanoseconds, so a difference of two of them misses a decimal limit by
// rounding: a time limit is met within a microsecond.
constexpr double time_tolerance = 1e-6;  // s

// The streams and columns the summary reads (docs/simulation.md names their producers).
constexpr const char* state_stream = "plant.state";
constexpr const char* command_stream = "mainframe.command";
constexpr const char* telemetry_stream = "mainframe.telemetry";
constexpr const char* taken_stream = "onboard.command";
constexpr const char* counters_stream = "plant.counters";
// XMIT's hardware-failure telemetry (ch. 4.3): FLAG -1 with -99 in every word.
constexpr double failure_flag = -1.0;

// One stream's samples, reduced to the columns asked for, in file order.
struct Series {
  std::vector<double> t;                    // s
  std::vector<std::vector<double>> values;  // values[sample][column asked]
  std::size_t size() const { return t.size(); }
};

// Reads `stream` of `log`; the columns must all exist. A missing file, a missing stream or a
// torn tail becomes a note (the samples before a tear are kept).
std::optional<Series> read_series(const fs::path& log, const std::string& stream,
                                  const std::vector<std::string>& columns, std::int64_t origin_ns,
                                  std::vector<std::string>& notes) {
  try {
    log::Reader reader(log.string());
    std::optional<log::StreamId> id;
    std::vector<std::size_t> index;
    std::optional<log::StreamId> dropped_id;
    double dropped = 0;
    Series series;
    while (auto sample = reader.next()) {
      if (!id) {
        const auto& specs = reader.streams();
        for (std::size_t i = 0; i < specs.size() && !id; ++i) {
          if (specs[i].name != stream) continue;
          id = static_cast<log::StreamId>(i);
          for (const auto& c : columns) {
            const auto& cols = specs[i].columns;
            const auto at = std::find_if(cols.begin(), cols.end(),
                                         [&](const log::Column& k) { return k.name == c; });
            if (at == cols.end())
              throw std::runtime_error(
                  fmt::format("stream {} has no column '{}'", stream, c));
            index.push_back(static_cast<std::size_t>(at - cols.begin()));
          }
        }
      }
      // Declared when the writer first dropped; its samples count what went since the last.
      if (!dropped_id && reader.streams()[sample->stream].name == log::Writer::dropped_stream_name)
        dropped_id = sample->stream;
      if (sample->stream == dropped_id) dropped += sample->values.at(0);
      if (!id || sample->stream != *id) continue;
      std::vector<double> row;
      row.reserve(index.size());
      for (const auto i : index) row.push_back(sample->values.at(i));
      series.t.push_back(static_cast<double>(sample->t_ns - origin_ns) * 1e-9);
      series.values.push_back(std::move(row));
    }
    if (!reader.stop_reason().empty())
      notes.push_back(fmt::format("{}: {}", log.string(), reader.stop_reason()));
    if (dropped > 0)
      notes.push_back(fmt::format("{}: {} samples dropped, the disk not keeping up (stream {}): "
                                  "the figures miss them",
                                  log.string(), dropped, log::Writer::dropped_stream_name));
    if (!id) {
      notes.push_back(fmt::format("{}: no stream {}", log.string(), stream));
      return std::nullopt;
    }
    return series;
  } catch (const std::exception& e) {
    const std::string what = e.what();
    notes.push_back(what.find(log.string()) == std::string::npos
                        ? fmt::format("{}: {}", log.string(), what)
                        : what);
    return std::nullopt;
  }
}

double wrap(double angle) {
  const double w = std::remainder(angle, 2.0 * std::numbers::pi);
  return std::abs(w);
}

// The command TOM-B executes at each time: the latest it took (onboard.command, logged as each
// major cycle takes it). That is after the link's delay, the uplink's bit time (10 kbit/s, about
// 20 ms a frame) and the wait for the executive's next cycle, and never a command the link lost in
// an outage: the mainframe's send time plus the delay would judge TOM-B against a command it did
// not have yet. Before the first, the first: TOM-B starts where the first command puts it.
class CommandInForce {
 public:
  explicit CommandInForce(const Series& taken) : taken_(taken) {}
  bool empty() const { return taken_.size() == 0; }
  // `t` never decreases between calls.
  const std::vector<double>& at(double t) {
    while (next_ + 1 < taken_.size() && taken_.t[next_ + 1] <= t) ++next_;
    return taken_.values[next_];
  }

 private:
  const Series& taken_;
  std::size_t next_ = 0;
};

struct ErrorSample {
  double t;
  Errors e;
};

bool within(const Errors& e, const PassCriteria& c) {
  return (!c.settle_position || e.position <= *c.settle_position) &&
         (!c.settle_yaw || e.yaw <= *c.settle_yaw);
}

void compute_errors(const Scenario& scenario, const Series& state, const Series& taken,
                    Summary& s) {
  CommandInForce command(taken);
  if (command.empty()) {
    s.notes.push_back("TOM-B took no command (onboard.command is empty): no errors computed");
    return;
  }
  std::vector<ErrorSample> errors;
  errors.reserve(state.size());
  for (std::size_t i = 0; i < state.size(); ++i) {
    const auto& c = command.at(state.t[i]);
    const auto& v = state.values[i];
    errors.push_back(
        {state.t[i], Errors{std::hypot(c[0] - v[0], c[1] - v[1]), wrap(c[2] - v[2]),
                            std::abs(c[3] - v[3])}});
  }
  if (errors.empty()) return;
  s.final_error = errors.back().e;

  const auto& pass = scenario.pass;
  if (pass.settle_position || pass.settle_yaw) {
    // The settling time is the start of the last run of in-band samples that reaches the end.
    std::size_t first = errors.size();
    while (first > 0 && within(errors[first - 1].e, pass)) --first;
    if (first < errors.size()) {
      s.settling_time = errors[first].t;
      Errors worst;
      for (std::size_t i = first; i < errors.size(); ++i) {
        worst.position = std::max(worst.position, errors[i].e.position);
        worst.yaw = std::max(worst.yaw, errors[i].e.yaw);
      }
      s.worst_after_settling = worst;
    }
  }

  Tracking tracking;
  double sum_position = 0.0;
  double sum_yaw = 0.0;
  double sum_pitch = 0.0;
  for (const auto& [t, e] : errors) {
    if (t < pass.track_from) continue;
    ++tracking.samples;
    sum_position += e.position * e.position;
    sum_yaw += e.yaw * e.yaw;
    tracking.max_position = std::max(tracking.max_position, e.position);
    tracking.max_yaw = std::max(tracking.max_yaw, e.yaw);
    sum_pitch += e.pitch * e.pitch;
    tracking.max_pitch = std::max(tracking.max_pitch, e.pitch);
  }
  if (tracking.samples > 0) {
    tracking.rms_position = std::sqrt(sum_position / static_cast<double>(tracking.samples));
    tracking.rms_yaw = std::sqrt(sum_yaw / static_cast<double>(tracking.samples));
    tracking.rms_pitch = std::sqrt(sum_pitch / static_cast<double>(tracking.samples));
    s.tracking = tracking;
  }
}

void compute_jump(const Scenario& scenario, const Series& state, Summary& s) {
  if (scenario.link.outages.empty() || state.size() == 0) return;
  const double start = scenario.link.outages.front().start;
  // Where the base was as the link went: the last sample at or before the cut.
  std::size_t i = 0;
  while (i + 1 < state.size() && state.t[i + 1] <= start) ++i;
  const double x0 = state.values[i][0];
  const double y0 = state.values[i][1];
  double largest = 0.0;
  for (; i < state.size(); ++i)
    largest = std::max(largest, std::hypot(state.values[i][0] - x0, state.values[i][1] - y0));
  s.largest_jump = largest;
}

// plant.counters: per sample, "loaded" (channels loaded with a non-zero count this major cycle)
// and "on" (channels firing at the sample's time).
void compute_firings(const Scenario& scenario, const Series& counters, Summary& s) {
  double loaded = 0.0;
  for (const auto& v : counters.values) loaded += v[0];
  s.firings = static_cast<std::uint64_t>(std::llround(loaded));
  if (scenario.plant.faults.empty()) return;
  const double fault = scenario.plant.faults.front().time;
  // Every thruster is off from the first sample after which none fires again; its time after
  // the fault is how long the vehicle took to make itself safe.
  std::optional<double> last_on;
  for (std::size_t i = 0; i < counters.size(); ++i)
    if (counters.values[i][1] > 0.0) last_on = counters.t[i];
  double off = fault;
  if (last_on && *last_on >= fault) {
    const auto after = std::upper_bound(counters.t.begin(), counters.t.end(), *last_on);
    if (after == counters.t.end()) return;  // still firing when the log ends: never off
    off = *after;
  }
  s.thrusters_off_at = off;
  s.thrusters_off_after_fault = off - fault;
}

void read_plant_summary(const fs::path& file, Summary& s) {
  std::ifstream in(file);
  if (!in) {
    s.notes.push_back(fmt::format("{}: not written", file.string()));
    return;
  }
  try {
    const auto json = nlohmann::json::parse(in);
    if (json.contains("propellant_used")) s.propellant_used = json.at("propellant_used").get<double>();
    if (json.contains("collision") && !json.at("collision").is_null()) {
      const auto& c = json.at("collision");
      s.collision = Collision{c.at("t").get<double>(), c.at("x").get<double>(),
                              c.at("y").get<double>()};
    }
  } catch (const std::exception& e) {
    s.notes.push_back(fmt::format("{}: {}", file.string(), e.what()));
  }
}

std::string metres(std::optional<double> v) {
  return v ? fmt::format("{:.4f} m", *v) : "n/a";
}
std::string degrees(std::optional<double> v) {
  return v ? fmt::format("{:.3f} deg", *v / degree) : "n/a";
}
std::string seconds(std::optional<double> v) {
  return v ? fmt::format("{:.2f} s", *v) : "never";
}

void add(Summary& s, std::string name, std::string expected, std::string measured, bool passed) {
  s.criteria.push_back({std::move(name), std::move(expected), std::move(measured), passed});
}

// "<= limit": the measured value, n/a when it could not be measured.
void add_limit(Summary& s, const char* name, std::optional<double> limit,
               std::optional<double> measured, bool angle) {
  if (!limit) return;
  const auto show = [&](std::optional<double> v) { return angle ? degrees(v) : metres(v); };
  add(s, name, "<= " + show(limit), show(measured), measured && *measured <= *limit);
}

bool matches(Outcome outcome, Expect expect) {
  switch (expect) {
    case Expect::complete: return outcome == Outcome::complete;
    case Expect::abort: return outcome == Outcome::abort;
    case Expect::collision: return outcome == Outcome::collision;
  }
  return false;
}

void judge(const Scenario& scenario, Summary& s) {
  const auto& c = scenario.pass;
  add(s, "expect", to_string(c.expect),
      s.failure.empty() ? to_string(s.outcome)
                        : fmt::format("{} ({})", to_string(s.outcome), s.failure),
      matches(s.outcome, c.expect));
  if (c.expect == Expect::abort)
    add(s, "abort_telemetry", "-99 telemetry at the mainframe",
        s.abort_telemetry_time ? fmt::format("at {:.2f} s", *s.abort_telemetry_time) : "none",
        s.abort_telemetry_time.has_value());
  if (c.expect == Expect::collision)
    add(s, "collision", "reported by the plant",
        s.collision ? fmt::format("at {:.2f} s, x {:.3f} m, y {:.3f} m", s.collision->t,
                                  s.collision->x, s.collision->y)
                    : "none",
        s.collision.has_value());

  const auto worst = s.worst_after_settling;
  add_limit(s, "settle_position", c.settle_position,
            worst ? std::optional<double>(worst->position) : std::nullopt, false);
  add_limit(s, "settle_yaw_deg", c.settle_yaw,
            worst ? std::optional<double>(worst->yaw) : std::nullopt, true);
  if (c.settle_within)
    add(s, "settle_within", fmt::format("<= {:.2f} s", *c.settle_within),
        seconds(s.settling_time), s.settling_time && *s.settling_time <= *c.settle_within + time_tolerance);
  if (c.hold_for) {
    const auto held = s.settling_time
                          ? std::optional<double>(s.simulated_seconds - *s.settling_time)
                          : std::nullopt;
    add(s, "hold_for", fmt::format(">= {:.2f} s in the band", *c.hold_for),
        held ? fmt::format("{:.2f} s", *held) : "never settled", held && *held >= *c.hold_for - time_tolerance);
  }
  const auto tracking = s.tracking;
  const auto pick = [&](double Tracking::*field) {
    return tracking ? std::optional<double>((*tracking).*field) : std::nullopt;
  };
  add_limit(s, "max_rms_position", c.max_rms_position, pick(&Tracking::rms_position), false);
  add_limit(s, "max_rms_yaw_deg", c.max_rms_yaw, pick(&Tracking::rms_yaw), true);
  add_limit(s, "max_position_error", c.max_position_error, pick(&Tracking::max_position), false);
  add_limit(s, "max_yaw_error_deg", c.max_yaw_error, pick(&Tracking::max_yaw), true);
  add_limit(s, "max_rms_pitch_deg", c.max_rms_pitch, pick(&Tracking::rms_pitch), true);
  add_limit(s, "max_pitch_error_deg", c.max_pitch_error, pick(&Tracking::max_pitch), true);
  if (c.thrusters_off_within)
    add(s, "thrusters_off_within",
        fmt::format("<= {:.3f} s after the abort", *c.thrusters_off_within),
        s.thrusters_off_after_abort ? fmt::format("{:.3f} s", *s.thrusters_off_after_abort)
        : s.abort_telemetry_time    ? "still firing when the log ends"
                                    : "n/a (no -99 telemetry)",
        s.thrusters_off_after_abort &&
            *s.thrusters_off_after_abort <= *c.thrusters_off_within + time_tolerance);
  add_limit(s, "no_jump", c.no_jump, s.largest_jump, false);
}

nlohmann::ordered_json optional_json(std::optional<double> v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json errors_json(const std::optional<Errors>& e) {
  if (!e) return nullptr;
  return {{"position_m", e->position}, {"yaw_deg", e->yaw / degree}};
}

}  // namespace

const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::complete: return "complete";
    case Outcome::abort: return "abort";
    case Outcome::collision: return "collision";
    case Outcome::failed: return "failed";
    case Outcome::interrupted: return "interrupted";
  }
  return "?";
}

bool Summary::passed() const {
  return !criteria.empty() &&
         std::all_of(criteria.begin(), criteria.end(), [](const Criterion& c) { return c.passed; });
}

Summary summarize(const Scenario& scenario, const RunRecord& run) {
  Summary s;
  s.scenario = scenario.name;
  s.outcome = run.outcome;
  s.expected = scenario.pass.expect;
  s.failure = run.failure;
  s.wall_seconds = run.wall_seconds;
  s.cpu_seconds = run.cpu_seconds;

  const auto origin = run.time_origin_ns;
  const auto state =
      read_series(run.plant_log, state_stream, {"x", "y", "yaw", "pitch"}, origin, s.notes);
  const auto commands =
      read_series(run.mainframe_log, command_stream, {"x", "y", "yaw", "pitch"}, origin, s.notes);
  if (state) {
    s.state_samples = state->size();
    if (state->size() > 0) s.simulated_seconds = state->t.back();
    compute_jump(scenario, *state, s);
  }
  if (commands) s.command_samples = commands->size();
  const auto taken =
      read_series(run.onboard_log, taken_stream, {"x", "y", "yaw", "pitch"}, origin, s.notes);
  if (state && taken && commands && commands->size() > 0) compute_errors(scenario, *state, *taken, s);

  if (const auto counters =
          read_series(run.plant_log, counters_stream, {"loaded", "on"}, origin, s.notes))
    compute_firings(scenario, *counters, s);
  std::optional<double> abort_sent;
  if (const auto telemetry =
          read_series(run.mainframe_log, telemetry_stream, {"flag"}, origin, s.notes)) {
    for (std::size_t i = 0; i < telemetry->size() && !s.abort_telemetry_time; ++i) {
      if (telemetry->values[i][0] != failure_flag) continue;
      s.abort_telemetry_time = telemetry->t[i];
      // The mainframe takes telemetry in at its next cycle: the -99 left TOM-B one telemetry
      // interval before it was logged, and the link's delay before that.
      const double interval = i > 0 ? telemetry->t[i] - telemetry->t[i - 1] : 0.0;
      abort_sent = telemetry->t[i] - interval - scenario.link.delay;
    }
  }
  if (s.thrusters_off_at && abort_sent)
    s.thrusters_off_after_abort = std::max(0.0, *s.thrusters_off_at - *abort_sent);
  read_plant_summary(run.plant_summary, s);
  // Each stream of a log read alone: a missing file would be noted once per stream.
  std::vector<std::string> unique;
  for (auto& n : s.notes)
    if (std::find(unique.begin(), unique.end(), n) == unique.end()) unique.push_back(std::move(n));
  s.notes = std::move(unique);
  judge(scenario, s);
  return s;
}

std::string format_summary(const Summary& s) {
  std::string out = fmt::format("scenario {}: {}\n", s.scenario, s.passed() ? "PASS" : "FAIL");
  const auto line = [&](std::string_view what, const std::string& value) {
    out += fmt::format("  {:<28} {}\n", what, value);
  };
  line("outcome", to_string(s.outcome));
  line("simulated / wall", fmt::format("{:.1f} s / {:.1f} s ({:.1f} x real time)",
                                       s.simulated_seconds, s.wall_seconds,
                                       s.wall_seconds > 0 ? s.simulated_seconds / s.wall_seconds
                                                          : 0.0));
  if (!s.cpu_seconds.empty()) {
    std::string cpu;
    for (const auto& [name, t] : s.cpu_seconds)
      cpu += fmt::format("{}{} {:.2f} s ({:.1f} %)", cpu.empty() ? "" : ", ", name, t,
                         s.wall_seconds > 0 ? 100.0 * t / s.wall_seconds : 0.0);
    line("CPU (share of wall)", cpu);
  }
  line("settling time", seconds(s.settling_time));
  if (s.final_error)
    line("final error", fmt::format("{} , {}", metres(s.final_error->position),
                                    degrees(s.final_error->yaw)));
  if (s.worst_after_settling)
    line("worst after settling", fmt::format("{} , {}", metres(s.worst_after_settling->position),
                                             degrees(s.worst_after_settling->yaw)));
  if (s.tracking)
    line("tracking RMS / max",
         fmt::format("{} / {} , {} / {}", metres(s.tracking->rms_position),
                     metres(s.tracking->max_position), degrees(s.tracking->rms_yaw),
                     degrees(s.tracking->max_yaw)));
  if (s.tracking)
    line("pitch tracking RMS / max",
         fmt::format("{} / {}", degrees(s.tracking->rms_pitch), degrees(s.tracking->max_pitch)));
  line("firings", fmt::format("{}", s.firings));
  line("propellant used", s.propellant_used ? fmt::format("{:.4f} kg", *s.propellant_used) : "n/a");
  if (s.collision)
    line("collision", fmt::format("at {:.2f} s, x {:.3f} m, y {:.3f} m", s.collision->t,
                                  s.collision->x, s.collision->y));
  if (s.abort_telemetry_time) line("-99 telemetry", seconds(s.abort_telemetry_time));
  if (s.thrusters_off_after_fault)
    line("thrusters off after fault", seconds(s.thrusters_off_after_fault));
  if (s.thrusters_off_after_abort)
    line("thrusters off after abort", seconds(s.thrusters_off_after_abort));
  if (s.largest_jump) line("largest move after the cut", metres(s.largest_jump));
  out += "  criteria:\n";
  for (const auto& c : s.criteria)
    out += fmt::format("    {:<4} {:<22} expected {}, measured {}\n", c.passed ? "ok" : "FAIL",
                       c.name, c.expected, c.measured);
  for (const auto& n : s.notes) out += fmt::format("  note: {}\n", n);
  return out;
}

std::string summary_json(const Summary& s) {
  nlohmann::ordered_json j;
  j["scenario"] = s.scenario;
  j["passed"] = s.passed();
  j["outcome"] = to_string(s.outcome);
  j["expected"] = to_string(s.expected);
  j["failure"] = s.failure;
  j["simulated_s"] = s.simulated_seconds;
  j["wall_s"] = s.wall_seconds;
  j["cpu_s"] = s.cpu_seconds;
  j["state_samples"] = s.state_samples;
  j["command_samples"] = s.command_samples;
  j["settling_time_s"] = optional_json(s.settling_time);
  j["final_error"] = errors_json(s.final_error);
  j["worst_after_settling"] = errors_json(s.worst_after_settling);
  if (s.tracking)
    j["tracking"] = {{"rms_position_m", s.tracking->rms_position},
                     {"max_position_m", s.tracking->max_position},
                     {"rms_yaw_deg", s.tracking->rms_yaw / degree},
                     {"max_yaw_deg", s.tracking->max_yaw / degree},
                     {"rms_pitch_deg", s.tracking->rms_pitch / degree},
                     {"max_pitch_deg", s.tracking->max_pitch / degree},
                     {"samples", s.tracking->samples}};
  else
    j["tracking"] = nullptr;
  j["firings"] = s.firings;
  j["propellant_used_kg"] = optional_json(s.propellant_used);
  if (s.collision)
    j["collision"] = {{"t_s", s.collision->t}, {"x_m", s.collision->x}, {"y_m", s.collision->y}};
  else
    j["collision"] = nullptr;
  j["abort_telemetry_s"] = optional_json(s.abort_telemetry_time);
  j["thrusters_off_after_fault_s"] = optional_json(s.thrusters_off_after_fault);
  j["thrusters_off_after_abort_s"] = optional_json(s.thrusters_off_after_abort);
  j["largest_jump_m"] = optional_json(s.largest_jump);
  auto criteria = nlohmann::ordered_json::array();
  for (const auto& c : s.criteria)
    criteria.push_back(
        {{"name", c.name}, {"expected", c.expected}, {"measured", c.measured}, {"passed", c.passed}});
  j["criteria"] = criteria;
  j["notes"] = s.notes;
  return j.dump(2) + "\n";
}

}  // namespace flatfloor::sim
