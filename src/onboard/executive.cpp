#include "flatfloor/onboard/executive.hpp"

#include <algorithm>
#include <cmath>

#include "flatfloor/onboard/decision.hpp"
#include "flatfloor/onboard/motors.hpp"
#include "flatfloor/onboard/thrusters.hpp"

namespace flatfloor::onboard {

namespace {

DeviceStatus worst(DeviceStatus a, DeviceStatus b) {
  if (a == DeviceStatus::failure || b == DeviceStatus::failure) return DeviceStatus::failure;
  if (a == DeviceStatus::not_ready || b == DeviceStatus::not_ready) return DeviceStatus::not_ready;
  return DeviceStatus::ok;
}

template <typename Range>
bool all_finite(const Range& values) {
  return std::all_of(std::begin(values), std::end(values),
                     [](double v) { return std::isfinite(v); });
}

bool finite(const Command& c) {
  return all_finite(std::array{c.yaw, c.x, c.y, c.z, c.pitch, c.roll});
}

bool finite(const VehicleState& s) { return all_finite(s.position) && all_finite(s.velocity); }

bool finite(const BodyImpulses& i) {
  return all_finite(std::array{i.x.f1, i.x.f2, i.y.f1, i.y.f2});
}

int loaded_channels(const JetBuffer& jets) {
  return static_cast<int>(std::count_if(jets.begin(), jets.end(), [](auto n) { return n != 0; }));
}

}  // namespace

Executive::Executive(const VehicleConfig& config)
    : config_((validate(config, "vehicle config"), config)), allocator_(config) {
  state_.position = config.postn;
}

void Executive::mark_jet_failed(int channel) {
  if (channel < 1 || channel > jet_channel_count) return;
  allocator_.set_failed(allocator_.failed() | std::uint64_t{1} << (channel - 1));
}

void Executive::go_home(Devices& devices) {
  devices.counters.all_off();
  devices.dacs.set(DacCounts{});
}

DeviceStatus Executive::read_devices(Devices& devices) {
  auto status = devices.navigation.read(readings_.navigation);
  if (config_.dof > 3) status = worst(status, devices.resolvers.read(readings_.resolvers));
  if (config_.inertial_node) {
    auto inertial = devices.inertial.read(readings_.inertial);
    const auto n = readings_.inertial.count;
    if (inertial == DeviceStatus::ok && (n == 0 || n > max_inertial_samples))
      inertial = DeviceStatus::not_ready;
    // Read for the record (flatfloor-onboard --log, the ACE runs' data) whatever the rate
    // source; only the inertial rates need it.
    if (config_.rate_source == RateSource::inertial || inertial == DeviceStatus::failure)
      status = worst(status, inertial);
  }
  return status;
}

// False if this cycle's command is unusable (NaN or inf): the executive then holds until a valid
// command arrives.
bool Executive::accept(const Command* command) {
  if (command == nullptr) {
    missed_commands_ = std::min(missed_commands_ + 1, config_.link_watchdog_cycles);
    return true;
  }
  if (!finite(*command)) {
    have_command_ = false;
    return false;
  }
  command_ = *command;
  have_command_ = true;
  missed_commands_ = 0;
  const bool known = command->mode == CommandMode::position ||
                     command->mode == CommandMode::rate || command->mode == CommandMode::ace;
  if (!known) ++totals_.unknown_modes;
  return true;
}

Telemetry Executive::major_cycle(const Command* command, Devices& devices) {
  ++totals_.cycles;
  Telemetry telemetry;
  if (aborted_) return finish(telemetry, Hold::hardware_failure, devices);
  const bool command_ok = accept(command);

  const auto status = read_devices(devices);
  if (status == DeviceStatus::failure) {
    aborted_ = true;
    return finish(telemetry, Hold::hardware_failure, devices);
  }
  ++cycles_since_reading_;
  if (status == DeviceStatus::not_ready) {
    if (!ace_under_way(command_ok)) return finish(telemetry, Hold::not_ready, devices);
    // An ACE firing is open loop and bounded by its one load: a reading missed leaves a gap in
    // the calibration's record, no reason to cut the firing (the watchdog and a failure still
    // do). Nothing new is loaded until the readings are back.
    ++totals_.not_ready;
    telemetry = finish(telemetry, Hold::none, devices);
    telemetry.flag = Flag::not_ready;
    return telemetry;
  }
  const auto updated = update_state(state_, seeded_, readings_,
                                    cycles_since_reading_ * config_.major_cycle, config_);
  if (!finite(updated)) return finish(telemetry, Hold::non_finite, devices);
  state_ = updated;
  seeded_ = true;
  cycles_since_reading_ = 0;

  if (!command_ok) return finish(telemetry, Hold::non_finite, devices);
  if (!have_command_) return finish(telemetry, Hold::no_command, devices);
  if (missed_commands_ >= config_.link_watchdog_cycles)
    return finish(telemetry, Hold::link_watchdog, devices);
  // control() fills telemetry, which finish() takes by value: the order of a call's arguments is
  // unspecified (gcc ran control first, clang copied telemetry first and lost the cycle's firings).
  const Hold hold = control(devices, telemetry);
  return finish(telemetry, hold, devices);
}

// An ACE cycle has run since control (ace_firing turned the control law's thrusters off and
// zeroed the DACs), and this cycle's command is ACE too.
bool Executive::ace_under_way(bool command_ok) const {
  return ace_has_loaded_ && command_ok && have_command_ && command_.mode == CommandMode::ace &&
         missed_commands_ < config_.link_watchdog_cycles;
}

// PMAJOR after UPDATE: thrusters first, then motors (ch. 4.3).
Hold Executive::control(Devices& devices, Telemetry& telemetry) {
  if (command_.mode == CommandMode::ace) return ace_firing(devices, telemetry);
  ace_has_loaded_ = false;  // the same firing after a controlled stretch is a new one
  const auto command = fix_command(command_, state_, config_);
  telemetry.limited = command.limited;
  const bool optimal = config_.allocation == ThrusterAllocation::optimal;
  if (optimal && !allocator_.controllable()) return Hold::jets_failed;
  if (thrusters_needed(state_, command, config_)) {
    JetBuffer jets{};
    if (optimal) {
      const auto demand = body_demand(state_, command, config_);
      if (!all_finite(demand)) return Hold::non_finite;
      jets = allocator_.allocate(demand).jets;
    } else {
      const auto impulses = thruster_impulses(state_, command, config_);
      if (!finite(impulses)) return Hold::non_finite;
      const auto tables = firing_tables(impulses, config_);
      jets = jet_buffer(tables.x, tables.y);
    }
    telemetry.thrusters_fired = loaded_channels(jets);
    if (telemetry.thrusters_fired > 0 && devices.counters.load(jets) == DeviceStatus::failure) {
      aborted_ = true;
      return Hold::hardware_failure;
    }
  }
  if (config_.dof > 3) {
    const auto counts = motor_counts(state_, command, config_);
    if (!counts) return Hold::non_finite;
    if (devices.dacs.set(*counts) == DeviceStatus::failure) {
      aborted_ = true;
      return Hold::hardware_failure;
    }
    telemetry.dac = *counts;
  }
  return Hold::none;
}

// ACE: no control law; a new firing is loaded once, then the counters run on while the same
// command repeats, and the motors stand still. Coming from control, the thrusters still firing
// the control law's last load go off: the ACE run's still period must be still. An ACE command
// the executive cannot fire (two axes at once, or longer than a down counter) is counted as an
// unknown mode and holds.
Hold Executive::ace_firing(Devices& devices, Telemetry& telemetry) {
  if (!ace_has_loaded_ && devices.counters.all_off() == DeviceStatus::failure) {
    aborted_ = true;
    return Hold::hardware_failure;
  }
  if (config_.dof > 3) {
    if (devices.dacs.set(DacCounts{}) == DeviceStatus::failure) {
      aborted_ = true;
      return Hold::hardware_failure;
    }
  }
  if (ace_has_loaded_ && command_ == ace_loaded_) return Hold::none;
  const auto jets = ace_jet_buffer(command_, config_);
  if (!jets) {
    ++totals_.unknown_modes;
    return Hold::no_command;
  }
  ace_loaded_ = command_;
  ace_has_loaded_ = true;
  telemetry.thrusters_fired = loaded_channels(*jets);
  if (telemetry.thrusters_fired > 0 && devices.counters.load(*jets) == DeviceStatus::failure) {
    aborted_ = true;
    return Hold::hardware_failure;
  }
  return Hold::none;
}

// XMIT's telemetry; every actuator safe whenever the cycle did not end in control.
Telemetry Executive::finish(Telemetry telemetry, Hold hold, Devices& devices) {
  if (hold != Hold::none) {
    go_home(devices);
    telemetry.thrusters_fired = 0;
    telemetry.dac = {};
  }
  if (hold == Hold::non_finite) ++totals_.non_finite;
  if (hold == Hold::not_ready) ++totals_.not_ready;
  telemetry.hold = hold;
  telemetry.flag = hold == Hold::hardware_failure ? Flag::hardware_failure
                   : hold == Hold::not_ready      ? Flag::not_ready
                                                  : Flag::ok;
  telemetry.position = state_.position;
  telemetry.major_cycle = totals_.cycles;
  telemetry.unknown_modes = totals_.unknown_modes;
  telemetry.non_finite = totals_.non_finite;
  telemetry.not_ready = totals_.not_ready;
  telemetry.failed_jets = allocator_.failed();
  return telemetry;
}

}  // namespace flatfloor::onboard
