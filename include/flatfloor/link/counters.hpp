#pragma once
// What a receiving link end counts: every frame is either accepted or lands in exactly one of these.

#include <cstdint>

namespace flatfloor::link {

struct LinkCounters {
  std::uint64_t accepted = 0;
  std::uint64_t bad_crc = 0;    // integrity check failed
  std::uint64_t framing = 0;    // COBS violation, odd or too short a block, or header word count
                                // that disagrees with the frame's length
  std::uint64_t oversize = 0;   // more bytes than the largest frame before a delimiter
  std::uint64_t seq_gap = 0;    // frames missing between two accepted ones (a sum, not events)
  std::uint64_t duplicate = 0;  // sequence number not newer than the last accepted: duplicated,
                                // stale (overtaken) or replayed
  std::uint64_t reject = 0;     // intact frame that is not acceptable: unknown type, word count
                                // wrong for its type, a field out of its range, wrong direction

  bool operator==(const LinkCounters&) const = default;

  // Sums the counts of several receivers (a dissector's, a transport's).
  LinkCounters& operator+=(const LinkCounters& b) {
    accepted += b.accepted;
    bad_crc += b.bad_crc;
    framing += b.framing;
    oversize += b.oversize;
    seq_gap += b.seq_gap;
    duplicate += b.duplicate;
    reject += b.reject;
    return *this;
  }
  friend LinkCounters operator+(LinkCounters a, const LinkCounters& b) { return a += b; }
};

}  // namespace flatfloor::link
