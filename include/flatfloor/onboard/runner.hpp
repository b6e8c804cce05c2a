#pragma once
// The flatfloor-onboard program's core (report ch. 4.3, Figure 4-5; listing lines 6763-6800):
// GOHOME, the hello exchange, then one major cycle per period until a stop command, GOHOME again.
// Each cycle takes the latest command that arrived during the previous period (none: the
// executive's link watchdog counts the cycle) and sends the cycle's telemetry back. The program's
// main only loads the configs, opens the link and the devices and picks the clock.

#include <atomic>
#include <chrono>
#include <optional>
#include <ostream>
#include <string>

#include "flatfloor/link/config.hpp"
#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/executive.hpp"
#include "flatfloor/onboard/link_transport.hpp"
#include "flatfloor/onboard/periodic_loop.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

enum class RunResult {
  stopped,           // a stop command: GOHOME, exit 0
  terminated,        // SIGTERM or SIGINT (systemd stop): GOHOME, exit 0
  aborted,           // an abort command: GOHOME, exit non-zero
  hardware_failure,  // FLAG -1: telemetry with -99 sent, every actuator safe, exit non-zero
  refused,           // the configs or the hellos disagree: nothing was driven
};

// The process exit status of each result: 0 stopped or terminated, 3 aborted, 4 hardware
// failure, 5 refused (2 is left for bad command lines and configs).
int exit_status(RunResult result);
// The exit status when run_onboard ends by an exception (the device log's disk full, the link or
// the lockstep failing): the actuators were made safe first.
inline constexpr int exit_runtime_failure = 6;
const char* to_string(RunResult result);

// The values both the vehicle data and the link must agree on (UL, UA, the major cycle): the
// disagreement, naming both sources and values, or nullopt.
std::optional<std::string> config_mismatch(const VehicleConfig& vehicle, const std::string& vehicle_source,
                                           const link::LinkConfig& link, const std::string& link_source);

// TOM-B's hello for this vehicle and link.
link::Hello onboard_hello(const link::LinkConfig& link);

// XMIT's telemetry as the link carries it: position, FLAG, the cycle counter, the schedule's
// overruns (saturated at 65535), the uplink's counters, the command's clamp flags and the hold
// cause.
link::Telemetry downlink_telemetry(const Telemetry& telemetry, std::uint64_t overruns,
                                   const link::LinkCounters& uplink);

// What a device set does at the start of each major cycle, before the executive reads it: the
// CAN drivers send SYNC and collect the nodes' answers. In-process devices need nothing.
class CycleStart {
 public:
  virtual void begin_cycle() = 0;

 protected:
  ~CycleStart() = default;
};

// Whoever records the commands the executive takes, one per major cycle that brought one, before
// the cycle runs (flatfloor-onboard --log: the ACE runs' markers come from them on hardware).
class CommandRecorder {
 public:
  virtual void record(const Command& command) = 0;

 protected:
  ~CommandRecorder() = default;
};

struct RunContext {
  const VehicleConfig& vehicle;      // validated, and agreeing with `link` (config_mismatch)
  const link::LinkConfig& link;
  LinkTransport& transport;
  Devices& devices;
  CycleClock& clock;                 // MonotonicClock on the vehicle, LockstepClock in lockstep
  const std::atomic<bool>* terminate = nullptr;  // set by a signal handler
  std::ostream& log;                 // one line per event: refusal, stop, abort, failure
  CycleStart* cycle_start = nullptr;
  CommandRecorder* commands = nullptr;
};

// Runs until stop, abort, hardware failure, refusal or termination, or until an exception escapes
// (rethrown). Every way out makes the actuators safe first (GOHOME: all off, DACs at zero) and
// says so on `log`. The executive is built before the first deadline; the cycle itself allocates
// nothing.
RunResult run_onboard(const RunContext& context);

}  // namespace flatfloor::onboard
