#pragma once
// Frames on a byte stream: 0x00, COBS(frame), 0x00. The leading delimiter ends any garbage that came
// before, so the first good frame after a burst is received; two delimiters in a row are idle line.
// The receiver never trusts a length: it scans for 0x00 and gives up on a block that grows beyond
// the longest legal encoding.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "flatfloor/link/cobs.hpp"
#include "flatfloor/link/counters.hpp"
#include "flatfloor/link/frame.hpp"

namespace flatfloor::link {

inline constexpr std::size_t max_encoded_block = cobs_max_encoded_size(max_frame_bytes);
inline constexpr std::size_t max_serial_bytes = max_encoded_block + 2;

std::size_t encode_serial(const Frame& frame, std::span<std::uint8_t, max_serial_bytes> out);

class SerialDeframer {
 public:
  // Calls on_block(std::span<const std::uint8_t>) with each decoded block (a candidate frame, not
  // yet checked); COBS violations count as framing, over-long blocks as oversize.
  template <class OnBlock>
  void feed(std::span<const std::uint8_t> bytes, LinkCounters& counters, OnBlock&& on_block) {
    for (const std::uint8_t byte : bytes) {
      if (byte != 0) {
        push(byte, counters);
      } else if (auto block = end_block(counters)) {
        on_block(std::span<const std::uint8_t>(*block));
      }
    }
  }

 private:
  void push(std::uint8_t byte, LinkCounters& counters);
  std::optional<std::span<const std::uint8_t>> end_block(LinkCounters& counters);

  std::array<std::uint8_t, max_encoded_block> encoded_{};
  std::array<std::uint8_t, max_encoded_block> decoded_{};
  std::size_t size_ = 0;
  bool overflowed_ = false;
};

}  // namespace flatfloor::link
