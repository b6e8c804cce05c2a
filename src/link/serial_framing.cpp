#include "flatfloor/link/serial_framing.hpp"

namespace flatfloor::link {

std::size_t encode_serial(const Frame& frame, std::span<std::uint8_t, max_serial_bytes> out) {
  std::array<std::uint8_t, max_frame_bytes> bytes{};
  const std::size_t n = encode_frame(frame, bytes);
  out[0] = 0;
  const std::size_t encoded =
      cobs_encode(std::span<const std::uint8_t>(bytes.data(), n), out.subspan(1, max_encoded_block));
  out[1 + encoded] = 0;
  return encoded + 2;
}

void SerialDeframer::push(std::uint8_t byte, LinkCounters& counters) {
  if (overflowed_) return;
  if (size_ == encoded_.size()) {
    // Counted once per block; the rest of it is skipped up to the next delimiter.
    ++counters.oversize;
    overflowed_ = true;
    return;
  }
  encoded_[size_++] = byte;
}

std::optional<std::span<const std::uint8_t>> SerialDeframer::end_block(LinkCounters& counters) {
  const std::size_t size = size_;
  const bool overflowed = overflowed_;
  size_ = 0;
  overflowed_ = false;
  if (overflowed || size == 0) return std::nullopt;
  const auto decoded =
      cobs_decode(std::span<const std::uint8_t>(encoded_.data(), size), decoded_);
  if (!decoded) {
    ++counters.framing;
    return std::nullopt;
  }
  return std::span<const std::uint8_t>(decoded_.data(), *decoded);
}

}  // namespace flatfloor::link
