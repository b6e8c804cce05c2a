#include "plant_run.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "flatfloor/drivers/protocol.hpp"

namespace flatfloor::plant {

namespace {

namespace function = drivers::function;

// What only the host sends: SYNC and the commands (RPDO1, RPDO2) to any node.
bool from_host(const can::Frame& f) {
  if (f.error || f.extended || f.remote) return false;
  const auto code = f.id & function::mask;
  return f.id == function::sync || code == function::rpdo1 || code == function::rpdo2;
}

std::int64_t ticks_per_cycle(std::chrono::nanoseconds period, std::int64_t tick_ns) {
  if (tick_ns <= 0 || period.count() <= 0 || period.count() % tick_ns != 0)
    throw std::invalid_argument("the period (" + std::to_string(period.count()) +
                                " ns) must be a positive whole number of counter ticks (" +
                                std::to_string(tick_ns) + " ns)");
  return period.count() / tick_ns;
}

EventCode event_of(FaultKind kind) {
  switch (kind) {
    case FaultKind::dac_dies: return EventCode::dac_dies;
    case FaultKind::nav_lost: return EventCode::nav_lost;
    case FaultKind::counters_dead: return EventCode::counters_dead;
    case FaultKind::jet_off: return EventCode::jet_off;
  }
  return EventCode::dac_dies;
}

}  // namespace

PlantRun::PlantRun(const PlantSettings& settings, const std::string& bus,
                   std::chrono::nanoseconds period, std::vector<FaultSpec> faults,
                   const std::string& log, log::WriterOptions log_options, std::int64_t log_base_ns)
    : settings_(settings),
      dynamics_(settings.body, settings.initial),
      sensors_(settings.sensors),
      nodes_(bus, settings, period),
      log_(log, log_options),
      log_base_ns_(log_base_ns),
      tick_ns_(std::llround(settings.body.counter_tick * 1e9)),
      ticks_per_cycle_(ticks_per_cycle(period, tick_ns_)),
      samples_(settings.inertial_samples),
      faults_(std::move(faults)),
      applied_(faults_.size(), false),
      sensing_(dynamics_) {
  if (samples_ > ticks_per_cycle_)
    throw std::invalid_argument("the period has fewer counter ticks than inertial samples");
  if (std::abs(settings.body.counter_tick * 1e9 - static_cast<double>(tick_ns_)) > 1e-3)
    throw std::invalid_argument("the counter tick must be a whole number of nanoseconds");
  motors_ = dynamics_.motors().position;
  // The first SYNC finds the base as it starts.
  const auto& s = dynamics_.state();
  const auto fix = sensors_.sample_navigation(s.position, s.yaw);
  nodes_.navigation().set_fix(fix.raw[0], fix.raw[1], fix.raw[2]);
  log_.state(log_base_ns_, dynamics_, motors_);
  log_.navigation(log_base_ns_, fix);
  serve(0);
}

void PlantRun::serve(std::int64_t t_ns) {
  serving_ns_ = t_ns;
  nodes_.serve([&](const can::Frame& f) {
    ++frames_;
    if (from_host(f)) ++host_frames_;
    log_.frame(log_base_ns_ + t_ns, f);
  });
}

void PlantRun::set_synchronous() {
  // Each node that has this SYNC to answer asks first; the first closes the cycle, the others
  // find it closed.
  nodes_.before_sync([this] { on_sync(serving_ns_); });
}

void PlantRun::apply_faults() {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (applied_[i] || now_ns_ < std::llround(faults_[i].time * 1e9)) continue;
    applied_[i] = true;
    switch (faults_[i].kind) {
      case FaultKind::dac_dies:
        dacs_dead_ = true;
        nodes_.dacs().set_alive(false);
        break;
      case FaultKind::counters_dead:
        counters_dead_ = true;
        nodes_.counters().set_alive(false);
        break;
      case FaultKind::nav_lost:
        nav_lost_ = true;
        nodes_.navigation().lose_fix();
        break;
      case FaultKind::jet_off:
        jets_off_ |= std::uint64_t{1} << (faults_[i].channel - 1);
        break;
    }
    log_.event(log_base_ns_ + now_ns_, event_of(faults_[i].kind),
               faults_[i].kind == FaultKind::jet_off ? faults_[i].channel : faults_[i].time);
  }
}

void PlantRun::log_actuators(bool cycle_start) {
  const auto loads = nodes_.counters().loads();
  if (cycle_start || loads != loads_logged_) {
    log_.counters(log_base_ns_ + now_ns_, loads - loads_logged_, nodes_.counters().remaining());
    loads_logged_ = loads;
  }
  const auto& dacs = nodes_.dacs().output();
  if (!dacs_logged_ || *dacs_logged_ != dacs) {
    log_.dacs(log_base_ns_ + now_ns_, dacs);
    dacs_logged_ = dacs;
  }
}

void PlantRun::note_saturation(const std::array<bool, 3>& saturated, std::size_t first) {
  for (std::size_t k = 0; k < 3; ++k) {
    if (saturated[k] && !saturated_[first + k])
      log_.event(log_base_ns_ + now_ns_, EventCode::saturation, static_cast<double>(first + k));
    saturated_[first + k] = saturated[k];
  }
}

// Part of the open span: the thrusters fire what the counter node holds and count down with it
// (a dead board's drivers are de-energised).
void PlantRun::integrate_ticks(std::int64_t ticks, bool cycle_start) {
  apply_faults();
  log_actuators(cycle_start);
  auto loads = counters_dead_ ? CounterLoads{} : nodes_.counters().remaining();
  for (std::size_t k = 0; k < loads.size(); ++k)
    if ((jets_off_ >> k) & 1U) loads[k] = 0;  // a stuck valve: the node counts, nothing fires
  dynamics_.follow(loads);
  dynamics_.set_dacs(dacs_dead_ ? DacLoads{} : nodes_.dacs().output());
  const auto before = dynamics_.motors().position;
  dynamics_.advance_ticks(ticks);
  const auto& after = dynamics_.motors().position;
  for (std::size_t m = 0; m < motor_count; ++m)
    motors_[m] += settings_.body.motors[m].continuous
                      ? std::remainder(after[m] - before[m], 2.0 * std::numbers::pi)
                      : after[m] - before[m];
  now_ns_ += ticks * tick_ns_;
  open_ticks_ += ticks;
  nodes_.advance(std::chrono::nanoseconds(ticks * tick_ns_));
}

void PlantRun::close_span() {
  const auto sensed = sensing_.read(dynamics_, open_ticks_);
  const auto reading =
      sensors_.sample_inertial(sensed.yaw_rate, sensed.body_acceleration, sensed.firing, sensed.seconds);
  nodes_.inertial().add_sample(reading.raw);
  log_.inertial(log_base_ns_ + now_ns_, reading, sensed.firing);
  note_saturation(reading.saturated, 0);
  if (dynamics_.tank_empty_at() && !tank_reported_) {
    tank_reported_ = true;
    log_.event(log_base_ns_ + now_ns_, EventCode::tank_empty, dynamics_.propellant_used());
  }
  if (dynamics_.collision() && !collision_reported_) {
    collision_reported_ = true;
    log_.event(log_base_ns_ + std::llround(dynamics_.collision()->time * 1e9), EventCode::collision,
               static_cast<double>(static_cast<int>(dynamics_.collision()->edge)));
  }
  sensing_ = SpanSensing(dynamics_);
  open_ticks_ = 0;
  ++span_;
}

// What the next SYNC reads: the resolvers and the navigation fix of the base as it is now.
void PlantRun::close_cycle() {
  span_ = 0;
  ++cycles_;
  cycle_start_ns_ = now_ns_;
  std::array<std::int64_t, motor_count> counts{};
  for (std::size_t m = 0; m < motor_count; ++m)
    counts[m] = std::llround((motors_[m] - settings_.resolvers.offset[m]) / settings_.resolvers.scale[m]);
  nodes_.resolvers().set_position(counts);
  const auto& s = dynamics_.state();
  auto fix = sensors_.sample_navigation(s.position, s.yaw);
  note_saturation(fix.saturated, 3);
  if (nav_lost_) {
    nodes_.navigation().lose_fix();
    fix.raw[0] = drivers::no_fix;
  } else {
    nodes_.navigation().set_fix(fix.raw[0], fix.raw[1], fix.raw[2]);
  }
  log_.navigation(log_base_ns_ + now_ns_, fix);
  log_.state(log_base_ns_ + now_ns_, dynamics_, motors_);
}

bool PlantRun::step_span() {
  integrate_ticks(span_ticks(ticks_per_cycle_, samples_, span_), span_ == 0);
  close_span();
  if (span_ < samples_) return false;
  close_cycle();
  serve(now_ns_);
  log_.flush();
  return true;
}

std::int64_t PlantRun::span_close_ns() const {
  // Spans 0..span_ end where span_ + 1 of n near-equal spans do (span_ticks telescopes).
  std::int64_t ticks = (span_ + 1) * ticks_per_cycle_ / samples_;
  // Once SYNCs come, the last span waits for the next one, as long again at most (a late
  // wake-up of the executive; a sample stays near its length); without them (no executive yet,
  // one stalled, a SYNC lost) the cycles run on by themselves.
  if (span_ == samples_ - 1 && cycle_began_at_sync_)
    ticks += span_ticks(ticks_per_cycle_, samples_, span_);
  return cycle_start_ns_ + ticks * tick_ns_;
}

void PlantRun::advance_to(std::int64_t t_ns) {
  const std::int64_t target = t_ns / tick_ns_ * tick_ns_;
  while (now_ns_ < target) {
    const std::int64_t close = span_close_ns();
    const std::int64_t until = std::min(target, close);
    integrate_ticks((until - now_ns_) / tick_ns_, span_ == 0 && open_ticks_ == 0);
    if (now_ns_ < close) continue;
    close_span();
    if (span_ < samples_) continue;
    close_cycle();
    cycle_began_at_sync_ = false;
  }
}

void PlantRun::on_sync(std::int64_t t_ns) {
  advance_to(t_ns);
  if (open_ticks_ > 0) close_span();
  // A SYNC in the tick a cycle closed by time finds it closed.
  if (span_ == 0) return;
  close_cycle();
  cycle_began_at_sync_ = true;
}

void PlantRun::integrate_cycle() {
  while (!step_span()) {
  }
}

}  // namespace flatfloor::plant
