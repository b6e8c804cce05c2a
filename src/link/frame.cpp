#include "flatfloor/link/frame.hpp"

#include <algorithm>

#include "flatfloor/link/crc32c.hpp"

namespace flatfloor::link {
namespace {

void put_word(std::span<std::uint8_t> out, std::size_t index, std::uint16_t word) {
  out[2 * index] = static_cast<std::uint8_t>(word >> 8);
  out[2 * index + 1] = static_cast<std::uint8_t>(word & 0xFFU);
}

std::uint16_t get_word(std::span<const std::uint8_t> in, std::size_t index) {
  return static_cast<std::uint16_t>((in[2 * index] << 8) | in[2 * index + 1]);
}

}  // namespace

std::optional<std::size_t> payload_words(std::uint8_t type) {
  switch (static_cast<MessageType>(type)) {
    case MessageType::hello: return 7;
    case MessageType::command: return 7;
    case MessageType::stop: return 0;
    case MessageType::abort: return 0;
    case MessageType::telemetry: return 20;
  }
  return std::nullopt;
}

bool Frame::operator==(const Frame& other) const {
  return type == other.type && seq == other.seq && word_count == other.word_count &&
         std::equal(words.begin(), words.begin() + word_count, other.words.begin());
}

Frame make_frame(MessageType type, std::uint16_t seq, std::span<const std::uint16_t> payload) {
  Frame frame;
  frame.type = type;
  frame.seq = seq;
  frame.word_count = static_cast<std::uint8_t>(std::min(payload.size(), max_payload_words));
  std::copy_n(payload.begin(), frame.word_count, frame.words.begin());
  return frame;
}

std::size_t encode_frame(const Frame& frame, std::span<std::uint8_t, max_frame_bytes> out) {
  const std::size_t n = std::min<std::size_t>(frame.word_count, max_payload_words);
  put_word(out, 0, static_cast<std::uint16_t>((static_cast<unsigned>(frame.type) << 8) | n));
  put_word(out, 1, frame.seq);
  for (std::size_t i = 0; i < n; ++i) put_word(out, header_words + i, frame.words[i]);
  const std::size_t checked = 2 * (header_words + n);
  const std::uint32_t crc = crc32c(std::span<const std::uint8_t>(out.data(), checked));
  put_word(out, header_words + n, static_cast<std::uint16_t>(crc >> 16));
  put_word(out, header_words + n + 1, static_cast<std::uint16_t>(crc & 0xFFFFU));
  return checked + 2 * crc_words;
}

DecodedFrame decode_frame(std::span<const std::uint8_t> bytes) {
  DecodedFrame result;
  if (bytes.size() > max_frame_bytes) {
    result.error = FrameError::oversize;
    return result;
  }
  if (bytes.size() < min_frame_bytes || bytes.size() % 2 != 0) {
    result.error = FrameError::framing;
    return result;
  }
  const std::size_t words = bytes.size() / 2;
  const std::size_t n = words - header_words - crc_words;
  const std::uint32_t received = (static_cast<std::uint32_t>(get_word(bytes, words - 2)) << 16) |
                                 get_word(bytes, words - 1);
  if (crc32c(bytes.first(bytes.size() - 2 * crc_words)) != received) {
    result.error = FrameError::bad_crc;
    return result;
  }
  const std::uint16_t head = get_word(bytes, 0);
  const auto type = static_cast<std::uint8_t>(head >> 8);
  if ((head & 0xFFU) != n) {
    result.error = FrameError::framing;
    return result;
  }
  const std::optional<std::size_t> expected = payload_words(type);
  if (!expected) {
    result.error = FrameError::unknown_type;
    return result;
  }
  if (*expected != n) {
    result.error = FrameError::wrong_word_count;
    return result;
  }
  result.frame.type = static_cast<MessageType>(type);
  result.frame.seq = get_word(bytes, 1);
  result.frame.word_count = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) result.frame.words[i] = get_word(bytes, header_words + i);
  return result;
}

void count_error(LinkCounters& counters, FrameError error) {
  switch (error) {
    case FrameError::none: break;
    case FrameError::framing: ++counters.framing; break;
    case FrameError::oversize: ++counters.oversize; break;
    case FrameError::bad_crc: ++counters.bad_crc; break;
    case FrameError::unknown_type:
    case FrameError::wrong_word_count: ++counters.reject; break;
  }
}

}  // namespace flatfloor::link
