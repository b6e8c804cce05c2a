#include "flatfloor/onboard/runner.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <variant>

#include <fmt/format.h>

#include "flatfloor/link/session.hpp"

namespace flatfloor::onboard {
namespace {

// What the uplink brought during one period: the session checks each frame; the latest command
// counts, and a stop or an abort ends the run whatever else came.
class Uplink final : public FrameSink {
 public:
  explicit Uplink(link::Session& session) : session_(session) {}

  void on_frame(std::span<const std::uint8_t> bytes) override {
    const auto message = session_.accept(bytes);
    if (!message) return;
    if (const auto* command = std::get_if<Command>(&*message)) {
      command_ = *command;
      have_command_ = true;
    } else if (std::holds_alternative<link::Stop>(*message)) {
      stop_ = true;
    } else if (std::holds_alternative<link::Abort>(*message)) {
      abort_ = true;
    }
  }

  // The command of the period just ended, then forgotten: one command serves one cycle, so that
  // silence reaches the executive's watchdog.
  const Command* take_command() {
    const bool had = have_command_;
    have_command_ = false;
    return had ? &command_ : nullptr;
  }
  bool stop() const { return stop_; }
  bool abort() const { return abort_; }

 private:
  link::Session& session_;
  Command command_;
  bool have_command_ = false;
  bool stop_ = false;
  bool abort_ = false;
};

link::ExecutiveFlag link_flag(Flag flag) {
  switch (flag) {
    case Flag::ok: return link::ExecutiveFlag::ok;
    case Flag::not_ready: return link::ExecutiveFlag::not_ready;
    case Flag::hardware_failure: return link::ExecutiveFlag::hardware_failure;
  }
  return link::ExecutiveFlag::hardware_failure;
}

link::HoldCause link_hold(Hold hold) {
  switch (hold) {
    case Hold::none: return link::HoldCause::none;
    case Hold::no_command: return link::HoldCause::no_command;
    case Hold::link_watchdog: return link::HoldCause::link_watchdog;
    case Hold::non_finite: return link::HoldCause::non_finite;
    case Hold::not_ready: return link::HoldCause::not_ready;
    case Hold::hardware_failure: return link::HoldCause::hardware_failure;
    case Hold::jets_failed: return link::HoldCause::jets_failed;
  }
  return link::HoldCause::hardware_failure;
}

std::uint16_t link_limited(std::uint8_t limited) {
  return static_cast<std::uint16_t>(((limited & z_limited) != 0 ? link::z_clamped : 0) |
                                    ((limited & pitch_limited) != 0 ? link::pitch_clamped : 0));
}

}  // namespace

int exit_status(RunResult result) {
  switch (result) {
    case RunResult::stopped:
    case RunResult::terminated: return 0;
    case RunResult::aborted: return 3;
    case RunResult::hardware_failure: return 4;
    case RunResult::refused: return 5;
  }
  return 5;
}

const char* to_string(RunResult result) {
  switch (result) {
    case RunResult::stopped: return "stopped by the mainframe";
    case RunResult::terminated: return "terminated (SIGTERM, SIGINT, or the simulation's end)";
    case RunResult::aborted: return "aborted by the mainframe";
    case RunResult::hardware_failure: return "hardware failure";
    case RunResult::refused: return "refused to run";
  }
  return "?";
}

std::optional<std::string> config_mismatch(const VehicleConfig& vehicle,
                                           const std::string& vehicle_source,
                                           const link::LinkConfig& link,
                                           const std::string& link_source) {
  const auto differs = [&](const char* what, double in_vehicle,
                           double in_link) -> std::optional<std::string> {
    if (in_vehicle == in_link) return std::nullopt;
    return fmt::format("{} differs: {} has {}, {} has {}", what, vehicle_source, in_vehicle,
                       link_source, in_link);
  };
  if (auto d = differs("UL (words per metre)", vehicle.ul, link.format.scale.ul)) return d;
  if (auto d = differs("UA (words per radian)", vehicle.ua, link.format.scale.ua)) return d;
  // The link carries the major cycle in whole milliseconds.
  return differs("major cycle (ms)", std::round(vehicle.major_cycle * 1000.0),
                 link.major_cycle_ms);
}

link::Hello onboard_hello(const link::LinkConfig& link) { return link.hello(link::Role::tom_b); }

link::Telemetry downlink_telemetry(const Telemetry& telemetry, std::uint64_t overruns,
                                   const link::LinkCounters& uplink) {
  link::Telemetry t;
  t.yaw = telemetry.position[yaw];
  t.x = telemetry.position[x];
  t.y = telemetry.position[y];
  t.z = telemetry.position[z];
  t.pitch = telemetry.position[pitch];
  t.roll = telemetry.position[roll];
  t.flag = link_flag(telemetry.flag);
  t.major_cycle = telemetry.major_cycle;
  t.overruns = static_cast<std::uint16_t>(std::min<std::uint64_t>(overruns, 65535));
  t.uplink = uplink;
  t.limited = static_cast<std::uint16_t>(link_limited(telemetry.limited) |
                                         (telemetry.failed_jets != 0 ? link::jets_failed : 0));
  t.hold = link_hold(telemetry.hold);
  return t;
}

namespace {

// GOHOME on every way out of the major-cycle loop, a result or an exception (a full disk under the
// device log, a link or lockstep failure): the actuators are made safe before anything else
// happens, not left to the nodes' SYNC watchdog. A device that cannot be reached then is reported,
// and the run's own result or exception goes on.
class GoHomeOnExit {
 public:
  GoHomeOnExit(Devices& devices, std::ostream& log) : devices_(devices), log_(log) {}
  GoHomeOnExit(const GoHomeOnExit&) = delete;
  GoHomeOnExit& operator=(const GoHomeOnExit&) = delete;
  ~GoHomeOnExit() {
    // Executive::go_home's two commands, each tried whatever the other did.
    std::string failed;
    const auto attempt = [&](const auto& command) {
      try {
        command();
      } catch (const std::exception& e) {
        failed += std::string("; ") + e.what();
      }
    };
    attempt([&] { devices_.counters.all_off(); });
    attempt([&] { devices_.dacs.set(DacCounts{}); });
    log_ << "flatfloor-onboard: " << why_ << "; every thruster off, DACs at zero" << failed
         << std::endl;
  }
  void ended(RunResult result) { why_ = to_string(result); }

 private:
  Devices& devices_;
  std::ostream& log_;
  const char* why_ = "a runtime failure";
};

}  // namespace

RunResult run_onboard(const RunContext& c) {
  Executive executive(c.vehicle);
  link::Session session(onboard_hello(c.link));
  Uplink uplink(session);
  const auto period = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(c.vehicle.major_cycle));
  // ISO-TP's flow control is served right after each send (hello and telemetry are multi-frame
  // PDUs), for at most half a major cycle.
  const auto flush_budget = std::chrono::duration_cast<std::chrono::milliseconds>(period / 2);
  GoHomeOnExit safe(c.devices, c.log);
  const auto finish = [&](RunResult result) {
    safe.ended(result);
    return result;
  };

  const auto send_hello = [&] {
    c.transport.send(session.hello());
    c.transport.flush(uplink, flush_budget);
  };

  Executive::go_home(c.devices);
  send_hello();
  PeriodicLoop loop(c.clock, period);
  link::Frame frame;
  for (;;) {
    loop.wait_for_next_cycle();
    if (c.terminate != nullptr && c.terminate->load()) return finish(RunResult::terminated);
    c.transport.poll(uplink);
    if (session.state() == link::Session::State::refused) {
      c.log << "flatfloor-onboard: the mainframe's hello disagrees: " << session.refusal()
            << std::endl;
      return finish(RunResult::refused);
    }
    if (session.state() == link::Session::State::waiting_for_hello) {
      // The mainframe may start after TOM-B: the hello goes out every cycle until it answers.
      send_hello();
      continue;
    }
    // The mainframe said hello and has sent nothing since ours: it may not have heard it (a
    // noisy line loses frames) and would wait for ever.
    if (session.hello_owed()) send_hello();
    if (uplink.abort()) return finish(RunResult::aborted);
    if (uplink.stop()) return finish(RunResult::stopped);

    if (c.cycle_start != nullptr) c.cycle_start->begin_cycle();
    const Command* command = uplink.take_command();
    if (command != nullptr && c.commands != nullptr) c.commands->record(*command);
    const Telemetry telemetry = executive.major_cycle(command, c.devices);
    const auto down = downlink_telemetry(telemetry, loop.overruns(),
                                         session.counters() + c.transport.framing());
    // Telemetry always encodes (out-of-range values saturate and are flagged).
    if (!session.prepare(down, frame)) {
      c.transport.send(frame);
      c.transport.flush(uplink, flush_budget);
    }
    if (executive.aborted()) return finish(RunResult::hardware_failure);
  }
}

}  // namespace flatfloor::onboard
