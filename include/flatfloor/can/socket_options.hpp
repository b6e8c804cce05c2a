#pragma once
// The SocketCAN socket options a kernel or an emulator may lack, and what the bus does without
// each (docs/can.md, "Missing socket options"). qemu-user 7.2 (Debian 12's qemu-aarch64, which
// runs the vehicle's build) passes none of SO_RXQ_OVFL, SO_TIMESTAMPNS, CAN_RAW_FILTER and
// CAN_RAW_ERR_FILTER through. None of them is what keeps the vehicle safe, so a missing one is
// said and reported, not fatal; any other refusal still stops the bus from opening. The decisions
// take the setsockopt as a function, so that they are tested on a host without kernel CAN.

#include <sys/socket.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace flatfloor::can {

// One setsockopt(level, name, value, size) on the bus's socket: 0, or the errno it failed with.
using SetOption = std::function<int(int level, int name, const void* value, socklen_t size)>;

struct MissingOption {
  std::string option;  // e.g. "SO_RXQ_OVFL"
  std::string reason;  // the system's words, e.g. "Protocol not available"
  std::string cost;    // what the bus cannot do without it
};

// How received frames are stamped.
enum class ReceiveTime { nanoseconds, microseconds, none };

struct ReceiveOptions {
  bool drops_counted = true;  // SO_RXQ_OVFL: rx_dropped counts frames lost in the receive queue
  ReceiveTime time = ReceiveTime::nanoseconds;
  std::vector<MissingOption> missing;
};

// True when `error` (an errno) says the option itself is unknown to this kernel or emulator, as
// opposed to a refusal of this socket or value.
bool option_unknown(int error);

// Sets one option. nullopt when set; the MissingOption (with `cost`) when the option is unknown;
// throws std::system_error naming the interface and the option for any other refusal.
std::optional<MissingOption> set_optional(const SetOption& set, int level, int name,
                                          const void* value, socklen_t size, const char* option,
                                          const char* cost, const std::string& interface);

// The options a SocketCanBus sets at open: SO_RXQ_OVFL, and SO_TIMESTAMPNS or, without it,
// SO_TIMESTAMP (microseconds). Throws as set_optional does.
ReceiveOptions set_receive_options(const SetOption& set, const std::string& interface);

// "SocketCAN vcan0: SO_RXQ_OVFL not available (Protocol not available): <cost>"
std::string describe(const MissingOption& missing, const std::string& interface);

}  // namespace flatfloor::can
