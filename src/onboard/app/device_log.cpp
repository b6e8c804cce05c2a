#include "flatfloor/onboard/device_log.hpp"

#include <array>
#include <string>
#include <vector>

namespace flatfloor::onboard {
namespace {

log::StreamSpec counts_stream(const char* name, const std::vector<std::string>& columns) {
  log::StreamSpec spec{name, {}, false};
  for (const auto& c : columns) spec.columns.push_back({c, "count"});
  return spec;
}

std::vector<std::string> channel_columns() {
  std::vector<std::string> columns;
  for (int k = 1; k <= jet_channel_count; ++k) columns.push_back("ch" + std::to_string(k));
  return columns;
}

template <class Array>
std::array<double, std::tuple_size_v<Array>> as_doubles(const Array& a) {
  std::array<double, std::tuple_size_v<Array>> out{};
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = static_cast<double>(a[k]);
  return out;
}

}  // namespace

DeviceLog::DeviceLog(log::Writer& writer, Devices& devices, CycleStart* next, CycleClock& clock,
                     std::chrono::nanoseconds period)
    : writer_(writer),
      inner_(devices),
      next_(next),
      clock_(clock),
      period_(period),
      command_id_(writer.declare({"onboard.command",
                                  {{"mode", ""}, {"yaw", ""}, {"x", ""}, {"y", ""}, {"z", ""},
                                   {"pitch", ""}, {"roll", ""}},
                                  false})),
      inertial_id_(writer.declare(counts_stream("onboard.inertial", {"gyro", "accel_x", "accel_y"}))),
      navigation_id_(writer.declare(counts_stream("onboard.navigation", {"x", "y", "heading"}))),
      resolvers_id_(writer.declare(counts_stream("onboard.resolvers", {"z", "pitch", "roll"}))),
      counters_id_(writer.declare(counts_stream("onboard.counters", channel_columns()))),
      dacs_id_(writer.declare(counts_stream("onboard.dacs", {"z", "pitch", "roll"}))) {}

void DeviceLog::begin_cycle() {
  const std::int64_t t = now();
  previous_start_ns_ = cycle_started_ ? cycle_start_ns_ : t - period_.count();
  cycle_start_ns_ = t;
  cycle_started_ = true;
  writer_.flush();
  if (next_ != nullptr) next_->begin_cycle();
}

// The nodes answer the cycle's SYNC with what they had then, however long the answers take to
// arrive; before the first cycle, when they are read.
std::int64_t DeviceLog::reading_time() { return cycle_started_ ? cycle_start_ns_ : now(); }

void DeviceLog::record(const Command& c) {
  // The units depend on the mode (rad and m, per s in rate mode, s of firing in ACE mode).
  writer_.write(command_id_, now(),
                std::array<double, 7>{static_cast<double>(c.mode), c.yaw, c.x, c.y, c.z, c.pitch,
                                      c.roll});
}

void DeviceLog::log_counts(const JetBuffer& counts) {
  writer_.write(counters_id_, now(), as_doubles(counts));
}

// The outputs reach the device before they are logged: a log that cannot be written (a full disk)
// throws, and must not keep a command, least of all GOHOME's, from the actuators.
DeviceStatus DeviceLog::Counters::load(const JetBuffer& counts) {
  const auto status = log_.inner_.counters.load(counts);
  log_.log_counts(counts);
  return status;
}

DeviceStatus DeviceLog::Counters::all_off() {
  const auto status = log_.inner_.counters.all_off();
  log_.log_counts(JetBuffer{});
  return status;
}

DeviceStatus DeviceLog::Counters::read_back(JetBuffer& remaining) {
  return log_.inner_.counters.read_back(remaining);
}

DeviceStatus DeviceLog::Dacs::set(const DacCounts& counts) {
  const auto status = log_.inner_.dacs.set(counts);
  log_.writer_.write(log_.dacs_id_, log_.now(), as_doubles(counts));
  return status;
}

DeviceStatus DeviceLog::Dacs::read_back(DacCounts& counts) { return log_.inner_.dacs.read_back(counts); }

DeviceStatus DeviceLog::Resolvers::read(ResolverCounts& counts) {
  const auto status = log_.inner_.resolvers.read(counts);
  if (status == DeviceStatus::ok)
    log_.writer_.write(log_.resolvers_id_, log_.reading_time(), as_doubles(counts));
  return status;
}

DeviceStatus DeviceLog::Inertial::read(InertialSamples& samples) {
  const auto status = log_.inner_.inertial.read(samples);
  if (status != DeviceStatus::ok || samples.count == 0) return status;
  // The samples were taken between the last SYNC and this one, evenly spaced, the last at this
  // SYNC: between the two cycle starts (one period before the first), so that the times
  // increase however late a cycle woke.
  const auto n = static_cast<std::int64_t>(samples.count);
  const std::int64_t t = log_.reading_time();
  const std::int64_t span = log_.cycle_started_ ? t - log_.previous_start_ns_ : log_.period_.count();
  for (std::int64_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const std::array<double, 3> v{samples.channel[0][i], samples.channel[1][i], samples.channel[2][i]};
    log_.writer_.write(log_.inertial_id_, t - (n - 1 - k) * span / n, v);
  }
  return status;
}

DeviceStatus DeviceLog::Navigation::read(NavigationFix& fix) {
  const auto status = log_.inner_.navigation.read(fix);
  if (status == DeviceStatus::ok)
    log_.writer_.write(log_.navigation_id_, log_.reading_time(),
                       std::array<double, 3>{fix.x, fix.y, fix.heading});
  return status;
}

}  // namespace flatfloor::onboard
