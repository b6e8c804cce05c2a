#include "flatfloor/link/receiver.hpp"

namespace flatfloor::link {

std::optional<Received> Receiver::accept(std::span<const std::uint8_t> bytes) {
  const DecodedFrame decoded = decode_frame(bytes);
  if (decoded.error != FrameError::none) {
    count_error(counters_, decoded.error);
    return std::nullopt;
  }
  const Frame& frame = decoded.frame;
  std::optional<Message> message;
  if (travels(direction_, frame.type)) message = decode_message(frame, format_);
  if (!message) {
    ++counters_.reject;
    return std::nullopt;
  }
  // Only the first hello restarts the window (the peer's numbering is unknown until then). After
  // it a hello must be newer like any frame: under reordering a delayed or replayed hello would
  // otherwise reopen the window to commands already accepted.
  if (frame.type == MessageType::hello && !hello_accepted_) {
    sequence_.restart(frame.seq);
    hello_accepted_ = true;
  } else if (!sequence_.accept(frame.seq, counters_)) {
    return std::nullopt;
  }
  ++counters_.accepted;
  return Received{frame, *message};
}

std::optional<FieldError> Sender::prepare(const Message& message, Frame& out) {
  Frame frame;
  if (auto error = encode_message(message, format_, frame)) return error;
  frame.seq = next_seq_++;
  out = frame;
  return std::nullopt;
}

}  // namespace flatfloor::link
