#pragma once
// A classic CAN frame (8-byte payload) and SocketCAN's receive-filter rule, shared by every Bus.

#include <array>
#include <chrono>
#include <cstdint>

namespace flatfloor::can {

// Flag bits and masks of a SocketCAN can_id (linux/can.h), repeated here so that hosts and tests
// without kernel CAN headers use the same filter arithmetic as the kernel.
inline constexpr std::uint32_t eff_flag = 0x80000000U;  // 29-bit identifier
inline constexpr std::uint32_t rtr_flag = 0x40000000U;  // remote transmission request
inline constexpr std::uint32_t err_flag = 0x20000000U;  // error frame
inline constexpr std::uint32_t sff_mask = 0x000007FFU;
inline constexpr std::uint32_t eff_mask = 0x1FFFFFFFU;
inline constexpr std::uint32_t inv_filter = 0x20000000U;  // in a filter id: match the complement
inline constexpr std::size_t max_dlc = 8;

struct Frame {
  // 11-bit or 29-bit identifier (without flags); for an error frame, the CAN_ERR_* class bits.
  std::uint32_t id = 0;
  bool extended = false;
  bool remote = false;
  bool error = false;
  std::uint8_t dlc = 0;
  std::array<std::uint8_t, max_dlc> data{};
  // Receive time since the epoch of the bus's clock (SocketCAN: CLOCK_REALTIME); zero when sent.
  std::chrono::nanoseconds timestamp{0};

  bool operator==(const Frame& other) const;
};

// The frame's identifier in SocketCAN's can_id layout (identifier plus EFF/RTR/ERR flags).
std::uint32_t raw_id(const Frame& frame);

// One receive filter, as struct can_filter: a frame passes when
// (raw_id & mask) == (id & mask), or the opposite when id carries inv_filter. The EFF and RTR bits
// take part in the comparison only when the mask includes them, so {0x123, sff_mask} passes both
// the 11-bit 0x123 and the 29-bit 0x00000123, and only {0x123, eff_flag | rtr_flag | sff_mask}
// restricts it to 11-bit data frames.
struct Filter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

bool matches(const Filter& filter, const Frame& frame);

}  // namespace flatfloor::can
