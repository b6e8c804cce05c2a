// libFuzzer: arbitrary bytes on the serial line, through deframing, COBS, frame checks, sequence
// filter and message ranges (the whole receiving path of a serial end).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "flatfloor/link/dissector.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flatfloor::link;
  static std::vector<Frame> accepted;
  for (Profile profile : {Profile::flatfloor, Profile::report}) {
    Dissector dissector(MessageFormat{Scale{}, profile}, 0x100, 0x101);
    accepted.clear();
    dissector.feed_serial(std::span<const std::uint8_t>(data, size), accepted);
    // Whatever is accepted must survive its own re-encoding: the decoder never invents frames.
    for (const Frame& f : accepted) {
      std::array<std::uint8_t, max_frame_bytes> out{};
      const std::size_t n = encode_frame(f, out);
      if (decode_frame(std::span<const std::uint8_t>(out.data(), n)).frame != f) __builtin_trap();
    }
  }
  return 0;
}
