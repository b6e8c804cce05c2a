#include "flatfloor/link/sequence.hpp"

namespace flatfloor::link {

bool SequenceFilter::accept(std::uint16_t seq, LinkCounters& counters) {
  if (last_) {
    const auto ahead = static_cast<std::uint16_t>(seq - *last_);
    if (ahead == 0 || ahead >= 0x8000U) {
      ++counters.duplicate;
      return false;
    }
    counters.seq_gap += ahead - 1U;
  }
  last_ = seq;
  return true;
}

}  // namespace flatfloor::link
