#pragma once
// TOM-B's device protocol on CAN (docs/can.md): CANopen's predefined connection set in style (an
// 11-bit identifier is a function code plus a node ID; SYNC, EMCY, heartbeat, process-data
// objects), without claiming conformance: no object dictionary, no SDO, no NMT master. Shared by
// the host's drivers (src/drivers) and the node emulators (src/plant/nodes), so both sides encode
// and check every frame with the same code. Multi-byte fields are little-endian, as in CANopen.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "flatfloor/can/frame.hpp"
#include "flatfloor/onboard/devices.hpp"

namespace flatfloor::drivers {

// Function codes: the identifier's top 4 bits (CANopen's predefined connection set).
namespace function {
inline constexpr std::uint32_t sync = 0x080;       // node bits zero: the executive's SYNC
inline constexpr std::uint32_t emergency = 0x080;  // + node ID
inline constexpr std::uint32_t tpdo1 = 0x180;      // node -> host, cyclic, answers SYNC
inline constexpr std::uint32_t rpdo1 = 0x200;      // host -> node, command
inline constexpr std::uint32_t tpdo2 = 0x280;      // node -> host, answer to a request
inline constexpr std::uint32_t rpdo2 = 0x300;      // host -> node, control
inline constexpr std::uint32_t heartbeat = 0x700;  // + node ID
inline constexpr std::uint32_t mask = 0x780;
}  // namespace function
inline constexpr std::uint32_t node_mask = 0x07F;

inline constexpr std::uint32_t cob_id(std::uint32_t function_code, std::uint8_t node) {
  return function_code | node;
}

// Node IDs (1..127): configuration; these are the defaults (and the DBC's).
struct NodeIds {
  std::uint8_t counters = 0x10;
  std::uint8_t dacs = 0x11;
  std::uint8_t resolvers = 0x12;
  std::uint8_t inertial = 0x13;
  std::uint8_t navigation = 0x14;
};

// Why a frame was not acted on. Every receiver counts these and drops the frame.
enum class FrameError { none, bad_length, out_of_range };

// ---- SYNC (0x080): the executive, once per major cycle --------------------------------------
// CANopen's SYNC counter: 1..240, then 1 again; every cyclic answer echoes it, so a late answer to
// an earlier SYNC is recognised as stale.
inline constexpr std::uint8_t max_sync_counter = 240;
inline constexpr std::uint8_t next_sync_counter(std::uint8_t c) {
  return c >= max_sync_counter ? 1 : static_cast<std::uint8_t>(c + 1);
}
can::Frame encode_sync(std::uint8_t counter);
FrameError decode_sync(const can::Frame& f, std::uint8_t& counter);

// ---- heartbeat (0x700 + node) ------------------------------------------------------------------
enum class NodeState : std::uint8_t { boot_up = 0x00, stopped = 0x04, operational = 0x05,
                                      pre_operational = 0x7F };
can::Frame encode_heartbeat(std::uint8_t node, NodeState state);
FrameError decode_heartbeat(const can::Frame& f, NodeState& state);

// ---- emergency (0x080 + node) ------------------------------------------------------------------
// Error codes in CANopen's classes; 0x0000 says an error has cleared.
namespace emergency_code {
inline constexpr std::uint16_t reset = 0x0000;
inline constexpr std::uint16_t generic = 0x1000;
inline constexpr std::uint16_t output_current = 0x2310;  // a thruster valve or motor driver
inline constexpr std::uint16_t voltage = 0x3100;
inline constexpr std::uint16_t hardware = 0x5000;
inline constexpr std::uint16_t software = 0x6000;
inline constexpr std::uint16_t can_overrun = 0x8110;
inline constexpr std::uint16_t error_passive = 0x8120;
inline constexpr std::uint16_t sync_lost = 0x8130;  // the node's SYNC watchdog fired: outputs safe
inline constexpr std::uint16_t bus_off_recovered = 0x8140;
inline constexpr std::uint16_t sensor = 0xFF00;     // device-specific: a sensor lost its signal
}  // namespace emergency_code
struct Emergency {
  std::uint16_t code = 0;
  std::uint8_t error_register = 0;  // CANopen's error register bits (bit 0: generic error)
};
can::Frame encode_emergency(std::uint8_t node, const Emergency& e);
FrameError decode_emergency(const can::Frame& f, Emergency& e);

// ---- down counters (JETBUF, LDCTR) -------------------------------------------------------------
// CTR_LOAD (RPDO1): one or two (channel 1..40, count 1..65535) records; LDCTR sends only the
// non-zero entries of JETBUF.
struct LoadRecord {
  std::uint8_t channel = 0;  // JETBUF index + 1
  std::uint16_t count = 0;   // down-counter ticks
};
struct CounterLoad {
  std::array<LoadRecord, 2> records{};
  std::size_t size = 0;
};
can::Frame encode_counter_load(std::uint8_t node, const CounterLoad& load);
FrameError decode_counter_load(const can::Frame& f, CounterLoad& load);

// CTR_CONTROL (RPDO2) and DAC_CONTROL: one command byte.
enum class Control : std::uint8_t { all_off = 0x01, read_back = 0x02 };
can::Frame encode_control(std::uint32_t function_code, std::uint8_t node, Control c);
FrameError decode_control(const can::Frame& f, Control& c);

// CTR_STATUS (TPDO1, on SYNC): which thrusters are on, how many commands (load records and control
// commands) the node has accepted since power-up (modulo 2^16), the SYNC counter.
struct CounterStatus {
  std::uint64_t on_mask = 0;  // bit k: channel k + 1 is counting
  std::uint16_t accepted = 0;
  std::uint8_t sync = 0;
};
can::Frame encode_counter_status(std::uint8_t node, const CounterStatus& s);
FrameError decode_counter_status(const can::Frame& f, CounterStatus& s);

// CTR_READBACK (TPDO2): the remaining counts of channels first..first+2; 14 frames answer one
// read-back request (channels 1-3, 4-6, ..., 40).
inline constexpr std::size_t readback_channels_per_frame = 3;
inline constexpr std::size_t readback_frames =
    (onboard::jet_channel_count + readback_channels_per_frame - 1) / readback_channels_per_frame;
struct CounterReadback {
  std::uint8_t first_channel = 1;  // 1, 4, ..., 40
  std::array<std::uint16_t, readback_channels_per_frame> counts{};
  std::size_t size = 0;
};
can::Frame encode_counter_readback(std::uint8_t node, const CounterReadback& r);
FrameError decode_counter_readback(const can::Frame& f, CounterReadback& r);

// ---- DACs (DACBUF, MTRDRV) ---------------------------------------------------------------------
// DAC_SET (RPDO1): Z, pitch, roll, each -2047..+2047.
can::Frame encode_dac_set(std::uint8_t node, const onboard::DacCounts& counts);
FrameError decode_dac_set(const can::Frame& f, onboard::DacCounts& counts);
// DAC_OUTPUT (TPDO1): what the converters output; sent on SYNC (sync 1..240) and as the echo of
// every DAC_SET (sync 0).
struct DacOutput {
  onboard::DacCounts counts{};
  std::uint8_t sync = 0;
};
can::Frame encode_dac_output(std::uint8_t node, const DacOutput& o);
FrameError decode_dac_output(const can::Frame& f, DacOutput& o);

// ---- resolvers (MTRBUF) ------------------------------------------------------------------------
// RES_ANGLE (TPDO1, on SYNC): the single-turn angle of Z, pitch and roll, 65536 counts a turn
// whatever the converter's resolution (a 12-bit converter leaves the low 4 bits zero); wraps.
struct ResolverAngles {
  std::array<std::uint16_t, onboard::motor_count> angle{};
  std::uint8_t sync = 0;
};
can::Frame encode_resolver_angles(std::uint8_t node, const ResolverAngles& a);
FrameError decode_resolver_angles(const can::Frame& f, ResolverAngles& a);

// ---- gyro/accelerometer sampler (GYRBUF) -------------------------------------------------------
// IMU_SAMPLE (TPDO1, on SYNC, one frame per sample): the samples taken since the previous SYNC,
// index 0..count-1, of the gyro and the X and Y accelerometers.
struct InertialSample {
  std::uint8_t index = 0;
  std::uint8_t count = 0;  // samples in this major cycle, 1..16
  std::uint8_t sync = 0;
  std::array<std::int16_t, 3> value{};  // gyro, accel x, accel y
};
can::Frame encode_inertial_sample(std::uint8_t node, const InertialSample& s);
FrameError decode_inertial_sample(const can::Frame& f, InertialSample& s);

// ---- navigation (NAVBUF) -----------------------------------------------------------------------
// NAV_FIX (TPDO1, on SYNC): the floor position and heading the node solved from its reflector
// ranges, raw units; x = -32768 says "no fix" (reflectors not in view).
inline constexpr std::int16_t no_fix = -32768;
struct NavFix {
  std::int16_t x = 0;
  std::int16_t y = 0;
  std::int16_t heading = 0;
  std::uint8_t sync = 0;
};
can::Frame encode_nav_fix(std::uint8_t node, const NavFix& n);
FrameError decode_nav_fix(const can::Frame& f, NavFix& n);

// ---- bus load ----------------------------------------------------------------------------------
// A classic CAN data frame's length on the wire in the worst case: SOF, identifier, control, data
// and CRC are bit-stuffed (at worst one stuff bit per 4 bits after the first), then CRC delimiter,
// ACK, EOF and the 3-bit intermission. 8 data bytes: 135 bits (11-bit ID), 160 (29-bit).
int worst_case_bits(std::uint8_t dlc, bool extended = false);

// ---- the project's decoder ---------------------------------------------------------------------
// One frame as its DBC message name and signal values (the same names as config/flatfloor.dbc),
// e.g. "CTR_LOAD CH_A=1 COUNT_A=100"; nullopt for a frame that is not the devices' (or is bad).
std::optional<std::string> describe(const can::Frame& f, const NodeIds& nodes = {});

}  // namespace flatfloor::drivers
