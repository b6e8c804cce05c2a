#include "flatfloor/link/cobs.hpp"

namespace flatfloor::link {

std::size_t cobs_encode(std::span<const std::uint8_t> in, std::span<std::uint8_t> out) {
  std::size_t code_at = 0;  // where the current run's code byte goes
  std::size_t w = 1;
  std::uint8_t code = 1;
  for (const std::uint8_t byte : in) {
    if (byte != 0) {
      out[w++] = byte;
      ++code;
    }
    if (byte == 0 || code == 0xFF) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    }
  }
  out[code_at] = code;
  return w;
}

std::optional<std::size_t> cobs_decode(std::span<const std::uint8_t> in,
                                       std::span<std::uint8_t> out) {
  std::size_t r = 0;
  std::size_t w = 0;
  while (r < in.size()) {
    const std::uint8_t code = in[r++];
    const std::size_t run = static_cast<std::size_t>(code) - 1;
    if (code == 0 || run > in.size() - r || run > out.size() - w) return std::nullopt;
    for (std::size_t i = 0; i < run; ++i) {
      if (in[r] == 0) return std::nullopt;
      out[w++] = in[r++];
    }
    // A run shorter than 254 stands for a zero, except the implicit one after the last run.
    if (code != 0xFF && r < in.size()) {
      if (w == out.size()) return std::nullopt;
      out[w++] = 0;
    }
  }
  return w;
}

}  // namespace flatfloor::link
