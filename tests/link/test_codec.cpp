// The codec's every branch: CRC-32C, COBS, frame layout and checks, messages and their scaling,
// profiles, the hello check, the sequence filter and the serial deframer. Expected bytes come from
// an independent bitwise Python reference (docs/protocol.md lists the same examples).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "flatfloor/link/cobs.hpp"
#include "flatfloor/link/crc32c.hpp"
#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/messages.hpp"
#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/sequence.hpp"
#include "flatfloor/link/serial_framing.hpp"

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(std::string_view s) { return Bytes(s.begin(), s.end()); }

Bytes frame_bytes(const Frame& frame) {
  std::array<std::uint8_t, max_frame_bytes> out{};
  return Bytes(out.begin(), out.begin() + static_cast<long>(encode_frame(frame, out)));
}

Bytes serial_bytes(const Frame& frame) {
  std::array<std::uint8_t, max_serial_bytes> out{};
  return Bytes(out.begin(), out.begin() + static_cast<long>(encode_serial(frame, out)));
}

Frame frame_of(MessageType type, std::uint16_t seq, std::vector<int> words) {
  std::vector<std::uint16_t> w;
  for (int v : words) w.push_back(static_cast<std::uint16_t>(v));
  return make_frame(type, seq, w);
}

const Frame example_command =
    frame_of(MessageType::command, 42, {5000, 12345, 6789, 300, -1000, 500, 1});
const Bytes example_command_bytes = {0x10, 0x07, 0x00, 0x2A, 0x13, 0x88, 0x30, 0x39,
                                     0x1A, 0x85, 0x01, 0x2C, 0xFC, 0x18, 0x01, 0xF4,
                                     0x00, 0x01, 0xBA, 0xDE, 0xB5, 0x70};

TEST(Crc32c, CheckValueOfTheCatalogue) {
  EXPECT_EQ(crc32c(bytes_of("123456789")), 0xE3069283U);
  EXPECT_EQ(crc32c_check_value, 0xE3069283U);
}

TEST(Crc32c, EmptyInputIsZero) { EXPECT_EQ(crc32c({}), 0U); }

TEST(Crc32c, TableAndHardwareGiveTheCheckValue) {
  EXPECT_EQ(crc32c_table(bytes_of("123456789")), 0xE3069283U);
  EXPECT_EQ(crc32c_table({}), 0U);
  if (const Crc32cFunction hardware = crc32c_hardware()) {
    EXPECT_EQ(hardware(bytes_of("123456789")), 0xE3069283U);
    EXPECT_EQ(hardware({}), 0U);
  }
}

// Every x86-64 since 2008 has SSE4.2, every ARMv8.1 (and qemu-aarch64's cpu) the CRC32
// instructions: where the tests run, the hardware variant must be the one chosen and tested.
TEST(Crc32c, TheHardwareVariantExistsOnTheTestMachines) {
#if defined(__x86_64__) || defined(__aarch64__)
  EXPECT_NE(crc32c_hardware(), nullptr);
#else
  GTEST_SKIP() << "no hardware variant for this architecture";
#endif
}

// The hardware variant takes eight bytes at a time from any address, then the tail bytewise:
// every start offset within a word and every length around the word boundaries, then random ones.
TEST(Crc32c, HardwareAgreesWithTheTableAtEveryAlignmentAndLength) {
  const Crc32cFunction hardware = crc32c_hardware();
  if (hardware == nullptr) GTEST_SKIP() << "no hardware variant on this machine";
  std::mt19937 random(16);
  Bytes buffer(4096 + 16);
  for (auto& b : buffer) b = static_cast<std::uint8_t>(random());
  const auto check = [&](std::size_t offset, std::size_t length) {
    const std::span<const std::uint8_t> bytes(buffer.data() + offset, length);
    ASSERT_EQ(hardware(bytes), crc32c_table(bytes)) << "offset " << offset << " length " << length;
    ASSERT_EQ(crc32c(bytes), crc32c_table(bytes)) << "offset " << offset << " length " << length;
  };
  for (std::size_t offset = 0; offset < 16; ++offset)
    for (std::size_t length = 0; length <= 80; ++length) check(offset, length);
  std::uniform_int_distribution<std::size_t> offset_of(0, 15), length_of(0, 4096);
  for (int i = 0; i < 2000; ++i) check(offset_of(random), length_of(random));
  check(0, 4096);
}

TEST(Cobs, EncodesTheWorkedExamplesOfTheCobsPaper) {
  struct Case {
    Bytes in, out;
  };
  const std::vector<Case> cases = {
      {{}, {0x01}},
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
  };
  for (const auto& c : cases) {
    std::array<std::uint8_t, 16> out{};
    const std::size_t n = cobs_encode(c.in, out);
    EXPECT_EQ(Bytes(out.begin(), out.begin() + static_cast<long>(n)), c.out);
    std::array<std::uint8_t, 16> back{};
    const auto m = cobs_decode(c.out, back);
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(Bytes(back.begin(), back.begin() + static_cast<long>(*m)), c.in);
  }
}

TEST(Cobs, LongRunsSplitAt254Bytes) {
  Bytes in(254, 0x42);
  std::array<std::uint8_t, 260> out{};
  const std::size_t n = cobs_encode(in, out);
  ASSERT_EQ(n, cobs_max_encoded_size(254));
  EXPECT_EQ(out[0], 0xFF);
  EXPECT_EQ(out[255], 0x01);
  std::array<std::uint8_t, 260> back{};
  const auto m = cobs_decode(std::span<const std::uint8_t>(out.data(), n), back);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(Bytes(back.begin(), back.begin() + static_cast<long>(*m)), in);
}

TEST(Cobs, RejectsMalformedBlocks) {
  std::array<std::uint8_t, 8> out{};
  const Bytes zero_code = {0x00, 0x11};
  const Bytes past_end = {0x05, 0x11, 0x22};
  const Bytes zero_inside = {0x03, 0x11, 0x00};
  EXPECT_FALSE(cobs_decode(zero_code, out));
  EXPECT_FALSE(cobs_decode(past_end, out));
  EXPECT_FALSE(cobs_decode(zero_inside, out));
  std::array<std::uint8_t, 1> small{};
  const Bytes two = {0x03, 0x11, 0x22};
  const Bytes with_zero = {0x02, 0x11, 0x02, 0x22};
  EXPECT_FALSE(cobs_decode(two, small));
  std::array<std::uint8_t, 1> exactly_one{};
  EXPECT_FALSE(cobs_decode(with_zero, exactly_one)) << "the implied zero needs room too";
}

TEST(Frame, CommandLayoutByteByByte) {
  EXPECT_EQ(frame_bytes(example_command), example_command_bytes);
}

TEST(Frame, SerialFormIsDelimitedCobsWithElevenBytesOfOverhead) {
  const Bytes expected = {0x00, 0x03, 0x10, 0x07, 0x0E, 0x2A, 0x13, 0x88, 0x30,
                          0x39, 0x1A, 0x85, 0x01, 0x2C, 0xFC, 0x18, 0x01, 0xF4,
                          0x06, 0x01, 0xBA, 0xDE, 0xB5, 0x70, 0x00};
  const Bytes serial = serial_bytes(example_command);
  EXPECT_EQ(serial, expected);
  EXPECT_EQ(serial.size() - 14, 11U) << "issue target: at most 12 bytes of overhead";
}

TEST(Frame, DecodesWhatItEncodes) {
  const DecodedFrame d = decode_frame(example_command_bytes);
  ASSERT_EQ(d.error, FrameError::none);
  EXPECT_EQ(d.frame, example_command);
}

TEST(Frame, ChecksEveryField) {
  Bytes odd = example_command_bytes;
  odd.pop_back();
  EXPECT_EQ(decode_frame(odd).error, FrameError::framing);
  EXPECT_EQ(decode_frame(Bytes(6, 1)).error, FrameError::framing);
  EXPECT_EQ(decode_frame(Bytes(max_frame_bytes + 2, 1)).error, FrameError::oversize);
  Bytes flipped = example_command_bytes;
  flipped[7] ^= 0x10;
  EXPECT_EQ(decode_frame(flipped).error, FrameError::bad_crc);

  // Frames whose CRC is right but whose header is wrong: only the header checks can catch them.
  Frame stop = frame_of(MessageType::stop, 1, {});
  EXPECT_EQ(decode_frame(frame_bytes(stop)).error, FrameError::none);
  Frame unknown = frame_of(static_cast<MessageType>(0x7E), 1, {});
  EXPECT_EQ(decode_frame(frame_bytes(unknown)).error, FrameError::unknown_type);
  Frame short_command = frame_of(MessageType::command, 1, {1, 2, 3});
  EXPECT_EQ(decode_frame(frame_bytes(short_command)).error, FrameError::wrong_word_count);
  // Header count 7 on a frame that carries 3 words: the length and the count disagree.
  Bytes lying = frame_bytes(short_command);
  lying[1] = 7;
  const std::uint32_t crc = crc32c(std::span<const std::uint8_t>(lying.data(), lying.size() - 4));
  lying[lying.size() - 4] = static_cast<std::uint8_t>(crc >> 24);
  lying[lying.size() - 3] = static_cast<std::uint8_t>(crc >> 16);
  lying[lying.size() - 2] = static_cast<std::uint8_t>(crc >> 8);
  lying[lying.size() - 1] = static_cast<std::uint8_t>(crc);
  EXPECT_EQ(decode_frame(lying).error, FrameError::framing);
  EXPECT_EQ(frame_bytes(stop).size(), min_frame_bytes);
}

TEST(Frame, ErrorsLandInTheirCounters) {
  LinkCounters c;
  for (FrameError e : {FrameError::none, FrameError::framing, FrameError::oversize,
                       FrameError::bad_crc, FrameError::unknown_type,
                       FrameError::wrong_word_count}) {
    count_error(c, e);
  }
  EXPECT_EQ(c, (LinkCounters{0, 1, 1, 1, 0, 0, 2}));
}

TEST(Frame, MakeFrameKeepsAtMostTheLargestPayload) {
  std::vector<std::uint16_t> many(max_payload_words + 5, 7);
  EXPECT_EQ(make_frame(MessageType::telemetry, 0, many).word_count, max_payload_words);
}

const MessageFormat flatfloor_format{};
const MessageFormat report_format{Scale{}, Profile::report};

Frame encoded(const Message& m, const MessageFormat& format = flatfloor_format) {
  Frame f;
  const auto error = encode_message(m, format, f);
  EXPECT_FALSE(error) << error->message;
  return f;
}

TEST(Command, WordsInTheReportsOrderAndScale) {
  const Command c{0.5, 12.345, 6.789, 0.3, -0.1, 0.05, CommandMode::position};
  EXPECT_EQ(encoded(c), frame_of(MessageType::command, 0, {5000, 12345, 6789, 300, -1000, 500, 1}));
  const Command rate{0.01, -0.2, 0.0004, 0.0, 0.0, -0.00005, CommandMode::rate};
  // JFIX rounds half away from zero: 0.4 mm/s -> 0, -0.5 (0.1 mrad)/s -> -1.
  EXPECT_EQ(encoded(rate), frame_of(MessageType::command, 0, {100, -200, 0, 0, 0, -1, 0}));
}

TEST(Command, PositionAnglesWrapToMinusPiExclusivePiInclusive) {
  const double pi = std::numbers::pi;
  Command c;
  c.yaw = 3.0 * pi;     // -> pi
  c.pitch = -pi;        // -> pi: -pi is outside (-pi, pi]
  c.roll = 2 * pi + 0.1;  // -> 0.1
  const Frame f = encoded(c);
  EXPECT_EQ(static_cast<std::int16_t>(f.words[0]), 31416);
  EXPECT_EQ(static_cast<std::int16_t>(f.words[4]), 31416);
  EXPECT_EQ(static_cast<std::int16_t>(f.words[5]), 1000);
  Command rate;
  rate.mode = CommandMode::rate;
  rate.yaw = 3.2;  // a rate is not an angle: not wrapped, 32000 fits
  EXPECT_EQ(static_cast<std::int16_t>(encoded(rate).words[0]), 32000);
}

TEST(Command, RefusesAValueBeyondSixteenBitsNamingTheField) {
  Command c;
  c.x = 32.768;  // 32768 mm
  Frame f = frame_of(MessageType::stop, 9, {});
  const auto error = encode_message(c, flatfloor_format, f);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("word 2 (x)"), std::string::npos) << error->message;
  EXPECT_NE(error->message.find("32.7670"), std::string::npos) << error->message;
  EXPECT_EQ(f, frame_of(MessageType::stop, 9, {})) << "output untouched on error";
  c.x = 32.767;
  EXPECT_FALSE(encode_message(c, flatfloor_format, f));
  c.x = -32.768;
  EXPECT_FALSE(encode_message(c, flatfloor_format, f));
  c.x = std::nan("");
  EXPECT_TRUE(encode_message(c, flatfloor_format, f));
  Command r;
  r.mode = CommandMode::rate;
  r.roll = -3.3;  // -33000 words of (0.1 mrad)/s
  const auto rate_error = encode_message(r, flatfloor_format, f);
  ASSERT_TRUE(rate_error);
  EXPECT_NE(rate_error->message.find("roll rate"), std::string::npos) << rate_error->message;
}

TEST(Command, RoundTripsWithinHalfAWord) {
  const Command c{-1.2345, 25.9, -0.0994, 0.5, 0.349, -0.2, CommandMode::position};
  const auto m = decode_message(encoded(c), flatfloor_format);
  ASSERT_TRUE(m);
  const auto& d = std::get<Command>(*m);
  EXPECT_NEAR(d.yaw, c.yaw, 0.5e-4);
  EXPECT_NEAR(d.x, c.x, 0.5e-3);
  EXPECT_NEAR(d.y, c.y, 0.5e-3);
  EXPECT_NEAR(d.z, c.z, 0.5e-3);
  EXPECT_NEAR(d.pitch, c.pitch, 0.5e-4);
  EXPECT_NEAR(d.roll, c.roll, 0.5e-4);
  EXPECT_EQ(d.mode, CommandMode::position);
}

TEST(Command, ModeWordAboveTwoIsRejected) {
  EXPECT_FALSE(decode_message(frame_of(MessageType::command, 0, {0, 0, 0, 0, 0, 0, 3}),
                              flatfloor_format));
}

TEST(AceCommand, FiringTimesTravelInMillisecondsWithWordSevenTwo) {
  const Command fire{-1.5, 2.0, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  const Frame f = encoded(fire);
  EXPECT_EQ(f, frame_of(MessageType::command, 0, {-1500, 2000, 0, 0, 0, 0, 2}));
  const auto m = decode_message(f, flatfloor_format);
  ASSERT_TRUE(m);
  EXPECT_EQ(std::get<Command>(*m), fire);
  // The report profile's stop sentinel (words 2 and 3 <= -99) wins whatever word 7 says, so
  // the encoder refuses an ACE firing that would look like it.
  EXPECT_TRUE(std::holds_alternative<Stop>(
      *decode_message(frame_of(MessageType::command, 0, {0, -99, -99, 0, 0, 0, 2}), report_format)));
  Frame g;
  const auto error =
      encode_message(Command{0.0, -0.1, -0.1, 0.0, 0.0, 0.0, CommandMode::ace}, report_format, g);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("stop sentinel"), std::string::npos) << error->message;
}

TEST(AceCommand, RefusesZPitchRollAndTimesBeyondTheWord) {
  Frame f = frame_of(MessageType::stop, 9, {});
  Command c{0.0, 0.0, 0.0, 0.1, 0.0, 0.0, CommandMode::ace};
  auto error = encode_message(c, flatfloor_format, f);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("ACE command word 4 (z) = 0.1: expected 0"), std::string::npos)
      << error->message;
  c = Command{0.0, 32.768, 0.0, 0.0, 0.0, 0.0, CommandMode::ace};
  error = encode_message(c, flatfloor_format, f);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("-32.768..32.767 s"), std::string::npos) << error->message;
  c.x = std::nan("");
  EXPECT_TRUE(encode_message(c, flatfloor_format, f));
  EXPECT_EQ(f, frame_of(MessageType::stop, 9, {})) << "output untouched on error";
  // A decoder meeting words 4-6 set in an ACE command rejects it.
  EXPECT_FALSE(decode_message(frame_of(MessageType::command, 0, {0, 100, 0, 0, 0, 1, 2}),
                              flatfloor_format));
}

TEST(Profiles, FlatfloorStopAndAbortAreTheirOwnTypes) {
  EXPECT_EQ(encoded(Stop{}), frame_of(MessageType::stop, 0, {}));
  EXPECT_EQ(encoded(Abort{}), frame_of(MessageType::abort, 0, {}));
  // -99 mm in x and y is a real position in the flatfloor profile.
  const Command c{0, -0.099, -0.099, 0, 0, 0, CommandMode::position};
  const auto m = decode_message(encoded(c), flatfloor_format);
  ASSERT_TRUE(m);
  EXPECT_TRUE(std::holds_alternative<Command>(*m));
}

TEST(Profiles, ReportProfileUsesTheMinus99Sentinel) {
  const Frame sentinel = frame_of(MessageType::command, 0, {-99, -99, -99, -99, -99, -99, 1});
  EXPECT_EQ(encoded(Stop{}, report_format), sentinel);
  EXPECT_EQ(encoded(Abort{}, report_format), sentinel);
  // Words 2 and 3 decide (report lines 6776-6777), whatever the others hold.
  const auto m = decode_message(frame_of(MessageType::command, 0, {5, -120, -99, 7, 0, 0, 1}),
                                report_format);
  ASSERT_TRUE(m);
  EXPECT_TRUE(std::holds_alternative<Stop>(*m));
  const auto only_x = decode_message(frame_of(MessageType::command, 0, {0, -120, -98, 0, 0, 0, 1}),
                                     report_format);
  ASSERT_TRUE(only_x);
  EXPECT_TRUE(std::holds_alternative<Command>(*only_x));
  // The encoder refuses a real command that would read as the sentinel.
  Frame f;
  const auto error =
      encode_message(Command{0, -0.1, -0.2, 0, 0, 0, CommandMode::position}, report_format, f);
  ASSERT_TRUE(error);
  EXPECT_NE(error->message.find("sentinel"), std::string::npos);
  EXPECT_FALSE(
      encode_message(Command{0, -0.1, -0.098, 0, 0, 0, CommandMode::position}, report_format, f));
}

Telemetry example_telemetry() {
  Telemetry t;
  t.yaw = 0.5;
  t.x = 12.345;
  t.y = 6.789;
  t.z = 0.3;
  t.pitch = -0.1;
  t.roll = 0.05;
  t.major_cycle = 1234;
  t.uplink.accepted = 1233;
  t.uplink.seq_gap = 1;
  return t;
}

TEST(Telemetry, LayoutOfTheTwentyWords) {
  EXPECT_EQ(encoded(example_telemetry()),
            frame_of(MessageType::telemetry, 0,
                     {5000, 12345, 6789, 300, -1000, 500, 0, 0, 1234, 0, 0, 1233, 0, 0, 0, 1, 0, 0,
                      0, 0}));
  Telemetry clamped = example_telemetry();
  clamped.limited = z_clamped | pitch_clamped;
  clamped.hold = HoldCause::link_watchdog;
  const Frame f = encoded(clamped);
  EXPECT_EQ(f.words[18], 3);
  EXPECT_EQ(f.words[19], 2);
}

TEST(Telemetry, RoundTripsLimitFlagsAndEveryHoldCause) {
  for (const auto hold : {HoldCause::none, HoldCause::no_command, HoldCause::link_watchdog,
                          HoldCause::non_finite, HoldCause::not_ready,
                          HoldCause::hardware_failure, HoldCause::jets_failed}) {
    Telemetry t = example_telemetry();
    t.limited = z_clamped | jets_failed;
    t.hold = hold;
    const auto m = decode_message(encoded(t), flatfloor_format);
    ASSERT_TRUE(m);
    EXPECT_EQ(std::get<Telemetry>(*m).hold, hold);
    EXPECT_EQ(std::get<Telemetry>(*m).limited, z_clamped | jets_failed);
  }
  Frame bad_limit = encoded(example_telemetry());
  bad_limit.words[18] = 8;  // no fourth flag
  EXPECT_FALSE(decode_message(bad_limit, flatfloor_format));
  Frame bad_hold = encoded(example_telemetry());
  bad_hold.words[19] = 7;  // one past jets_failed
  EXPECT_FALSE(decode_message(bad_hold, flatfloor_format));
}

TEST(Telemetry, TheReportProfileCarriesTheSameStatusWords) {
  Telemetry t = example_telemetry();
  t.limited = pitch_clamped;
  t.hold = HoldCause::not_ready;
  t.flag = ExecutiveFlag::not_ready;
  const Frame f = encoded(t, report_format);
  EXPECT_EQ(f, encoded(t)) << "the profile changes the stop convention, not the layout";
  EXPECT_EQ(std::get<Telemetry>(*decode_message(f, report_format)), t);
}

TEST(Telemetry, AVersion1FrameOfEighteenWordsIsRejected) {
  const Frame f = encoded(example_telemetry());
  const Frame version_1 =
      make_frame(MessageType::telemetry, 0, std::span<const std::uint16_t>(f.words.data(), 18));
  EXPECT_FALSE(decode_message(version_1, flatfloor_format));
}

TEST(Telemetry, RoundTripsStatusAndCounters) {
  Telemetry t = example_telemetry();
  t.flag = ExecutiveFlag::not_ready;
  t.major_cycle = 0x12345678;
  t.overruns = 3;
  t.uplink = LinkCounters{70000, 1, 2, 3, 4, 5, 6};
  const auto m = decode_message(encoded(t), flatfloor_format);
  ASSERT_TRUE(m);
  const auto& d = std::get<Telemetry>(*m);
  EXPECT_EQ(d.flag, ExecutiveFlag::not_ready);
  EXPECT_EQ(d.major_cycle, 0x12345678U);
  EXPECT_EQ(d.overruns, 3);
  EXPECT_EQ(d.uplink, (LinkCounters{70000 - 65536, 1, 2, 3, 4, 5, 6})) << "counters modulo 2^16";
  EXPECT_DOUBLE_EQ(d.x, 12.345);
}

TEST(Telemetry, SaturatesWithAFlagInsteadOfRefusing) {
  Telemetry t = example_telemetry();
  t.x = 40.0;
  t.z = -33.0;
  t.roll = std::nan("");
  const Frame f = encoded(t);
  EXPECT_EQ(static_cast<std::int16_t>(f.words[1]), 32767);
  EXPECT_EQ(static_cast<std::int16_t>(f.words[3]), -32768);
  EXPECT_EQ(f.words[5], 0);
  EXPECT_EQ(f.words[10], (1U << 1) | (1U << 3) | (1U << 5));
  const auto m = decode_message(f, flatfloor_format);
  ASSERT_TRUE(m);
  EXPECT_EQ(std::get<Telemetry>(*m).saturated, f.words[10]);
  Frame bad = f;
  bad.words[10] = 0x40;  // no seventh position word
  EXPECT_FALSE(decode_message(bad, flatfloor_format));
}

TEST(Telemetry, HardwareFailureIsMinus99EverywhereAndAnExplicitFlag) {
  Telemetry t = example_telemetry();
  t.flag = ExecutiveFlag::hardware_failure;
  const Frame f = encoded(t);
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ(static_cast<std::int16_t>(f.words[k]), -99);
  EXPECT_EQ(static_cast<std::int16_t>(f.words[6]), -1);
  const auto m = decode_message(f, flatfloor_format);
  ASSERT_TRUE(m);
  EXPECT_EQ(std::get<Telemetry>(*m).flag, ExecutiveFlag::hardware_failure);
  EXPECT_DOUBLE_EQ(std::get<Telemetry>(*m).x, -0.099);
  // A failure flag without the -99 words contradicts itself.
  Frame inconsistent = f;
  inconsistent.words[2] = 5;
  EXPECT_FALSE(decode_message(inconsistent, flatfloor_format));
  Frame bad_flag = f;
  bad_flag.words[6] = 2;
  EXPECT_FALSE(decode_message(bad_flag, flatfloor_format));
  // -99 words with FLAG = 0: a position in the flatfloor profile, a failure in the report's.
  Frame words_only = f;
  words_only.words[6] = 0;
  EXPECT_EQ(std::get<Telemetry>(*decode_message(words_only, flatfloor_format)).flag,
            ExecutiveFlag::ok);
  EXPECT_EQ(std::get<Telemetry>(*decode_message(words_only, report_format)).flag,
            ExecutiveFlag::hardware_failure);
}

TEST(Hello, RoundTripsAndChecksItsRanges) {
  Hello h;
  h.role = Role::tom_b;
  h.scale = Scale{500, 20000};
  h.major_cycle_ms = 50;
  h.mode = CommandMode::rate;
  h.profile = Profile::report;
  const Frame f = encoded(h);
  EXPECT_EQ(f, frame_of(MessageType::hello, 0, {2, 1, 500, 20000, 50, 0, 1}));
  EXPECT_EQ(std::get<Hello>(*decode_message(f, flatfloor_format)), h);
  for (std::size_t word : {1, 2, 3, 4, 5, 6}) {
    Frame bad = f;
    bad.words[word] = word == 2 || word == 3 || word == 4 ? 0 : 2;
    EXPECT_FALSE(decode_message(bad, flatfloor_format)) << "word " << word;
  }
}

TEST(Hello, MismatchSaysWhichValueDiffersOnWhichSide) {
  Hello mainframe;
  Hello tom_b;
  tom_b.role = Role::tom_b;
  EXPECT_FALSE(hello_mismatch(mainframe, tom_b));
  tom_b.scale.ul = 10000;
  EXPECT_EQ(*hello_mismatch(mainframe, tom_b),
            "UL (words per metre) differs: mainframe (this end) has 1000, TOM-B (peer) has 10000");
  tom_b.scale.ul = 1000;
  tom_b.profile = Profile::report;
  EXPECT_EQ(*hello_mismatch(tom_b, mainframe),
            "profile differs: TOM-B (this end) has report, mainframe (peer) has flatfloor");
  tom_b.profile = Profile::flatfloor;
  Hello version_1 = tom_b;
  version_1.version = 1;
  EXPECT_EQ(*hello_mismatch(mainframe, version_1),
            "protocol version differs: mainframe (this end) has 2, TOM-B (peer) has 1");
  for (auto change : {+[](Hello& h) { h.version = 1; }, +[](Hello& h) { h.scale.ua = 1; },
                      +[](Hello& h) { h.major_cycle_ms = 200; },
                      +[](Hello& h) { h.mode = CommandMode::rate; }}) {
    Hello peer = tom_b;
    change(peer);
    EXPECT_TRUE(hello_mismatch(mainframe, peer));
  }
  EXPECT_NE(hello_mismatch(mainframe, mainframe)->find("both ends"), std::string::npos);
}

TEST(Direction, EachEndTakesItsOwnMessages) {
  EXPECT_TRUE(travels(Direction::uplink, MessageType::command));
  EXPECT_FALSE(travels(Direction::uplink, MessageType::telemetry));
  EXPECT_FALSE(travels(Direction::downlink, MessageType::stop));
  EXPECT_TRUE(travels(Direction::downlink, MessageType::hello));
  EXPECT_TRUE(travels(Direction::both, MessageType::abort));
  EXPECT_STREQ(to_string(MessageType::abort), "abort");
  EXPECT_STREQ(to_string(static_cast<MessageType>(0x55)), "unknown");
}

TEST(Sequence, AcceptsOnlyNewerNumbersAcrossTheWrap) {
  SequenceFilter filter;
  LinkCounters c;
  EXPECT_TRUE(filter.accept(65534, c));
  EXPECT_TRUE(filter.accept(65535, c));
  EXPECT_TRUE(filter.accept(2, c));  // wraps, 0 and 1 missing
  EXPECT_EQ(c.seq_gap, 2U);
  EXPECT_FALSE(filter.accept(2, c));      // duplicate
  EXPECT_FALSE(filter.accept(65535, c));  // stale
  EXPECT_FALSE(filter.accept(2 + 0x8000, c));  // half the circle: ambiguous, refused
  EXPECT_TRUE(filter.accept(2 + 0x7FFF, c));
  EXPECT_EQ(c.duplicate, 3U);
  filter.restart(10);
  EXPECT_EQ(filter.last(), 10);
  EXPECT_FALSE(filter.accept(9, c));
}

TEST(Receiver, CountsEveryFrameOnceAndFiltersDirection) {
  Receiver tom_b(flatfloor_format, Direction::uplink);
  Sender mainframe(flatfloor_format, 100);
  Frame f;
  ASSERT_FALSE(mainframe.prepare(Command{}, f));
  EXPECT_EQ(f.seq, 100);
  EXPECT_TRUE(tom_b.accept(frame_bytes(f)));
  EXPECT_FALSE(tom_b.accept(frame_bytes(f))) << "duplicate";
  Frame telemetry = encoded(Telemetry{});
  telemetry.seq = 101;
  EXPECT_FALSE(tom_b.accept(frame_bytes(telemetry))) << "wrong direction";
  EXPECT_FALSE(tom_b.accept(frame_bytes(frame_of(MessageType::command, 102, {0, 0, 0, 0, 0, 0, 9}))));
  EXPECT_FALSE(tom_b.accept(Bytes{1, 2, 3}));
  Frame hello = encoded(Hello{});
  hello.seq = 5;  // a restarted peer: the hello resets the window
  EXPECT_TRUE(tom_b.accept(frame_bytes(hello)));
  Frame next;
  Sender restarted(flatfloor_format, 6);
  ASSERT_FALSE(restarted.prepare(Stop{}, next));
  const auto r = tom_b.accept(frame_bytes(next));
  ASSERT_TRUE(r);
  EXPECT_TRUE(std::holds_alternative<Stop>(r->message));
  EXPECT_EQ(tom_b.counters(), (LinkCounters{3, 0, 1, 0, 0, 1, 2}));
  Frame unused;
  Command too_far;
  too_far.y = 99.0;
  EXPECT_TRUE(restarted.prepare(too_far, unused));
  ASSERT_FALSE(restarted.prepare(Stop{}, unused));
  EXPECT_EQ(unused.seq, 7) << "a refused message uses no number";
}

TEST(SerialDeframer, ResynchronisesAfterGarbageAndCountsEachFault) {
  SerialDeframer deframer;
  LinkCounters c;
  std::vector<Bytes> blocks;
  const auto collect = [&](std::span<const std::uint8_t> b) { blocks.emplace_back(b.begin(), b.end()); };
  Bytes stream = {0x11, 0x22, 0x33};  // garbage without delimiter
  const Bytes good = serial_bytes(example_command);
  stream.insert(stream.end(), good.begin(), good.end());
  stream.push_back(0x05);  // a code byte pointing past the end of its block
  stream.push_back(0x00);
  stream.insert(stream.end(), max_encoded_block + 10, 0x42);  // over-long block
  stream.insert(stream.end(), good.begin(), good.end());
  deframer.feed(stream, c, collect);
  // The garbage (its first byte, 0x11, claims 16 more) and the lone 0x05 are COBS violations;
  // the over-long block is counted once; both good frames come through.
  ASSERT_EQ(blocks.size(), 2U);
  EXPECT_EQ(blocks[0], example_command_bytes);
  EXPECT_EQ(blocks[1], example_command_bytes);
  EXPECT_EQ(c.framing, 2U);
  EXPECT_EQ(c.oversize, 1U);
}

TEST(SerialDeframer, ByteAtATimeEqualsAllAtOnce) {
  const Bytes good = serial_bytes(example_command);
  SerialDeframer deframer;
  LinkCounters c;
  int frames = 0;
  for (std::uint8_t b : good) {
    deframer.feed(std::span<const std::uint8_t>(&b, 1), c, [&](std::span<const std::uint8_t> f) {
      EXPECT_EQ(Bytes(f.begin(), f.end()), example_command_bytes);
      ++frames;
    });
  }
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(c, LinkCounters{});
}

}  // namespace
}  // namespace flatfloor::link
