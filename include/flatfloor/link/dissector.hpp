#pragma once
// The protocol's dissector and generator, behind build/bin/flatfloor-link: frames from words given
// by a person or a script, and frames out of captures (raw serial bytes, candump logs, isotprecv
// output) as JSON, with every counter. Text in, text out; no device access here.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "flatfloor/can/frame.hpp"
#include "flatfloor/link/counters.hpp"
#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/isotp.hpp"
#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"

namespace flatfloor::link {

// "command", "telemetry", ... or a number 0..255 (to generate frames of unknown types on purpose).
// Throws std::invalid_argument saying what was expected.
std::uint8_t parse_type(std::string_view text);
// "W1,W2,...": each a decimal or 0x-hex integer in -32768..65535, at most max_payload_words.
std::vector<std::uint16_t> parse_words(std::string_view text);

// A frame from raw words: the generator does not check that the words suit the type, so that it can
// make frames a receiver must reject.
Frame raw_frame(std::uint8_t type, std::uint16_t seq, std::span<const std::uint16_t> words);

std::string hex_bytes(std::span<const std::uint8_t> bytes);  // "00 03 10 ..."
// Bytes from hex text: pairs of hex digits, whitespace ignored; nullopt on anything else.
std::optional<std::vector<std::uint8_t>> parse_hex(std::string_view text);

// candump's log format (candump -L): "(0.000000) vcan0 100#1016..."; 3 hex digits for an 11-bit
// identifier, 8 for a 29-bit one, R for a remote frame.
std::string candump_line(const can::Frame& frame, std::string_view interface, double time_s);
std::optional<can::Frame> parse_candump_line(std::string_view line);

// {"type": "command", "seq": 42, "words": [5000, ...]}; words as the signed 16-bit integers of the
// report's listings.
std::string frame_json(const Frame& frame);

// Accepts frames from captures and prints what it accepted. Sequence numbers are checked per
// direction (serial: one stream; CAN: one per identifier).
class Dissector {
 public:
  Dissector(MessageFormat format, std::uint32_t uplink_id, std::uint32_t downlink_id);

  // Raw serial bytes (COBS-delimited frames).
  void feed_serial(std::span<const std::uint8_t> bytes, std::vector<Frame>& accepted);
  // One line of a candump log; lines on other identifiers are ignored, unreadable ones counted.
  void feed_candump(std::string_view line, std::vector<Frame>& accepted);
  // One line of hex bytes of the serial stream; a line that is not hex is counted as bad.
  void feed_serial_hex(std::string_view line, std::vector<Frame>& accepted);
  // One line of hex bytes, one reassembled PDU (isotprecv's output).
  void feed_isotp_line(std::string_view line, std::vector<Frame>& accepted);
  // One reassembled PDU, from a live ISO-TP channel.
  void feed_pdu(std::span<const std::uint8_t> pdu, std::vector<Frame>& accepted);

  // {"counters": {...}}: the link counters summed over the directions, ISO-TP's (plus a live
  // channel's, when given), and bad lines.
  std::string counters_json(const IsoTpCounters& channel = {}) const;
  LinkCounters link_counters() const;

 private:
  void accept(Receiver& receiver, std::span<const std::uint8_t> bytes, std::vector<Frame>& out);

  std::uint32_t uplink_id_;
  std::uint32_t downlink_id_;
  Receiver serial_;
  Receiver uplink_;
  Receiver downlink_;
  SerialDeframer deframer_;
  IsoTpReceiver uplink_isotp_;
  IsoTpReceiver downlink_isotp_;
  IsoTpCounters isotp_counters_;
  std::uint64_t bad_lines_ = 0;
};

}  // namespace flatfloor::link
