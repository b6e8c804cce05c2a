// libFuzzer: text as a candump log, line by line, into the CAN dissector.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "flatfloor/link/dissector.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace flatfloor::link;
  Dissector dissector(MessageFormat{}, 0x100, 0x101);
  std::vector<Frame> accepted;
  std::string_view text(reinterpret_cast<const char*>(data), size);
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    dissector.feed_candump(text.substr(0, end), accepted);
    if (const auto frame = parse_candump_line(text.substr(0, end))) {
      // What parses must print back to a line that parses to the same frame.
      if (*parse_candump_line(candump_line(*frame, "vcan0", 0.0)) != *frame) __builtin_trap();
    }
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return 0;
}
