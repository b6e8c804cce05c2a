#pragma once
// A receiving link end: frame checks, the direction, the sequence filter and the message's ranges,
// with every frame counted exactly once in LinkCounters.

#include <cstdint>
#include <optional>
#include <span>

#include "flatfloor/link/counters.hpp"
#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/messages.hpp"
#include "flatfloor/link/sequence.hpp"

namespace flatfloor::link {

struct Received {
  Frame frame;
  Message message;
};

class Receiver {
 public:
  Receiver(MessageFormat format, Direction direction) : format_(format), direction_(direction) {}

  // One candidate frame (after serial deframing or ISO-TP reassembly). The first hello sets the
  // sequence window to its number; every later frame, hellos included, must be newer.
  std::optional<Received> accept(std::span<const std::uint8_t> bytes);

  LinkCounters& counters() { return counters_; }
  const LinkCounters& counters() const { return counters_; }

 private:
  MessageFormat format_;
  Direction direction_;
  SequenceFilter sequence_;
  bool hello_accepted_ = false;
  LinkCounters counters_;
};

// The sending end's numbering: each frame gets the next sequence number.
class Sender {
 public:
  explicit Sender(MessageFormat format, std::uint16_t first_seq = 0)
      : format_(format), next_seq_(first_seq) {}
  // On success out holds the numbered frame and the number is used up.
  std::optional<FieldError> prepare(const Message& message, Frame& out);

 private:
  MessageFormat format_;
  std::uint16_t next_seq_;
};

}  // namespace flatfloor::link
