// A run log (docs/log.md) as calibration runs: the inertial and navigation samples, the down
// counters turned into the thrusters' drive, the whole split into runs. The log is either the
// plant's (its streams plant.*) or the on-board executive's (flatfloor-onboard --log, onboard.*):
// the same raw words, but the plant logs the counters' remaining counts and the executive its
// loads.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "drive.hpp"
#include "flatfloor/calib/readers.hpp"
#include "flatfloor/command.hpp"
#include "flatfloor/drivers/protocol.hpp"
#include "flatfloor/log/log.hpp"

namespace flatfloor::calib {
namespace {

// What a counter row holds.
enum class CounterRows {
  remaining,  // each channel's count left; 0: off
  loads,      // a load (0: the channel is not loaded and counts on), or all zeros: all off
};

struct Source {
  std::string_view whose;  // for messages
  std::string_view inertial, navigation, counters;
  CounterRows rows;
};

constexpr std::array<Source, 2> sources{{
    {"the plant's", "plant.inertial", "plant.navigation", "plant.counters",
     CounterRows::remaining},
    {"the on-board executive's", "onboard.inertial", "onboard.navigation", "onboard.counters",
     CounterRows::loads},
}};

constexpr std::string_view marker_stream = "ace.run";
constexpr std::string_view command_stream = "onboard.command";

// Where a stream's wanted columns are in its samples.
std::vector<std::size_t> columns_of(const std::string& file, const log::StreamSpec& spec,
                                    const std::vector<std::string>& wanted) {
  std::vector<std::size_t> at;
  for (const auto& name : wanted) {
    const auto it = std::find_if(spec.columns.begin(), spec.columns.end(),
                                 [&](const log::Column& c) { return c.name == name; });
    if (it == spec.columns.end()) {
      std::string have;
      for (const auto& c : spec.columns) have += (have.empty() ? "" : ", ") + c.name;
      throw InputError(fmt::format("log {}: stream {} has no column '{}' (its columns: {})", file,
                                   spec.name, name, have));
    }
    at.push_back(static_cast<std::size_t>(it - spec.columns.begin()));
  }
  return at;
}

struct Counters {
  double t = 0.0;
  std::array<double, onboard::jet_channel_count> counts{};
  std::uint64_t where = 0;
};

// The drive from the counter node's rows. The plant logs the remaining counts at each major
// cycle's start and whenever a load changes them: a channel with n counts left fires for n ticks
// from then on, unless a later row says otherwise. The executive logs what it sends: LDCTR "will
// only load the non-zero table entries", so a load's zero leaves that channel counting on, and
// only an all-off (all zeros) stops every channel. A channel reloaded as (or just before) its
// count runs out fires on without a break, so the thrust drop's clock keeps running.
std::vector<DriveStep> drive_from_counters(const std::string& file, const Source& source,
                                           const std::vector<Counters>& rows,
                                           const LogLayout& layout) {
  struct Edge {
    double t;
    std::size_t channel;
    bool on;
    std::uint64_t where;
  };
  std::vector<Edge> edges;
  std::array<double, onboard::jet_channel_count> until{};
  std::array<bool, onboard::jet_channel_count> open{};
  std::array<std::uint64_t, onboard::jet_channel_count> opened_by{};
  const auto close = [&](std::size_t ch, double t) {
    if (!open[ch]) return;
    edges.push_back({std::min(until[ch], t), ch, false, opened_by[ch]});
    open[ch] = false;
  };
  const bool loads = source.rows == CounterRows::loads;
  for (const auto& row : rows) {
    const bool all_off =
        std::all_of(row.counts.begin(), row.counts.end(), [](double n) { return n == 0.0; });
    for (std::size_t ch = 0; ch < row.counts.size(); ++ch) {
      const double count = row.counts[ch];
      if (count == 0.0) {
        if (!loads || all_off) close(ch, row.t);
        continue;
      }
      if (!(count > 0.0 && count <= 65535.0 && count == std::floor(count)))
        throw InputError(fmt::format(
            "log {}: {} sample {} (t = {:.4f} s): ch{} is {:g}; expected {}", file,
            source.counters, row.where, row.t, ch + 1, count,
            loads ? "a load of 1..65535 ticks, or 0 for a channel not loaded"
                  : "a whole count 0..65535"));
      const double tick = layout.channels[ch].tick;
      if (tick == 0.0)
        throw InputError(fmt::format("log {}: {} sample {} (t = {:.4f} s): channel {} fires, but "
                                     "it is in neither firing table of the vehicle config",
                                     file, source.counters, row.where, row.t, ch + 1));
      if (open[ch] && until[ch] < row.t - 0.5 * tick) close(ch, row.t);
      if (!open[ch]) {
        edges.push_back({row.t, ch, true, row.where});
        open[ch] = true;
        opened_by[ch] = row.where;
      }
      until[ch] = row.t + count * tick;
    }
  }
  for (std::size_t ch = 0; ch < until.size(); ++ch)
    close(ch, std::numeric_limits<double>::infinity());
  // Offs before ons at the same instant.
  std::stable_sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) {
    return a.t < b.t || (a.t == b.t && !a.on && b.on);
  });
  std::vector<DriveStep> steps;
  std::array<int, onboard::jet_channel_count> on{};
  for (std::size_t k = 0; k < edges.size();) {
    const double t = edges[k].t;
    const std::uint64_t where = edges[k].where;
    for (; k < edges.size() && edges[k].t == t; ++k) on[edges[k].channel] += edges[k].on ? 1 : -1;
    DriveStep step{t, 0.0, 0.0, 0.0, where};
    for (std::size_t ch = 0; ch < on.size(); ++ch)
      if (on[ch] > 0) {
        step.x += layout.channels[ch].x;
        step.y += layout.channels[ch].y;
        step.turn += layout.channels[ch].turn;
      }
    const DriveStep previous = steps.empty() ? DriveStep{} : steps.back();
    if (step.x != previous.x || step.y != previous.y || step.turn != previous.turn)
      steps.push_back(step);
  }
  return steps;
}

// The samples of `whole` in [begin, end) as a run of their own.
Run slice(const Run& whole, std::string name, double begin, double end) {
  Run run{std::move(name), whole.source, whole.where, {}, {}, {}};
  for (const auto& s : whole.inertial)
    if (s.t >= begin && s.t < end) run.inertial.push_back(s);
  for (const auto& f : whole.navigation)
    if (f.t >= begin && f.t < end) run.navigation.push_back(f);
  for (const auto& d : whole.drive) {
    if (d.t < begin) {
      run.drive.assign(1, d);
      run.drive.back().t = begin;
    } else if (d.t < end) {
      run.drive.push_back(d);
    }
  }
  while (!run.drive.empty() && run.drive.front().x == 0.0 && run.drive.front().y == 0.0 &&
         run.drive.front().turn == 0.0)
    run.drive.erase(run.drive.begin());
  return run;
}

// Without the ACE command's markers: one run per firing, a firing that starts before the base
// has stopped from the one before joining its run, the boundaries midway through the still
// time between runs.
std::vector<std::pair<double, std::string>> split_by_firing(const Run& whole, double begin,
                                                            double end,
                                                            const SegmentOptions& options) {
  struct Burst {
    double on, off;
  };
  std::vector<Burst> bursts;
  for (const auto& d : whole.drive) {
    const bool on = d.x != 0.0 || d.y != 0.0 || d.turn != 0.0;
    if (on && (bursts.empty() || std::isfinite(bursts.back().off))) {
      bursts.push_back({d.t, std::numeric_limits<double>::infinity()});
    } else if (!on && !bursts.empty() && !std::isfinite(bursts.back().off)) {
      bursts.back().off = d.t;
    }
  }
  if (bursts.empty()) return {};
  if (!std::isfinite(bursts.back().off)) bursts.back().off = end;
  const double noise_position =
      navigation_noise(whole, RunKind::translation_x, begin, bursts.front().on);
  const double noise_heading = navigation_noise(whole, RunKind::rotation, begin, bursts.front().on);
  if (!std::isfinite(noise_position) || !std::isfinite(noise_heading))
    throw InputError(fmt::format("log {}: fewer than 3 navigation fixes before the first firing at "
                                 "t = {:.4f} s: cannot tell when the base stops",
                                 whole.source, bursts.front().on));
  std::vector<double> starts{begin};
  double stopped = begin;
  for (std::size_t k = 0; k < bursts.size(); ++k) {
    const auto& b = bursts[k];
    if (k > 0 && std::isfinite(stopped)) starts.push_back((stopped + b.on) / 2.0);
    const double until = k + 1 < bursts.size() ? bursts[k + 1].on : end;
    // At rest both in position and in heading: a burst may be anything.
    const double moved =
        stop_time(whole, RunKind::translation_x, b.off, until, noise_position, options);
    const double turned =
        stop_time(whole, RunKind::rotation, b.off, until, noise_heading, options);
    stopped = std::max(moved, turned);
  }
  std::vector<std::pair<double, std::string>> windows;
  for (std::size_t k = 0; k < starts.size(); ++k)
    windows.push_back({starts[k], fmt::format("{}#{}", whole.name, k + 1)});
  return windows;
}

}  // namespace

LogLayout LogLayout::from_vehicle(const onboard::VehicleConfig& vehicle) {
  onboard::validate(vehicle, "vehicle config");
  LogLayout layout;
  layout.navcal = vehicle.navcal;
  layout.navoff = vehicle.navoff;
  // Groups of NTHR: side 1 forward, side 2 forward, side 1 reverse, side 2 reverse; side 1 pushing
  // forward turns the base counter-clockwise (config/vehicle.toml, the firing tables).
  constexpr double push[4] = {1.0, 1.0, -1.0, -1.0};
  constexpr double turn[4] = {1.0, -1.0, -1.0, 1.0};
  const auto fill = [&](const auto& table, int per_side, double tick, bool x_pair) {
    for (int entry = 0; entry < 4 * per_side; ++entry) {
      const int group = entry / per_side;
      const auto channel = table[static_cast<std::size_t>(entry)];
      auto& c = layout.channels[static_cast<std::size_t>(channel - 1)];
      c.x = x_pair ? push[group] : 0.0;
      c.y = x_pair ? 0.0 : push[group];
      c.turn = turn[group] * (x_pair ? 1.0 : vehicle.ly / vehicle.lx);
      c.tick = tick;
    }
  };
  fill(vehicle.frtblx, vehicle.nthrx, vehicle.major_cycle / vehicle.sclx, true);
  fill(vehicle.frtbly, vehicle.nthry, vehicle.major_cycle / vehicle.scly, false);
  return layout;
}

LogRuns read_log(const std::filesystem::path& path, const LogLayout& layout,
                 const SegmentOptions& options) {
  const std::string file = path.string();
  LogRuns out;
  Run whole{path.filename().string(), file, "sample", {}, {}, {}};
  const Source* source = nullptr;  // chosen by the first sample of its streams
  std::vector<Counters> counter_rows;
  // A run's index from t on, 0: none. From ace.run, and from the ACE spans of onboard.command.
  std::vector<std::pair<double, long long>> markers, commanded;
  bool have_commands = false;
  {
    log::Reader reader(file);
    std::map<log::StreamId, std::vector<std::size_t>> columns;
    std::map<log::StreamId, std::uint64_t> counted;
    std::optional<log::StreamId> inertial, navigation, counters, marker, command;
    std::string chosen_by;
    long long ace_spans = 0;
    double last_command = -std::numeric_limits<double>::infinity();
    bool span_opened = false;  // an ACE span's first command came, its run starts with the next
    std::uint64_t lost_fixes = 0;
    while (auto sample = reader.next()) {
      const auto id = sample->stream;
      const auto& spec = reader.streams().at(id);
      if (!columns.contains(id)) {
        columns[id] = {};
        for (const auto& s : sources) {
          if (spec.name != s.inertial && spec.name != s.navigation && spec.name != s.counters)
            continue;
          if (source != nullptr && source != &s)
            throw InputError(fmt::format("log {}: holds both {} streams ({}) and {} ({}); "
                                         "expected the one or the other",
                                         file, source->whose, chosen_by, s.whose, spec.name));
          if (source == nullptr) chosen_by = spec.name;
          source = &s;
          if (spec.name == s.inertial) {
            columns[id] = columns_of(file, spec, {"gyro", "accel_x", "accel_y"});
            inertial = id;
          } else if (spec.name == s.navigation) {
            columns[id] = columns_of(file, spec, {"x", "y", "heading"});
            navigation = id;
          } else {
            std::vector<std::string> names;
            for (int ch = 1; ch <= onboard::jet_channel_count; ++ch)
              names.push_back(fmt::format("ch{}", ch));
            columns[id] = columns_of(file, spec, names);
            counters = id;
          }
        }
        if (spec.name == marker_stream) {
          columns[id] = columns_of(file, spec, {"index"});
          marker = id;
        } else if (spec.name == command_stream) {
          columns[id] = columns_of(file, spec, {"mode"});
          command = id;
        }
      }
      const auto& at = columns[id];
      const double t = static_cast<double>(sample->t_ns) * 1e-9;
      const std::uint64_t where = ++counted[id];
      const auto& v = sample->values;
      if (id == inertial) {
        whole.inertial.push_back({t, {v[at[0]], v[at[1]], v[at[2]]}, where});
      } else if (id == navigation) {
        if (v[at[0]] == drivers::no_fix) {
          ++lost_fixes;
          continue;
        }
        whole.navigation.push_back({t, v[at[0]] * layout.navcal[0] + layout.navoff[0],
                                    v[at[1]] * layout.navcal[1] + layout.navoff[1],
                                    v[at[2]] * layout.navcal[2] + layout.navoff[2], where});
      } else if (id == marker) {
        if (!markers.empty() && t < markers.back().first)
          throw InputError(fmt::format("log {}: {} sample {} (t = {:.6f} s): out of order", file,
                                       marker_stream, where, t));
        markers.push_back({t, std::llround(v[at[0]])});
      } else if (id == command) {
        for (std::size_t c = 0; c < v.size(); ++c)
          if (!std::isfinite(v[c]))
            throw InputError(fmt::format("log {}: {} sample {} (t = {:.4f} s): {} is {}; expected "
                                         "a number",
                                         file, command_stream, where, t, spec.columns[c].name,
                                         v[c]));
        const double mode = v[at[0]];
        if (!(mode >= static_cast<double>(CommandMode::rate) &&
              mode <= static_cast<double>(CommandMode::ace) && mode == std::floor(mode)))
          throw InputError(fmt::format("log {}: {} sample {} (t = {:.4f} s): mode is {:g}; "
                                       "expected 0 (rate), 1 (position) or 2 (ACE firing)",
                                       file, command_stream, where, t, mode));
        if (t < last_command)
          throw InputError(fmt::format("log {}: {} sample {} (t = {:.6f} s): out of order, after "
                                       "t = {:.6f} s",
                                       file, command_stream, where, t, last_command));
        last_command = t;
        have_commands = true;
        // `flatfloor ace` flies each run as ACE commands (still, firing, coast and rest) after
        // the executive's own position commands that turn the base to the run's heading. The
        // run starts with the span's second command: its first cycle turns off what the control
        // law's last load still fires (docs/onboard.md, "ACE firings").
        const bool ace = mode == static_cast<double>(CommandMode::ace);
        const bool in_run = !commanded.empty() && commanded.back().second > 0;
        if (ace && !in_run) {
          if (span_opened) commanded.push_back({t, ++ace_spans});
          span_opened = !span_opened;
        } else if (!ace) {
          if (in_run) commanded.push_back({t, 0});
          span_opened = false;
        }
      } else if (id == counters) {
        Counters row{t, {}, where};
        for (std::size_t ch = 0; ch < at.size(); ++ch) row.counts[ch] = v[at[ch]];
        if (!counter_rows.empty() && t < counter_rows.back().t)
          throw InputError(fmt::format("log {}: {} sample {} (t = {:.6f} s): out of order, after "
                                       "t = {:.6f} s",
                                       file, source->counters, where, t, counter_rows.back().t));
        counter_rows.push_back(row);
      }
    }
    if (lost_fixes > 0)
      out.warnings.push_back(fmt::format("log {}: {} navigation samples say the fix was lost; they "
                                         "are skipped",
                                         file, lost_fixes));
    if (!reader.stop_reason().empty())
      out.warnings.push_back(fmt::format("log {}: {}; the samples before it are used", file,
                                         reader.stop_reason()));
    std::string streams;
    for (const auto& s : reader.streams()) streams += (streams.empty() ? "" : ", ") + s.name;
    const auto listed = [](const Source& s) {
      return fmt::format("{} streams ({}, {}, {})", s.whose, s.inertial, s.navigation, s.counters);
    };
    const Source& expected = source != nullptr ? *source : sources.front();
    for (const auto& [name, id] : {std::pair{expected.inertial, inertial},
                                   std::pair{expected.navigation, navigation},
                                   std::pair{expected.counters, counters}})
      if (!id)
        throw InputError(fmt::format("log {}: no samples of stream {} (streams: {}); expected "
                                     "{} or {}, all three from one of them",
                                     file, name, streams.empty() ? "none" : streams,
                                     listed(sources[0]), listed(sources[1])));
  }
  whole.drive = drive_from_counters(file, *source, counter_rows, layout);

  const double begin = std::min(whole.inertial.front().t, whole.navigation.front().t);
  const double end = whole.inertial.back().t + 1.0;
  std::vector<std::pair<double, std::string>> windows;  // each run's start and name
  const auto mark = [&](const std::vector<std::pair<double, long long>>& from) {
    for (const auto& [t, index] : from)
      windows.push_back({t, index > 0 ? fmt::format("{}#{}", whole.name, index) : std::string()});
  };
  if (!markers.empty()) {
    mark(markers);
  } else if (have_commands) {
    mark(commanded);
    if (commanded.empty())
      out.warnings.push_back(fmt::format("log {}: {} holds no ACE firing command (mode 2): "
                                         "nothing to calibrate from",
                                         file, command_stream));
  } else {
    windows = split_by_firing(whole, begin, end, options);
    if (windows.empty())
      out.warnings.push_back(
          fmt::format("log {}: no thruster fires: nothing to calibrate from", file));
  }
  for (std::size_t k = 0; k < windows.size(); ++k) {
    if (windows[k].second.empty()) continue;
    const double until = k + 1 < windows.size() ? windows[k + 1].first : end;
    Run run = slice(whole, windows[k].second, windows[k].first, until);
    try {
      classify(run);
    } catch (const InputError& e) {
      // A log also holds the executive's own manoeuvres between ACE runs.
      out.warnings.push_back(fmt::format("{}; left out as no ACE run", e.what()));
      continue;
    }
    out.runs.push_back(std::move(run));
  }
  return out;
}

}  // namespace flatfloor::calib
