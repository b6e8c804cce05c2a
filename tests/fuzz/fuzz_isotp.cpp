// libFuzzer: a sequence of CAN frames into the ISO-TP reassembler and on into the link receiver.
// Input layout: repeated [header byte, payload bytes]; the header's low nibble is the DLC (capped at
// 8), its high nibble the time since the previous frame in units of 10 ms (for N_Cr).
#include <cstddef>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "flatfloor/link/dissector.hpp"
#include "flatfloor/link/isotp.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flatfloor::link;
  IsoTpReceiver receiver(static_cast<std::uint8_t>(size % 4));
  IsoTpCounters counters;
  Dissector dissector(MessageFormat{}, 0x100, 0x101);
  std::vector<Frame> accepted;
  IsoTpClock::time_point now{};
  std::size_t i = 0;
  while (i < size) {
    const std::uint8_t header = data[i++];
    now += std::chrono::milliseconds(10 * (header >> 4));
    receiver.expire(now, std::chrono::milliseconds(50), counters);
    const std::size_t length = std::min<std::size_t>(header & 0x0FU, 8);
    const std::size_t n = std::min(length, size - i);
    const auto event = receiver.on_frame(std::span<const std::uint8_t>(data + i, n), now, counters);
    if (event == IsoTpReceiver::Event::complete) {
      if (receiver.pdu().size() > isotp_max_pdu) __builtin_trap();
      dissector.feed_pdu(receiver.pdu(), accepted);
    }
    i += n;
  }
  return 0;
}
