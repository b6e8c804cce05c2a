#pragma once
// The link's messages in engineering units and their payload words.
//
// Scaling (report ch. 3.1, line 859): a length travels as round(value * UL), an angle as
// round(value * UA), rates per second likewise; rounding is half away from zero, as SVX's JFIX
// (report lines 6308-6352). The defaults UL = 1000 (1 mm) and UA = 10000 (0.1 mrad) follow the
// ch. 3 text; the SVX listing's 10^4 for lengths (line 5776) overflows a 16-bit word beyond
// 3.2767 m on a 26 m floor. Angles of a position command and of telemetry are wrapped to
// (-pi, pi] first, so that a continuous yaw fits.
//
// Out-of-range values: a command value that does not fit a signed 16-bit word is refused (the
// encoder returns an error naming the field), because a clipped position would drive TOM-B somewhere
// it was not sent. A telemetry value that does not fit is saturated to the nearest limit and its bit
// set in Telemetry::saturated, because the downlink must keep reporting where TOM-B is.
//
// Profiles: in the flatfloor profile stop and abort are message types of their own, and every
// command word value is a position. In the report profile (report-compatible), stop and abort are
// sent as a command with -99 in words 1..6 and the receiver takes any command with words 2 and 3
// both <= -99 for a stop (report lines 6755, 6776-6777); the encoder then refuses a real command
// whose X and Y words are both <= -99, so that none is taken for a stop. The report has no abort
// from the mainframe: in the report profile abort and stop are the same sentinel.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "flatfloor/command.hpp"
#include "flatfloor/link/counters.hpp"
#include "flatfloor/link/frame.hpp"

namespace flatfloor::link {

// 2: telemetry carries the executive's limit flags and hold cause (words 19 and 20).
inline constexpr std::uint16_t protocol_version = 2;
// The report's sentinel: stop (report lines 6776-6777) and hardware failure (WAIT, line 6998).
inline constexpr std::int16_t report_sentinel = -99;

struct Scale {
  std::uint16_t ul = 1000;   // words per metre
  std::uint16_t ua = 10000;  // words per radian
  bool operator==(const Scale&) const = default;
};

enum class Profile : std::uint16_t { flatfloor = 0, report = 1 };

struct MessageFormat {
  Scale scale;
  Profile profile = Profile::flatfloor;
};

enum class Role : std::uint16_t { mainframe = 0, tom_b = 1 };

struct Hello {
  std::uint16_t version = protocol_version;
  Role role = Role::mainframe;
  Scale scale;
  std::uint16_t major_cycle_ms = 100;  // report line 6757: 0.1 s
  CommandMode mode = CommandMode::position;
  Profile profile = Profile::flatfloor;
  bool operator==(const Hello&) const = default;
};

struct Stop {
  bool operator==(const Stop&) const = default;
};
struct Abort {
  bool operator==(const Abort&) const = default;
};

// The executive's FLAG (WAIT, report lines 6930-6945).
enum class ExecutiveFlag : std::int16_t { ok = 0, not_ready = 1, hardware_failure = -1 };

// Telemetry::limited bits: this cycle's command was clamped to the vehicle's travel (issue: Z to
// +/-20 in, pitch to +/-20 degrees).
inline constexpr std::uint16_t z_clamped = 1U << 0;
inline constexpr std::uint16_t pitch_clamped = 1U << 1;
// Not a limit: one or more jets are known stuck off and the allocator leaves them out
// (onboard::Telemetry::failed_jets).
inline constexpr std::uint16_t jets_failed = 1U << 2;

// Why the executive left every actuator safe this cycle (onboard::Hold, in its order).
enum class HoldCause : std::uint16_t {
  none = 0,
  no_command = 1,        // no valid command since start-up
  link_watchdog = 2,     // no valid command for K major cycles
  non_finite = 3,        // a NaN or infinite command, reading or intermediate value
  not_ready = 4,         // a device had no reading at the deadline (FLAG 1)
  hardware_failure = 5,  // a device failed (FLAG -1)
  jets_failed = 6,       // the jets still working cannot push and turn the base every way
};

struct Telemetry {
  // XMIT's six words (report lines 7017-7050): TOM-B's position, m and rad, floor frame. On a
  // hardware failure they travel as -99 each (WAIT, line 6998) and decode as -99 / UL or UA.
  double yaw = 0.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double pitch = 0.0;
  double roll = 0.0;
  ExecutiveFlag flag = ExecutiveFlag::ok;
  std::uint32_t major_cycle = 0;  // the executive's cycle counter
  std::uint16_t overruns = 0;     // major cycles that ran past their period
  std::uint16_t saturated = 0;    // bit k: position word k+1 did not fit and holds its limit
  LinkCounters uplink;            // TOM-B's receive counters, each sent modulo 2^16
  std::uint16_t limited = 0;      // z_clamped, pitch_clamped
  HoldCause hold = HoldCause::none;
  bool operator==(const Telemetry&) const = default;
};

using Message = std::variant<Hello, Command, Stop, Abort, Telemetry>;

// Which messages a receiving end takes: TOM-B takes the uplink, the mainframe the downlink.
enum class Direction { uplink, downlink, both };
bool travels(Direction direction, MessageType type);

// A value that cannot be encoded, in words a person can act on.
struct FieldError {
  std::string message;
};

// Fills out (type, word count, payload; seq untouched). On error out is unchanged.
std::optional<FieldError> encode_message(const Message& message, const MessageFormat& format,
                                         Frame& out);

// nullopt when a field is outside its range (a reject): mode not 0/1, a zero scale, an unknown
// FLAG, a hardware-failure FLAG without the -99 words, an unknown limit bit or hold cause.
std::optional<Message> decode_message(const Frame& frame, const MessageFormat& format);

// The hello check: nullopt when both ends may run, else which value differs on which side.
std::optional<std::string> hello_mismatch(const Hello& local, const Hello& peer);

const char* to_string(MessageType type);
const char* to_string(Role role);

}  // namespace flatfloor::link
