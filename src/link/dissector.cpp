#include "flatfloor/link/dissector.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <stdexcept>

#include <fmt/format.h>

namespace flatfloor::link {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<std::int64_t> parse_integer(std::string_view text) {
  text = trim(text);
  bool negative = false;
  if (!text.empty() && text.front() == '-') {
    negative = true;
    text.remove_prefix(1);
  }
  int base = 10;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    base = 16;
    text.remove_prefix(2);
  }
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value, base);
  if (text.empty() || error != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return negative ? -value : value;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::optional<std::uint32_t> parse_hex_id(std::string_view text) {
  std::uint32_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (text.empty() || error != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace

std::uint8_t parse_type(std::string_view text) {
  for (MessageType t : {MessageType::hello, MessageType::command, MessageType::stop,
                        MessageType::abort, MessageType::telemetry}) {
    if (text == to_string(t)) return static_cast<std::uint8_t>(t);
  }
  const auto number = parse_integer(text);
  if (!number || *number < 0 || *number > 255) {
    throw std::invalid_argument(fmt::format(
        "--type {}: expected hello, command, stop, abort, telemetry or a number 0..255", text));
  }
  return static_cast<std::uint8_t>(*number);
}

std::vector<std::uint16_t> parse_words(std::string_view text) {
  std::vector<std::uint16_t> words;
  if (trim(text).empty()) return words;
  std::size_t index = 1;
  while (true) {
    const std::size_t comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    const auto value = parse_integer(item);
    if (!value || *value < -32768 || *value > 65535) {
      throw std::invalid_argument(fmt::format(
          "--words: word {} is \"{}\": expected an integer in -32768..65535 (decimal or 0x hex)",
          index, trim(item)));
    }
    words.push_back(static_cast<std::uint16_t>(*value));
    if (words.size() > max_payload_words) {
      throw std::invalid_argument(
          fmt::format("--words: more than {} words, the longest payload", max_payload_words));
    }
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
    ++index;
  }
  return words;
}

Frame raw_frame(std::uint8_t type, std::uint16_t seq, std::span<const std::uint16_t> words) {
  return make_frame(static_cast<MessageType>(type), seq, words);
}

std::string hex_bytes(std::span<const std::uint8_t> bytes) {
  std::string out;
  for (const std::uint8_t b : bytes) {
    if (!out.empty()) out += ' ';
    out += fmt::format("{:02X}", b);
  }
  return out;
}

std::optional<std::vector<std::uint8_t>> parse_hex(std::string_view text) {
  std::vector<std::uint8_t> bytes;
  int high = -1;
  for (const char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    const int d = hex_digit(c);
    if (d < 0) return std::nullopt;
    if (high < 0) {
      high = d;
    } else {
      bytes.push_back(static_cast<std::uint8_t>((high << 4) | d));
      high = -1;
    }
  }
  if (high >= 0) return std::nullopt;
  return bytes;
}

std::string candump_line(const can::Frame& frame, std::string_view interface, double time_s) {
  const std::string id =
      frame.extended ? fmt::format("{:08X}", frame.id) : fmt::format("{:03X}", frame.id);
  if (frame.remote) return fmt::format("({:.6f}) {} {}#R", time_s, interface, id);
  const std::span<const std::uint8_t> data(frame.data.data(), std::min<std::size_t>(frame.dlc, can::max_dlc));
  return fmt::format("({:.6f}) {} {}#{:02X}", time_s, interface, id, fmt::join(data, ""));
}

std::optional<can::Frame> parse_candump_line(std::string_view line) {
  line = trim(line);
  // "(time) interface id#data"
  const std::size_t time_end = line.find(") ");
  if (line.empty() || line.front() != '(' || time_end == std::string_view::npos) return std::nullopt;
  std::string_view rest = trim(line.substr(time_end + 2));
  const std::size_t space = rest.find(' ');
  if (space == std::string_view::npos) return std::nullopt;
  rest = trim(rest.substr(space + 1));
  const std::size_t hash = rest.find('#');
  if (hash == std::string_view::npos) return std::nullopt;
  const std::string_view id_text = rest.substr(0, hash);
  std::string_view data_text = rest.substr(hash + 1);
  const auto id = parse_hex_id(id_text);
  if (!id || (id_text.size() != 3 && id_text.size() != 8)) return std::nullopt;
  can::Frame frame;
  frame.extended = id_text.size() == 8;
  if (*id > (frame.extended ? can::eff_mask : can::sff_mask)) return std::nullopt;
  frame.id = *id;
  // An error frame in candump's log is an 8-digit identifier with CAN_ERR_FLAG: not link data.
  if (!data_text.empty() && (data_text.front() == 'R' || data_text.front() == 'r')) {
    frame.remote = true;
    return frame;
  }
  if (data_text.find('#') != std::string_view::npos) return std::nullopt;  // CAN FD: not classic
  const auto bytes = parse_hex(data_text);
  if (!bytes || bytes->size() > can::max_dlc) return std::nullopt;
  frame.dlc = static_cast<std::uint8_t>(bytes->size());
  std::copy(bytes->begin(), bytes->end(), frame.data.begin());
  return frame;
}

std::string frame_json(const Frame& frame) {
  std::string words;
  for (const std::uint16_t w : frame.payload()) {
    if (!words.empty()) words += ", ";
    words += std::to_string(static_cast<std::int16_t>(w));
  }
  return fmt::format(R"({{"type": "{}", "seq": {}, "words": [{}]}})", to_string(frame.type),
                     frame.seq, words);
}

Dissector::Dissector(MessageFormat format, std::uint32_t uplink_id, std::uint32_t downlink_id)
    : uplink_id_(uplink_id),
      downlink_id_(downlink_id),
      serial_(format, Direction::both),
      uplink_(format, Direction::uplink),
      downlink_(format, Direction::downlink) {}

void Dissector::accept(Receiver& receiver, std::span<const std::uint8_t> bytes,
                       std::vector<Frame>& out) {
  if (auto r = receiver.accept(bytes)) out.push_back(r->frame);
}

void Dissector::feed_serial(std::span<const std::uint8_t> bytes, std::vector<Frame>& accepted) {
  deframer_.feed(bytes, serial_.counters(),
                 [&](std::span<const std::uint8_t> block) { accept(serial_, block, accepted); });
}

void Dissector::feed_candump(std::string_view line, std::vector<Frame>& accepted) {
  if (trim(line).empty()) return;
  const auto frame = parse_candump_line(line);
  if (!frame) {
    ++bad_lines_;
    return;
  }
  const bool up = frame->id == uplink_id_;
  if (frame->remote || (!up && frame->id != downlink_id_)) return;
  IsoTpReceiver& isotp = up ? uplink_isotp_ : downlink_isotp_;
  // A log has no clock worth trusting for N_Cr: reassembly here ignores time.
  const auto event = isotp.on_frame(std::span<const std::uint8_t>(frame->data.data(), frame->dlc),
                                    IsoTpClock::time_point{}, isotp_counters_);
  if (event == IsoTpReceiver::Event::complete) accept(up ? uplink_ : downlink_, isotp.pdu(), accepted);
}

void Dissector::feed_serial_hex(std::string_view line, std::vector<Frame>& accepted) {
  const auto bytes = parse_hex(line);
  if (!bytes) {
    ++bad_lines_;
    return;
  }
  feed_serial(*bytes, accepted);
}

void Dissector::feed_isotp_line(std::string_view line, std::vector<Frame>& accepted) {
  if (trim(line).empty()) return;
  const auto bytes = parse_hex(line);
  if (!bytes) {
    ++bad_lines_;
    return;
  }
  feed_pdu(*bytes, accepted);
}

void Dissector::feed_pdu(std::span<const std::uint8_t> pdu, std::vector<Frame>& accepted) {
  accept(serial_, pdu, accepted);
}

LinkCounters Dissector::link_counters() const {
  LinkCounters sum;
  for (const Receiver* r : {&serial_, &uplink_, &downlink_}) sum += r->counters();
  return sum;
}

std::string Dissector::counters_json(const IsoTpCounters& channel) const {
  const LinkCounters c = link_counters();
  IsoTpCounters i = isotp_counters_;
  i.received += channel.received;
  i.sequence_errors += channel.sequence_errors;
  i.overflows += channel.overflows;
  i.malformed += channel.malformed;
  i.timeouts += channel.timeouts;
  return fmt::format(
      R"({{"counters": {{"accepted": {}, "bad_crc": {}, "framing": {}, "oversize": {}, )"
      R"("seq_gap": {}, "duplicate": {}, "reject": {}, "isotp_received": {}, )"
      R"("isotp_sequence_errors": {}, "isotp_overflows": {}, "isotp_malformed": {}, )"
      R"("isotp_timeouts": {}, "bad_lines": {}}}}})",
      c.accepted, c.bad_crc, c.framing, c.oversize, c.seq_gap, c.duplicate, c.reject, i.received,
      i.sequence_errors, i.overflows, i.malformed, i.timeouts, bad_lines_);
}

}  // namespace flatfloor::link
