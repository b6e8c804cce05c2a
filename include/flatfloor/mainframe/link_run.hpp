#pragma once
// `flatfloor-mainframe run`: the mainframe as a process on the link (report ch. 2-3; docs/omm-svx.md,
// "The mainframe on the link"). Once a major cycle it takes in the telemetry that has arrived, then
// sends the cycle's command string: OMM and SVX over a hand-controller script, or the entry of a
// direct command sequence in force at the cycle's time. The hello exchange comes first; a Stop ends
// the run. The clock is CLOCK_MONOTONIC, or in lockstep the plant's ticks (docs/simulation.md).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "flatfloor/command.hpp"
#include "flatfloor/link/config.hpp"
#include "flatfloor/mainframe/batch.hpp"
#include "flatfloor/mainframe/command_sequence.hpp"
#include "flatfloor/mainframe/config.hpp"
#include "flatfloor/mainframe/hand_controller.hpp"
#include "flatfloor/sim/lockstep.hpp"

namespace flatfloor::mainframe {

// One running cycle's output.
struct FlightStep {
  Command command;
  const StateVector* state = nullptr;  // OMM's state behind the command; none for a sequence
};

// What the mainframe flies. Everything it will send is checked before the link starts: the command
// mode and major cycle agree with the link's, and every command fits the link's 16-bit words (the
// codec refuses a command it would have to clip, docs/protocol.md), so a run never stops halfway
// on a value it could have refused at the start.
class Flight {
 public:
  // OMM and SVX over the hand script, as `simulate` runs them (its rows: the initial state at
  // t = 0, then one per hand word). OMM does not read telemetry (the report's loop is open from the
  // hand controller to the command string), so the whole flight is computed here; it flies one row
  // per running cycle. Throws ConfigError when MDLPRM's mode or CYCLE disagrees with the link, and
  // InputError naming the hand file and line of a command the link cannot encode.
  static Flight hand(const MainframeConfig& config, const std::string& config_source,
                     std::span<const HandWord> words, const std::string& hand_source,
                     const link::LinkConfig& link, const std::string& link_source);
  // The entry in force at each cycle's time. Throws InputError naming file:line of an entry whose
  // mode is not the link's or whose values the link cannot encode.
  static Flight sequence(CommandSequence commands, const link::LinkConfig& link,
                         const std::string& link_source);

  // The step of the running cycle at time t on the run's timeline; nullopt once the hand script
  // is flown (a sequence never ends by itself: its last entry holds).
  std::optional<FlightStep> next(std::chrono::nanoseconds t);
  bool runs_omm() const { return !rows_.empty(); }

 private:
  Flight() = default;
  std::vector<SimulationRow> rows_;
  std::size_t next_row_ = 0;
  std::optional<CommandSequence> sequence_;
};

struct RunOptions {
  link::LinkConfig link;  // serial.device is the device opened (a path or "fd:N")
  std::optional<std::chrono::nanoseconds> duration;  // Stop at the first cycle at or after it
  std::string log_file;                              // empty: no log
  std::optional<sim::Endpoint> lockstep;             // none: real time
  std::string lockstep_input;  // the lockstep total of the telemetry bytes (e.g. onboard.link_tx)
  const std::atomic<bool>* terminate = nullptr;  // set by SIGINT/SIGTERM: Stop and finish
};

// How long a lockstep tick waits for the telemetry bytes it was promised before giving up (the
// peer died or hung; nothing waits on the wall clock otherwise).
inline constexpr std::chrono::seconds lockstep_input_timeout{10};

enum class RunResult {
  completed,         // the hand script's end or the duration: Stop sent
  ended,             // lockstep "end" from the plant: Stop sent
  terminated,        // SIGINT or SIGTERM: Stop sent
  hardware_failure,  // TOM-B's FLAG -1 (the -99 telemetry)
  refused,           // TOM-B's hello disagrees
  no_hello,          // the run ended before TOM-B's hello came
  script_ended,      // the hand script ended before the duration: Stop sent
};

struct RunReport {
  RunResult result = RunResult::completed;
  std::string message;                // what ended the run, for a person
  std::uint64_t cycles = 0;           // major cycles run
  std::uint64_t hello_cycles = 0;     // of them, spent waiting for TOM-B's hello
  std::uint64_t commands = 0;         // command strings sent
  std::uint64_t telemetry = 0;        // telemetry frames accepted
  std::uint64_t silent_cycles = 0;    // running cycles in which no telemetry arrived
  std::uint64_t longest_silence = 0;  // the most of them in a row
  std::uint64_t unwritten = 0;        // frames the device did not take whole (real time only)
  std::uint64_t tx_bytes = 0;
  std::uint64_t rx_bytes = 0;
  link::LinkCounters counters;  // the downlink's frames, COBS framing included
};

// Runs until the flight's end, the duration, a Stop-worthy event or a refusal. Throws
// std::runtime_error (naming the device, the lockstep tick, the file) when the run cannot go on:
// the device cannot be opened, a lockstep peer is gone or late, the log cannot be written.
RunReport run_on_link(Flight& flight, const RunOptions& options);

// 0 for completed, ended and terminated; 4 for a hardware failure (as flatfloor-onboard's);
// 5 for a refused hello (as flatfloor-onboard's); 1 when TOM-B never answered.
int exit_status(RunResult result);

// The run's figures in a few lines for a person (the last is the link's counters).
std::string summary(const RunReport& report);

}  // namespace flatfloor::mainframe
