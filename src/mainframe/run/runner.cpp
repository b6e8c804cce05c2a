#include "flatfloor/mainframe/link_run.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "flatfloor/onboard/periodic_loop.hpp"
#include "link_end.hpp"
#include "run_log.hpp"

namespace flatfloor::mainframe {
namespace {

// Real time: no waiting inside the cycle; a frame the device cannot take whole is cut, and the
// receiver drops it at the next delimiter (docs/protocol.md, section 3).
constexpr int realtime_write_timeout_ms = 0;
// Lockstep: the peer counts every byte, so a frame must go out whole; a device that stays full
// this long means the peer stopped reading.
constexpr int lockstep_write_timeout_ms = 1000;

double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }

const char* to_string(link::HoldCause hold) {
  switch (hold) {
    case link::HoldCause::none: return "none";
    case link::HoldCause::no_command: return "no command yet";
    case link::HoldCause::link_watchdog: return "link watchdog";
    case link::HoldCause::non_finite: return "non-finite value";
    case link::HoldCause::not_ready: return "not ready";
    case link::HoldCause::hardware_failure: return "hardware failure";
    case link::HoldCause::jets_failed: return "too many jets failed";
  }
  return "?";
}

class Runner {
 public:
  Runner(Flight& flight, const RunOptions& options)
      : flight_(flight),
        options_(options),
        lockstep_(options.lockstep.has_value()),
        log_(options.log_file, options.link.mode, flight.runs_omm()),
        link_(options.link, log_) {}

  RunReport run() {
    if (lockstep_) {
      run_lockstep();
    } else {
      run_realtime();
    }
    report_.tx_bytes = link_.tx_bytes();
    report_.rx_bytes = link_.rx_bytes();
    report_.counters = link_.counters();
    return report_;
  }

 private:
  void run_realtime() {
    onboard::MonotonicClock clock;
    const std::chrono::nanoseconds period =
        std::chrono::milliseconds(options_.link.major_cycle_ms);
    onboard::PeriodicLoop loop(clock, period);
    for (;;) {
      const auto wake = loop.wait_for_next_cycle();
      // Deadlines, not wake-ups, make the timeline: a late cycle keeps its place on it.
      const auto t = period * static_cast<std::int64_t>(wake.deadline - 1);
      const std::int64_t log_t = clock.now().count();
      link_.reconnect_if_due();
      link_.read(log_t);
      const bool go_on = cycle(log_t, t);
      log_.flush();
      if (!go_on) return;
    }
  }

  void run_lockstep() {
    sim::Follower follower(*options_.lockstep);
    bool over = false;  // the run's end is decided; the mainframe only answers ticks from here
    std::int64_t last_t = 0;
    for (;;) {
      sim::Tick tick;
      try {
        tick = follower.next();
      } catch (const std::runtime_error&) {
        // After the Stop the plant may close its pipe instead of sending "end".
        if (over) return;
        throw;
      }
      if (tick.end) {
        if (!over) ended_by_plant(last_t);
        log_.flush();
        return;
      }
      last_t = tick.time.count();
      read_input(tick);
      if (over) {
        take_telemetry(last_t);
      } else {
        over = !cycle(last_t, tick.time);
      }
      log_.flush();
      follower.done(tick.cycle, {{"link_tx", link_.tx_bytes()}});
      // A completed flight stays on the clock until "end"; anything else leaves at once.
      if (over && report_.result != RunResult::completed) return;
    }
  }

  // Exactly the telemetry bytes the plant says were written to this end by now, no more: what
  // is read at a tick must not depend on how fast the peers ran.
  void read_input(const sim::Tick& tick) {
    const std::uint64_t target = sim::count_of(tick.counts, options_.lockstep_input);
    const auto give_up = std::chrono::steady_clock::now() + lockstep_input_timeout;
    while (link_.rx_bytes() < target) {
      if (!link_.up()) {
        throw std::runtime_error(fmt::format(
            "lockstep tick {}: {} went down with {} of the {} bytes counted in {} read",
            tick.cycle, link_.device(), link_.rx_bytes(), target, options_.lockstep_input));
      }
      link_.read(tick.time.count(), target - link_.rx_bytes());
      if (link_.rx_bytes() >= target) return;
      sim::throw_if_stopped(fmt::format("waiting for tick {}'s input", tick.cycle));
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(
          give_up - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        throw std::runtime_error(fmt::format(
            "lockstep tick {}: only {} of the {} bytes counted in {} arrived on {} within {} s: "
            "the peer died or hung",
            tick.cycle, link_.rx_bytes(), target, options_.lockstep_input, link_.device(),
            lockstep_input_timeout.count()));
      }
      link_.wait_readable(std::min(left, std::chrono::milliseconds(sim::stop_slice)));
    }
  }

  std::vector<link::Telemetry> take_telemetry(std::int64_t log_t) {
    auto received = link_.take_telemetry();
    for (const auto& t : received) log_.telemetry(log_t, t);
    report_.telemetry += received.size();
    return received;
  }

  // One major cycle once its input has been read; false when the run is over.
  bool cycle(std::int64_t log_t, std::chrono::nanoseconds t) {
    ++report_.cycles;
    const auto received = take_telemetry(log_t);
    const auto& session = link_.session();
    if (session.state() == link::Session::State::refused) {
      // TOM-B learns of the disagreement from this end's hello and refuses too, instead of
      // waiting for it for ever.
      sent(link_.send_hello(log_t, write_timeout()));
      return finish(RunResult::refused, "TOM-B's hello disagrees: " + session.refusal(), false,
                    log_t);
    }
    const auto failure = std::find_if(received.begin(), received.end(), [](const auto& telemetry) {
      return telemetry.flag == link::ExecutiveFlag::hardware_failure;
    });
    if (failure != received.end()) {
      // The run's time, as the launcher's summary gives it; TOM-B's cycle count is its own (in
      // real time it counts from the board's boot).
      return finish(RunResult::hardware_failure,
                    fmt::format("TOM-B reports a hardware failure (FLAG -1, -99 telemetry) at "
                                "t = {:.1f} s of the run (its major cycle {}), hold cause {} ({})",
                                std::chrono::duration<double>(t).count(), failure->major_cycle,
                                static_cast<int>(failure->hold), to_string(failure->hold)),
                    true, log_t);
    }
    const bool due = options_.duration && t >= *options_.duration;
    const bool terminate = options_.terminate != nullptr && options_.terminate->load();
    if (session.state() == link::Session::State::waiting_for_hello) {
      if (terminate) return finish(RunResult::terminated, "terminated by a signal", false, log_t);
      if (due) {
        return finish(RunResult::no_hello,
                      fmt::format("no hello from TOM-B within the run's {} s",
                                  seconds(*options_.duration)),
                      false,
                      log_t);
      }
      // Again every cycle until TOM-B's comes: it may start after the mainframe.
      ++report_.hello_cycles;
      sent(link_.send_hello(log_t, write_timeout()));
      return true;
    }
    // TOM-B said hello and has sent nothing since ours: it may not have heard it. Answering
    // then (at most once a cycle) brings both ends up whichever started first and whichever
    // hellos the line lost, and stops once telemetry flows (link::Session::hello_owed).
    if (session.hello_owed()) sent(link_.send_hello(log_t, write_timeout()));
    // Silence counts once a command is out: TOM-B answers the cycle after it has one.
    if (report_.commands > 0) {
      if (received.empty()) {
        ++report_.silent_cycles;
        report_.longest_silence = std::max(report_.longest_silence, ++silence_);
      } else {
        silence_ = 0;
      }
    }
    if (terminate) return finish(RunResult::terminated, "terminated by a signal", true, log_t);
    if (due) {
      return finish(RunResult::completed,
                    fmt::format("the run's {} s are over", seconds(*options_.duration)), true,
                    log_t);
    }
    const auto step = flight_.next(t);
    if (!step) {
      // A run given a duration must last it: one that stops early would otherwise be blamed on
      // whichever process noticed first.
      if (options_.duration)
        return finish(RunResult::script_ended,
                      fmt::format("the hand script ended at t = {} s, before the run's {} s",
                                  seconds(t), seconds(*options_.duration)),
                      true, log_t);
      return finish(RunResult::completed, "the hand script is flown", true, log_t);
    }
    sent(link_.send(step->command, log_t, write_timeout()));
    ++report_.commands;
    log_.command(log_t, step->command);
    if (step->state != nullptr) log_.state(log_t, *step->state);
    return true;
  }

  void ended_by_plant(std::int64_t log_t) {
    if (link_.session().state() == link::Session::State::running) {
      finish(RunResult::ended, "the plant ended the run", true, log_t);
    } else {
      finish(RunResult::no_hello, "the plant ended the run before TOM-B's hello came", false,
             log_t);
    }
  }

  bool finish(RunResult result, std::string message, bool stop, std::int64_t log_t) {
    report_.result = result;
    report_.message = std::move(message);
    if (stop) sent(link_.send(link::Stop{}, log_t, write_timeout()));
    return false;
  }

  int write_timeout() const {
    return lockstep_ ? lockstep_write_timeout_ms : realtime_write_timeout_ms;
  }

  void sent(bool whole) {
    if (whole) return;
    if (lockstep_) {
      throw std::runtime_error(fmt::format(
          "{}: the device did not take a whole frame within {} ms; in lockstep every byte counts, "
          "so the peer must have stopped reading",
          link_.device(), lockstep_write_timeout_ms));
    }
    ++report_.unwritten;
  }

  Flight& flight_;
  const RunOptions& options_;
  bool lockstep_;
  RunLog log_;
  MainframeLink link_;
  RunReport report_;
  std::uint64_t silence_ = 0;
};

}  // namespace

RunReport run_on_link(Flight& flight, const RunOptions& options) {
  return Runner(flight, options).run();
}

int exit_status(RunResult result) {
  switch (result) {
    case RunResult::completed:
    case RunResult::ended:
    case RunResult::terminated: return 0;
    case RunResult::hardware_failure: return 4;
    case RunResult::refused: return 5;
    case RunResult::no_hello:
    case RunResult::script_ended: return 1;
  }
  return 1;
}

std::string summary(const RunReport& r) {
  const auto& c = r.counters;
  return fmt::format(
      "flatfloor-mainframe run: {}\n"
      "  {} major cycles ({} waiting for TOM-B's hello), {} commands sent, {} telemetry frames "
      "received\n"
      "  {} cycles without telemetry (longest silence {} cycles), {} frames not written whole\n"
      "  link: {} bytes sent, {} received; downlink frames accepted {}, bad CRC {}, framing {}, "
      "oversize {}, sequence gap {}, duplicate {}, reject {}\n",
      r.message, r.cycles, r.hello_cycles, r.commands, r.telemetry, r.silent_cycles,
      r.longest_silence, r.unwritten, r.tx_bytes, r.rx_bytes, c.accepted, c.bad_crc, c.framing,
      c.oversize, c.seq_gap, c.duplicate, c.reject);
}

}  // namespace flatfloor::mainframe
