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
  if (frame.type == MessageType::hello) {
    sequence_.restart(frame.seq);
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
