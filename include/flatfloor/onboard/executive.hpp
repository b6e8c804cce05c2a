#pragma once
// The TOM-B executive's major cycle (report ch. 4.3, Figure 4-5; listing PMAJOR, WAIT, XMIT):
// UPDATE, CMDFIX, DECISN, the thruster logic first (the down counters fire on their own while the
// processor carries on), then the motors, then the telemetry XMIT sends. No heap allocation after
// construction.

#include <array>
#include <cstdint>

#include "flatfloor/command.hpp"
#include "flatfloor/onboard/allocation.hpp"
#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/state.hpp"
#include "flatfloor/onboard/update.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// WAIT's FLAG (lines 6956-6965).
enum class Flag : int { ok = 0, not_ready = 1, hardware_failure = -1 };

// On hardware failure WAIT sends this in every position word and stops (lines 6997-7005); the
// link's encoder writes it when the flag is hardware_failure.
constexpr int failure_word = -99;

// Why a cycle left every actuator safe (down counters cleared, DACs at zero).
enum class Hold : std::uint8_t {
  none,
  no_command,      // no valid command since start-up
  link_watchdog,   // no valid command for K major cycles
  non_finite,      // a NaN or infinite command, reading or intermediate value
  not_ready,       // a device had no reading at the deadline (FLAG 1)
  hardware_failure, // a device failed (FLAG -1): aborted for good
  jets_failed      // the jets still working cannot push and turn the base every way
};

struct Telemetry {
  std::array<double, axis_count> position{};  // POSTN as XMIT sends it: rad, m
  Flag flag = Flag::ok;
  Hold hold = Hold::none;
  std::uint32_t major_cycle = 0;   // cycles run since construction
  std::uint8_t limited = 0;        // LimitFlag bits of this cycle's command
  int thrusters_fired = 0;         // channels loaded this cycle
  DacCounts dac{};                 // counts written this cycle
  std::uint32_t unknown_modes = 0;  // commands it could not execute since start: a mode other
                                    // than 0, 1, 2, or an ACE firing it cannot fire
  std::uint32_t non_finite = 0;     // cycles held for a NaN or inf, since start
  std::uint32_t not_ready = 0;      // cycles with a device not ready, since start
  std::uint64_t failed_jets = 0;    // bit k: JETBUF channel k + 1 is known stuck off
};

class Executive {
 public:
  // The config must pass validate(); throws ConfigError otherwise.
  explicit Executive(const VehicleConfig& config);

  // One major cycle. `command` is this cycle's valid command from the link, nullptr if none came.
  Telemetry major_cycle(const Command* command, Devices& devices);

  // GOHOME's house cleaning (lines 6772, 6798; its body is not in the listing): every thruster
  // off, every DAC at zero.
  static void go_home(Devices& devices);

  // A jet found stuck off (by an operator, or a load the counter node did not count): the
  // optimal allocator leaves it out from the next cycle on, and the telemetry lists it.
  // `channel` 1..40; others are ignored.
  void mark_jet_failed(int channel);

  // True after a hardware failure: the program must stop and exit non-zero.
  bool aborted() const { return aborted_; }
  const VehicleState& state() const { return state_; }

 private:
  DeviceStatus read_devices(Devices& devices);
  bool accept(const Command* command);
  Hold control(Devices& devices, Telemetry& telemetry);
  Hold ace_firing(Devices& devices, Telemetry& telemetry);
  bool ace_under_way(bool command_ok) const;
  Telemetry finish(Telemetry telemetry, Hold hold, Devices& devices);

  VehicleConfig config_;
  Allocator allocator_;
  VehicleState state_;
  Readings readings_;
  bool seeded_ = false;
  int cycles_since_reading_ = 0;
  Command command_;
  bool have_command_ = false;
  // The ACE firing last loaded: the mainframe repeats a command every cycle, a firing fires once.
  Command ace_loaded_;
  bool ace_has_loaded_ = false;
  int missed_commands_ = 0;
  bool aborted_ = false;
  struct Totals {
    std::uint32_t cycles = 0;
    std::uint32_t unknown_modes = 0;
    std::uint32_t non_finite = 0;
    std::uint32_t not_ready = 0;
  } totals_;
};

}  // namespace flatfloor::onboard
