#include "flatfloor/sim/ace.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

#include "flatfloor/log/log.hpp"

namespace flatfloor::sim {
namespace {

// s: how long the firing command repeats after its firing's end.
constexpr double firing_hold = 1.0;

// The streams the calibration reads from a plant log (docs/calibration.md).
const char* const copied_streams[] = {"plant.inertial", "plant.navigation", "plant.counters"};

std::string row(double t, double yaw, double x, double y, int mode) {
  return fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},0,0,0,{}\n", t, yaw, x, y, mode);
}

}  // namespace

AceSchedule ace_schedule(const calib::AcePlan& plan, const onboard::VehicleConfig& vehicle,
                         double reposition) {
  if (plan.runs.empty()) throw std::invalid_argument("the ACE plan has no runs");
  if (!(reposition > 0.0) || !std::isfinite(reposition))
    throw std::invalid_argument("the repositioning time must be a positive number of seconds");
  AceSchedule s;
  s.commands_csv = "t,yaw,x,y,z,pitch,roll,mode\n";
  double t = 0.0;
  for (std::size_t k = 0; k < plan.runs.size(); ++k) {
    const auto& run = plan.runs[k];
    const bool rotation = run.type == calib::RunKind::rotation;
    const bool along_y = run.type == calib::RunKind::translation_y;
    const int per_side = along_y ? vehicle.nthry : vehicle.nthrx;
    if (run.thrusters != per_side)
      throw std::invalid_argument(fmt::format(
          "run {}: {} thruster(s) per side, but the executive's ACE firing fires all {} of a "
          "side (vehicle NTHR{}); set thrusters = {}",
          k + 1, run.thrusters, per_side, along_y ? 'Y' : 'X', per_side));
    const double counts = run.firing_time * (along_y ? vehicle.scly : vehicle.sclx) / vehicle.major_cycle;
    if (std::round(counts) > 32767.0)
      throw std::invalid_argument(fmt::format(
          "run {}: a {} s firing is {} down-counter counts; one load holds at most 32767", k + 1,
          run.firing_time, std::round(counts)));
    const double firing = run.direction * run.firing_time;
    s.markers.push_back({t, 0});
    s.commands_csv += row(t, run.heading, 0.0, 0.0, 1);  // the executive turns the base
    t += reposition;
    s.markers.push_back({t, static_cast<int>(k + 1)});
    s.commands_csv += row(t, 0.0, 0.0, 0.0, 2);  // still: ACE mode, nothing fires
    t += run.still_before;
    s.commands_csv += row(t, rotation ? firing : 0.0, run.type == calib::RunKind::translation_x ? firing : 0.0,
                          along_y ? firing : 0.0, 2);
    // The executive fires a command once however long it repeats: held past the firing, a
    // command lost on the link or a late cycle delays the firing by a cycle instead of dropping it.
    const double held = std::min(firing_hold, run.coast_limit / 2.0);
    s.commands_csv += row(t + run.firing_time + held, 0.0, 0.0, 0.0, 2);  // the coast
    t += run.firing_time + run.coast_limit + run.still_after;
  }
  s.duration = t;
  return s;
}

std::string write_ace_log(const std::filesystem::path& plant_log, const AceSchedule& schedule,
                          const std::filesystem::path& out) {
  log::Reader reader(plant_log.string());
  log::Writer writer(out.string(), "flatfloor ace");
  const auto marker = writer.declare({"ace.run", {{"index", ""}}, false});
  std::map<log::StreamId, log::StreamId> copied;  // plant log's id -> the ACE log's
  std::size_t next_marker = 0;
  log::Sample sample;
  while (reader.next(sample)) {
    // The markers go in time order among the samples.
    while (next_marker < schedule.markers.size() &&
           std::llround(schedule.markers[next_marker].t * 1e9) <= sample.t_ns) {
      const auto& m = schedule.markers[next_marker++];
      writer.write(marker, std::llround(m.t * 1e9), std::vector<double>{static_cast<double>(m.run)});
    }
    auto it = copied.find(sample.stream);
    if (it == copied.end()) {
      const auto& spec = reader.streams()[sample.stream];
      bool wanted = false;
      for (const char* name : copied_streams) wanted = wanted || spec.name == name;
      if (!wanted) continue;
      it = copied.emplace(sample.stream, writer.declare(spec)).first;
    }
    writer.write(it->second, sample.t_ns, sample.values, sample.bytes);
  }
  writer.flush();
  return reader.stop_reason();
}

}  // namespace flatfloor::sim
