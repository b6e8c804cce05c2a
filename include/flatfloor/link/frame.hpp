#pragma once
// The frame: a sequence of 16-bit words, big-endian on the wire (most significant byte first).
//
//   word 0        message type (high byte) | payload word count (low byte)
//   word 1        sequence number
//   words 2..n+1  payload, n words
//   words n+2..3  CRC-32C over bytes 0..2n+3, high word first
//
// docs/protocol.md shows every message byte by byte. The codec never allocates: frames live in
// fixed arrays and callers pass the output buffers.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "flatfloor/link/counters.hpp"

namespace flatfloor::link {

enum class MessageType : std::uint8_t {
  hello = 0x01,      // both directions: the start-up check of the shared configuration
  command = 0x10,    // up: the 7-word command string of report ch. 3.1
  stop = 0x11,       // up: finish the run (the report's exit from the major-cycle loop)
  abort = 0x12,      // up: stop at once, actuators safe
  telemetry = 0x20,  // down: XMIT's six words plus the executive's status
};

inline constexpr std::size_t header_words = 2;
inline constexpr std::size_t crc_words = 2;
// Room for the largest message (telemetry, 20 words) with space to grow; a longer frame is an
// error, and the serial receiver gives up on a block after max_frame_bytes without waiting for it.
inline constexpr std::size_t max_payload_words = 32;
inline constexpr std::size_t max_frame_words = header_words + max_payload_words + crc_words;
inline constexpr std::size_t max_frame_bytes = 2 * max_frame_words;
inline constexpr std::size_t min_frame_bytes = 2 * (header_words + crc_words);

// The payload length each type must have; nullopt for an unknown type.
std::optional<std::size_t> payload_words(std::uint8_t type);

struct Frame {
  MessageType type = MessageType::hello;
  std::uint16_t seq = 0;
  std::uint8_t word_count = 0;
  std::array<std::uint16_t, max_payload_words> words{};

  std::span<const std::uint16_t> payload() const { return {words.data(), word_count}; }
  bool operator==(const Frame& other) const;
};

// A frame of the given type and payload; the payload's length must not exceed max_payload_words.
Frame make_frame(MessageType type, std::uint16_t seq, std::span<const std::uint16_t> payload);

// Writes the frame's bytes; returns their number (2 * (word_count + 4)).
std::size_t encode_frame(const Frame& frame, std::span<std::uint8_t, max_frame_bytes> out);

enum class FrameError {
  none,
  framing,         // not a whole number of words, shorter than header + CRC, or count != length
  oversize,        // longer than max_frame_bytes
  bad_crc,
  unknown_type,
  wrong_word_count,  // count agrees with the length but not with the type
};

struct DecodedFrame {
  FrameError error = FrameError::none;
  Frame frame;
};

// Checks, in this order, length, CRC, header count against length, type, count against type: the
// CRC comes before any header field is believed.
DecodedFrame decode_frame(std::span<const std::uint8_t> bytes);

// Adds one frame's fate to the counters (none counts nothing: acceptance is decided later).
void count_error(LinkCounters& counters, FrameError error);

}  // namespace flatfloor::link
