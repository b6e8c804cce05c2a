#include "flatfloor/link/messages.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string_view>

#include <fmt/format.h>

namespace flatfloor::link {
namespace {

constexpr std::size_t pose_words = 6;
constexpr std::array<const char*, pose_words> pose_names = {"yaw", "x", "y", "z", "pitch", "roll"};

// Words 2..4 (x, y, z) are lengths, the others angles (CMDFIX and XMIT: K > 1 and K < 5).
bool is_length(std::size_t index) { return index >= 1 && index <= 3; }

double factor(std::size_t index, const Scale& scale) {
  return is_length(index) ? scale.ul : scale.ua;
}

std::array<double, pose_words> pose_of(const Command& c) {
  return {c.yaw, c.x, c.y, c.z, c.pitch, c.roll};
}
std::array<double, pose_words> pose_of(const Telemetry& t) {
  return {t.yaw, t.x, t.y, t.z, t.pitch, t.roll};
}

template <class T>
void set_pose(T& target, const std::array<double, pose_words>& pose) {
  target.yaw = pose[0];
  target.x = pose[1];
  target.y = pose[2];
  target.z = pose[3];
  target.pitch = pose[4];
  target.roll = pose[5];
}

// (-pi, pi]: remainder gives [-pi, pi], and -pi belongs to the other end.
double wrap_angle(double angle) {
  const double wrapped = std::remainder(angle, 2.0 * std::numbers::pi);
  return wrapped == -std::numbers::pi ? std::numbers::pi : wrapped;
}

// The value as a word, before any range check: wrapped if a position angle, scaled, rounded half
// away from zero (JFIX).
double scaled(double value, std::size_t index, bool position, const Scale& scale) {
  const double v = position && !is_length(index) ? wrap_angle(value) : value;
  return std::round(v * factor(index, scale));
}

// ACE firing times travel in ms (the down counters resolve 0.1 ms, a firing lasts seconds).
constexpr double ace_words_per_second = 1000.0;
constexpr std::size_t ace_words = 3;  // yaw, x, y

bool fits(double word) { return std::isfinite(word) && word >= -32768.0 && word <= 32767.0; }

std::uint16_t as_word(std::int32_t value) { return static_cast<std::uint16_t>(value); }
std::int16_t as_signed(std::uint16_t word) { return static_cast<std::int16_t>(word); }

void set_payload(Frame& out, MessageType type, std::span<const std::uint16_t> words) {
  const std::uint16_t seq = out.seq;
  out = make_frame(type, seq, words);
}

// An ACE firing: words 1-3 the firing times in ms, words 4-6 zero, word 7 = 2.
std::optional<FieldError> encode_ace(const Command& command, const MessageFormat& format,
                                     Frame& out) {
  const auto pose = pose_of(command);
  std::array<std::uint16_t, 7> words{};
  for (std::size_t k = 0; k < pose_words; ++k) {
    const double word = std::round(pose[k] * ace_words_per_second);
    if (k >= ace_words && pose[k] != 0.0)
      return FieldError{fmt::format("ACE command word {} ({}) = {}: expected 0 (an ACE firing "
                                    "has yaw, x and y firing times only)",
                                    k + 1, pose_names[k], pose[k])};
    if (!fits(word))
      return FieldError{fmt::format("ACE command word {} ({} firing time) = {} s does not fit a "
                                    "16-bit word of ms: expected -32.768..32.767 s",
                                    k + 1, pose_names[k], pose[k])};
    words[k] = as_word(static_cast<std::int32_t>(word));
  }
  words[6] = static_cast<std::uint16_t>(CommandMode::ace);
  if (format.profile == Profile::report && as_signed(words[1]) <= report_sentinel &&
      as_signed(words[2]) <= report_sentinel) {
    return FieldError{fmt::format(
        "ACE command x = {} s, y = {} s: words 2 and 3 both <= {} would be read as the report "
        "profile's stop sentinel", command.x, command.y, report_sentinel)};
  }
  set_payload(out, MessageType::command, words);
  return std::nullopt;
}

std::optional<FieldError> encode_command(const Command& command, const MessageFormat& format,
                                         Frame& out) {
  if (command.mode == CommandMode::ace) return encode_ace(command, format, out);
  const bool position = command.mode == CommandMode::position;
  const auto pose = pose_of(command);
  std::array<std::uint16_t, 7> words{};
  for (std::size_t k = 0; k < pose_words; ++k) {
    const double word = scaled(pose[k], k, position, format.scale);
    if (!fits(word)) {
      const double limit = 32767.0 / factor(k, format.scale);
      return FieldError{fmt::format(
          "command word {} ({}{}) = {} {} does not fit a 16-bit word at {} = {}: expected "
          "{:.4f}..{:.4f}",
          k + 1, pose_names[k], position ? "" : " rate", pose[k],
          is_length(k) ? (position ? "m" : "m/s") : (position ? "rad" : "rad/s"),
          is_length(k) ? "UL" : "UA", factor(k, format.scale), -32768.0 / factor(k, format.scale),
          limit)};
    }
    words[k] = as_word(static_cast<std::int32_t>(word));
  }
  words[6] = position ? 1 : 0;
  if (format.profile == Profile::report && as_signed(words[1]) <= report_sentinel &&
      as_signed(words[2]) <= report_sentinel) {
    return FieldError{fmt::format(
        "command x = {} m, y = {} m: words 2 and 3 both <= {} would be read as the report "
        "profile's stop sentinel; use the flatfloor profile for this position",
        command.x, command.y, report_sentinel)};
  }
  set_payload(out, MessageType::command, words);
  return std::nullopt;
}

void encode_report_stop(Frame& out) {
  std::array<std::uint16_t, 7> words{};
  words.fill(as_word(report_sentinel));
  words[6] = 1;
  set_payload(out, MessageType::command, words);
}

void encode_telemetry(const Telemetry& t, const MessageFormat& format, Frame& out) {
  std::array<std::uint16_t, 20> words{};
  std::uint16_t saturated = 0;
  const auto pose = pose_of(t);
  for (std::size_t k = 0; k < pose_words; ++k) {
    std::int32_t word = report_sentinel;
    if (t.flag != ExecutiveFlag::hardware_failure) {
      const double w = scaled(pose[k], k, true, format.scale);
      if (!fits(w)) saturated = static_cast<std::uint16_t>(saturated | (1U << k));
      // NaN (a failed sensor) saturates to 0 rather than to a limit: it has no side to clip to.
      word = std::isnan(w) ? 0 : static_cast<std::int32_t>(std::clamp(w, -32768.0, 32767.0));
    }
    words[k] = as_word(word);
  }
  words[6] = as_word(static_cast<std::int16_t>(t.flag));
  words[7] = static_cast<std::uint16_t>(t.major_cycle >> 16);
  words[8] = static_cast<std::uint16_t>(t.major_cycle & 0xFFFFU);
  words[9] = t.overruns;
  words[10] = saturated;
  const LinkCounters& c = t.uplink;
  const std::array<std::uint64_t, 7> counts = {c.accepted, c.bad_crc,   c.framing, c.oversize,
                                               c.seq_gap,  c.duplicate, c.reject};
  for (std::size_t i = 0; i < counts.size(); ++i) {
    words[11 + i] = static_cast<std::uint16_t>(counts[i] & 0xFFFFU);
  }
  words[18] = t.limited;
  words[19] = static_cast<std::uint16_t>(t.hold);
  set_payload(out, MessageType::telemetry, words);
}

void encode_hello(const Hello& h, Frame& out) {
  const std::array<std::uint16_t, 7> words = {
      h.version,           static_cast<std::uint16_t>(h.role), h.scale.ul, h.scale.ua,
      h.major_cycle_ms,    static_cast<std::uint16_t>(h.mode),
      static_cast<std::uint16_t>(h.profile)};
  set_payload(out, MessageType::hello, words);
}

std::array<double, pose_words> decode_pose(std::span<const std::uint16_t> words,
                                           const Scale& scale) {
  std::array<double, pose_words> pose{};
  for (std::size_t k = 0; k < pose_words; ++k) pose[k] = as_signed(words[k]) / factor(k, scale);
  return pose;
}

bool all_sentinel(std::span<const std::uint16_t> words) {
  for (std::size_t k = 0; k < pose_words; ++k) {
    if (as_signed(words[k]) != report_sentinel) return false;
  }
  return true;
}

std::optional<Message> decode_command(std::span<const std::uint16_t> w,
                                      const MessageFormat& format) {
  if (format.profile == Profile::report && as_signed(w[1]) <= report_sentinel &&
      as_signed(w[2]) <= report_sentinel) {
    return Stop{};
  }
  if (w[6] == static_cast<std::uint16_t>(CommandMode::ace)) {
    std::array<double, pose_words> pose{};
    for (std::size_t k = 0; k < pose_words; ++k) {
      if (k >= ace_words && w[k] != 0) return std::nullopt;
      pose[k] = as_signed(w[k]) / ace_words_per_second;
    }
    Command command;
    set_pose(command, pose);
    command.mode = CommandMode::ace;
    return command;
  }
  if (w[6] > 1) return std::nullopt;
  Command command;
  set_pose(command, decode_pose(w, format.scale));
  command.mode = w[6] == 1 ? CommandMode::position : CommandMode::rate;
  return command;
}

std::optional<Message> decode_telemetry(std::span<const std::uint16_t> w,
                                        const MessageFormat& format) {
  const std::int16_t flag = as_signed(w[6]);
  if (flag < -1 || flag > 1) return std::nullopt;
  Telemetry t;
  t.flag = static_cast<ExecutiveFlag>(flag);
  if (t.flag == ExecutiveFlag::hardware_failure && !all_sentinel(w)) return std::nullopt;
  if (format.profile == Profile::report && all_sentinel(w)) {
    t.flag = ExecutiveFlag::hardware_failure;
  }
  set_pose(t, decode_pose(w, format.scale));
  t.major_cycle = (static_cast<std::uint32_t>(w[7]) << 16) | w[8];
  t.overruns = w[9];
  t.saturated = w[10];
  if ((t.saturated & ~0x3FU) != 0) return std::nullopt;
  t.uplink = LinkCounters{w[11], w[12], w[13], w[14], w[15], w[16], w[17]};
  t.limited = w[18];
  if ((t.limited & ~(z_clamped | pitch_clamped | jets_failed)) != 0) return std::nullopt;
  if (w[19] > static_cast<std::uint16_t>(HoldCause::jets_failed)) return std::nullopt;
  t.hold = static_cast<HoldCause>(w[19]);
  return t;
}

std::optional<Message> decode_hello(std::span<const std::uint16_t> w) {
  if (w[1] > 1 || w[2] == 0 || w[3] == 0 || w[4] == 0 || w[5] > 1 || w[6] > 1) return std::nullopt;
  Hello h;
  h.version = w[0];
  h.role = static_cast<Role>(w[1]);
  h.scale = Scale{w[2], w[3]};
  h.major_cycle_ms = w[4];
  h.mode = static_cast<CommandMode>(w[5]);
  h.profile = static_cast<Profile>(w[6]);
  return h;
}

std::string_view to_string(CommandMode mode) {
  switch (mode) {
    case CommandMode::position: return "position";
    case CommandMode::rate: return "rate";
    case CommandMode::ace: return "ace";
  }
  return "?";
}
std::string_view to_string(Profile profile) {
  return profile == Profile::report ? "report" : "flatfloor";
}

}  // namespace

bool travels(Direction direction, MessageType type) {
  switch (type) {
    case MessageType::hello: return true;
    case MessageType::command:
    case MessageType::stop:
    case MessageType::abort: return direction != Direction::downlink;
    case MessageType::telemetry: return direction != Direction::uplink;
  }
  return false;
}

std::optional<FieldError> encode_message(const Message& message, const MessageFormat& format,
                                         Frame& out) {
  if (const auto* command = std::get_if<Command>(&message)) {
    return encode_command(*command, format, out);
  }
  if (const auto* telemetry = std::get_if<Telemetry>(&message)) {
    encode_telemetry(*telemetry, format, out);
  } else if (const auto* hello = std::get_if<Hello>(&message)) {
    encode_hello(*hello, out);
  } else if (format.profile == Profile::report) {
    encode_report_stop(out);
  } else {
    set_payload(out, std::holds_alternative<Stop>(message) ? MessageType::stop : MessageType::abort,
                {});
  }
  return std::nullopt;
}

std::optional<Message> decode_message(const Frame& frame, const MessageFormat& format) {
  const auto w = frame.payload();
  if (payload_words(static_cast<std::uint8_t>(frame.type)) != w.size()) return std::nullopt;
  switch (frame.type) {
    case MessageType::hello: return decode_hello(w);
    case MessageType::command: return decode_command(w, format);
    case MessageType::stop: return Stop{};
    case MessageType::abort: return Abort{};
    case MessageType::telemetry: return decode_telemetry(w, format);
  }
  return std::nullopt;
}

std::optional<std::string> hello_mismatch(const Hello& local, const Hello& peer) {
  const auto differs = [&](const char* what, auto mine, auto theirs) -> std::optional<std::string> {
    if (mine == theirs) return std::nullopt;
    return fmt::format("{} differs: {} (this end) has {}, {} (peer) has {}", what,
                       to_string(local.role), mine, to_string(peer.role), theirs);
  };
  if (local.role == peer.role) {
    return fmt::format("both ends claim the role {}: one end must be mainframe, the other TOM-B",
                       to_string(local.role));
  }
  if (auto d = differs("protocol version", local.version, peer.version)) return d;
  if (auto d = differs("UL (words per metre)", local.scale.ul, peer.scale.ul)) return d;
  if (auto d = differs("UA (words per radian)", local.scale.ua, peer.scale.ua)) return d;
  if (auto d = differs("major cycle (ms)", local.major_cycle_ms, peer.major_cycle_ms)) return d;
  if (auto d = differs("command mode", to_string(local.mode), to_string(peer.mode))) return d;
  return differs("profile", to_string(local.profile), to_string(peer.profile));
}

const char* to_string(MessageType type) {
  switch (type) {
    case MessageType::hello: return "hello";
    case MessageType::command: return "command";
    case MessageType::stop: return "stop";
    case MessageType::abort: return "abort";
    case MessageType::telemetry: return "telemetry";
  }
  return "unknown";
}

const char* to_string(Role role) { return role == Role::tom_b ? "TOM-B" : "mainframe"; }

}  // namespace flatfloor::link
