#pragma once
// Sequence numbers: 16 bits, compared with serial-number arithmetic (RFC 1982) so that they wrap.
// A frame is newer than the last accepted one when (seq - last) mod 2^16 is in 1..32767; anything
// else (equal, older, or exactly half the circle away) is a duplicate, stale or replayed frame and is
// rejected. At the 10 Hz major cycle the window spans 54 minutes, far beyond any link delay.

#include <cstdint>
#include <optional>

#include "flatfloor/link/counters.hpp"

namespace flatfloor::link {

class SequenceFilter {
 public:
  // True when seq is newer than the last accepted (or is the first); counts gaps and duplicates.
  bool accept(std::uint16_t seq, LinkCounters& counters);
  // The peer's first hello: its numbering may start anywhere.
  void restart(std::uint16_t seq) { last_ = seq; }
  std::optional<std::uint16_t> last() const { return last_; }

 private:
  std::optional<std::uint16_t> last_;
};

}  // namespace flatfloor::link
