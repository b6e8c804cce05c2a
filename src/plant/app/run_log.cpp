#include "run_log.hpp"

#include <algorithm>

namespace flatfloor::plant {

namespace {

log::StreamSpec counters_spec() {
  log::StreamSpec s{"plant.counters", {{"loaded", "count"}, {"on", "count"}}, false};
  for (int k = 1; k <= channel_count; ++k) s.columns.push_back({"ch" + std::to_string(k), "count"});
  return s;
}

}  // namespace

RunLog::RunLog(const std::string& path, log::WriterOptions options) {
  if (path.empty()) return;
  writer_ = std::make_unique<log::Writer>(path, "flatfloor-plant", options);
  auto& w = *writer_;
  state_ = w.declare({"plant.state",
                      {{"x", "m"}, {"y", "m"}, {"yaw", "rad"}, {"vx", "m/s"}, {"vy", "m/s"},
                       {"yaw_rate", "rad/s"}, {"z", "m"}, {"pitch", "rad"}, {"roll", "rad"},
                       {"mass", "kg"}, {"propellant", "kg"}},
                      false});
  counters_ = w.declare(counters_spec());
  dacs_ = w.declare({"plant.dacs", {{"z", "count"}, {"pitch", "count"}, {"roll", "count"}}, false});
  inertial_ = w.declare({"plant.inertial",
                         {{"gyro", "count"}, {"accel_x", "count"}, {"accel_y", "count"},
                          {"gyro_true", "rad/s"}, {"accel_x_true", "m/s^2"},
                          {"accel_y_true", "m/s^2"}, {"firing", ""}},
                         false});
  navigation_ = w.declare({"plant.navigation",
                           {{"x", "count"}, {"y", "count"}, {"heading", "count"}, {"x_true", "m"},
                            {"y_true", "m"}, {"heading_true", "rad"}},
                           false});
  can_ = w.declare({"can", {{"id", ""}, {"dlc", ""}, {"flags", ""}}, true});
  events_ = w.declare({"plant.events", {{"code", ""}, {"value", ""}}, false});
}

void RunLog::state(std::int64_t t, const Dynamics& plant,
                   const std::array<double, motor_count>& motors) {
  if (!writer_) return;
  const auto& s = plant.state();
  // Without a propellant model the tank never empties: the column says 0 rather than infinity.
  const double left = plant.config().propellant ? plant.propellant_left() : 0.0;
  const std::array<double, 11> v = {s.position.x(), s.position.y(), s.yaw,        s.velocity.x(),
                                    s.velocity.y(), s.yaw_rate,     motors[0],    motors[1],
                                    motors[2],      plant.mass(),   left};
  writer_->write(state_, t, v);
}

void RunLog::counters(std::int64_t t, std::uint64_t loaded, const CounterLoads& counts) {
  if (!writer_) return;
  std::array<double, 2 + channel_count> v{};
  v[0] = static_cast<double>(loaded);
  v[1] = static_cast<double>(std::count_if(counts.begin(), counts.end(), [](auto c) { return c > 0; }));
  std::copy(counts.begin(), counts.end(), v.begin() + 2);
  writer_->write(counters_, t, v);
}

void RunLog::dacs(std::int64_t t, const DacLoads& counts) {
  if (!writer_) return;
  const std::array<double, 3> v = {double(counts[0]), double(counts[1]), double(counts[2])};
  writer_->write(dacs_, t, v);
}

void RunLog::inertial(std::int64_t t, const InertialReading& r, bool firing) {
  if (!writer_) return;
  const std::array<double, 7> v = {double(r.raw[0]), double(r.raw[1]), double(r.raw[2]), r.truth[0],
                                   r.truth[1],       r.truth[2],       firing ? 1.0 : 0.0};
  writer_->write(inertial_, t, v);
}

void RunLog::navigation(std::int64_t t, const NavigationReading& r) {
  if (!writer_) return;
  const std::array<double, 6> v = {double(r.raw[0]), double(r.raw[1]), double(r.raw[2]),
                                   r.truth[0],       r.truth[1],       r.truth[2]};
  writer_->write(navigation_, t, v);
}

RunLog::~RunLog() {
  try {
    write_instant();
  } catch (const std::exception&) {
    // The writer's own destructor reports what it cannot write; flush() has said it before.
  }
}

void RunLog::frame(std::int64_t t, const can::Frame& f) {
  if (!writer_) return;
  if (!instant_.empty() && t != instant_ns_) write_instant();
  instant_ns_ = t;
  instant_.push_back(f);
}

void RunLog::write_instant() {
  if (!writer_) return;
  // Stable: a sender's frames of one id keep their order.
  std::stable_sort(instant_.begin(), instant_.end(), [](const can::Frame& a, const can::Frame& b) {
    return can::raw_id(a) < can::raw_id(b);
  });
  for (const auto& f : instant_) {
    const double flags = (f.extended ? 1.0 : 0.0) + (f.remote ? 2.0 : 0.0) + (f.error ? 4.0 : 0.0);
    const std::array<double, 3> v = {double(f.id), double(f.dlc), flags};
    writer_->write(can_, instant_ns_, v,
                   std::span<const std::uint8_t>(f.data.data(), std::min<std::size_t>(f.dlc, can::max_dlc)));
  }
  instant_.clear();
}

void RunLog::event(std::int64_t t, EventCode code, double value) {
  if (!writer_) return;
  const std::array<double, 2> v = {double(static_cast<int>(code)), value};
  writer_->write(events_, t, v);
}

void RunLog::flush() {
  write_instant();
  if (writer_) writer_->flush();
}

}  // namespace flatfloor::plant
