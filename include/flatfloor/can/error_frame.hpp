#pragma once
// Decoding of SocketCAN error frames (linux/can/error.h): what the controller reports about the bus.

#include <cstdint>
#include <optional>

#include "flatfloor/can/frame.hpp"

namespace flatfloor::can {

// Error classes of the identifier of an error frame (CAN_ERR_*), for Bus::set_error_mask.
namespace error_class {
inline constexpr std::uint32_t tx_timeout = 0x001;
inline constexpr std::uint32_t lost_arbitration = 0x002;
inline constexpr std::uint32_t controller = 0x004;
inline constexpr std::uint32_t protocol = 0x008;
inline constexpr std::uint32_t transceiver = 0x010;
inline constexpr std::uint32_t no_ack = 0x020;
inline constexpr std::uint32_t bus_off = 0x040;
inline constexpr std::uint32_t bus_error = 0x080;
inline constexpr std::uint32_t restarted = 0x100;
inline constexpr std::uint32_t counters = 0x200;  // data[6], data[7] hold the error counters
inline constexpr std::uint32_t all = 0x1FFFFFFF;
}  // namespace error_class

// The fault confinement state (ISO 11898-1) that an error frame reports.
enum class BusState { active, warning, passive, bus_off };

struct ErrorReport {
  std::uint32_t classes = 0;        // error_class bits present
  BusState state = BusState::active;  // worst state named by the frame
  bool controller_overflow = false;   // controller's receive or transmit buffer overflowed
  bool restarted = false;             // controller left bus-off
  std::optional<std::uint8_t> tx_errors;  // transmit error counter, when the frame carries it
  std::optional<std::uint8_t> rx_errors;  // receive error counter, when the frame carries it
};

// nullopt for a frame that is not an error frame.
std::optional<ErrorReport> decode_error(const Frame& frame);

}  // namespace flatfloor::can
