// The corruption test: frames damaged by random bit flips or by random byte insertions,
// deletions and substitutions, each followed by a good frame, on one continuous serial stream.
// Zero damaged frames may be accepted as anything but themselves, and every good frame must arrive.
//
// 10^6 frames by default; the long run of 10^7 is
//   FLATFLOOR_CORRUPTION_FRAMES=10000000 build/bin/test_link_corruption

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/serial_framing.hpp"

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::uint64_t frames_to_test() {
  const char* env = std::getenv("FLATFLOOR_CORRUPTION_FRAMES");
  return env != nullptr ? std::strtoull(env, nullptr, 10) : 1'000'000ULL;
}

class Stream {
 public:
  explicit Stream(std::uint64_t seed) : rng_(seed) {}

  std::uint64_t below(std::uint64_t n) { return rng_() % n; }

  Frame random_frame(std::uint16_t seq) {
    static constexpr std::array<MessageType, 5> types = {
        MessageType::hello, MessageType::command, MessageType::stop, MessageType::abort,
        MessageType::telemetry};
    const MessageType type = types[below(types.size())];
    std::array<std::uint16_t, max_payload_words> words{};
    const std::size_t n = *payload_words(static_cast<std::uint8_t>(type));
    for (std::size_t i = 0; i < n; ++i) words[i] = static_cast<std::uint16_t>(rng_());
    return make_frame(type, seq, std::span<const std::uint16_t>(words.data(), n));
  }

  void flip_bits(Bytes& b) {
    const std::uint64_t flips = 1 + below(8);
    for (std::uint64_t i = 0; i < flips; ++i) {
      b[below(b.size())] ^= static_cast<std::uint8_t>(1U << below(8));
    }
  }

  void edit_bytes(Bytes& b) {
    const std::uint64_t edits = 1 + below(4);
    for (std::uint64_t i = 0; i < edits; ++i) {
      const auto at = static_cast<long>(below(b.size()));
      switch (below(3)) {
        case 0: b.insert(b.begin() + at, static_cast<std::uint8_t>(rng_())); break;
        case 1:
          if (b.size() > 1) b.erase(b.begin() + at);
          break;
        default:
          // A substitution by the same value would be no damage at all.
          b[static_cast<std::size_t>(at)] ^= static_cast<std::uint8_t>(1 + below(255));
      }
    }
  }

 private:
  std::mt19937_64 rng_;
};

Bytes serial(const Frame& f) {
  std::array<std::uint8_t, max_serial_bytes> out{};
  return Bytes(out.begin(), out.begin() + static_cast<long>(encode_serial(f, out)));
}

TEST(Corruption, NoDamagedFrameAcceptedAndEveryGoodFrameReceived) {
  const std::uint64_t n = frames_to_test();
  Stream stream(20260101);
  SerialDeframer deframer;
  LinkCounters counters;
  std::uint64_t wrong = 0;
  std::uint64_t good_received = 0;
  std::uint64_t damaged_but_intact = 0;  // damage that missed the frame (a delimiter, say)
  std::uint64_t rejected = 0;
  Bytes line;
  for (std::uint64_t i = 0; i < n; ++i) {
    const auto seq = static_cast<std::uint16_t>(2 * i);
    const Frame damaged = stream.random_frame(seq);
    const Frame good = stream.random_frame(static_cast<std::uint16_t>(seq + 1));
    line = serial(damaged);
    if (stream.below(2) == 0) {
      stream.flip_bits(line);
    } else {
      stream.edit_bytes(line);
    }
    const Bytes tail = serial(good);
    line.insert(line.end(), tail.begin(), tail.end());
    bool good_seen = false;
    deframer.feed(line, counters, [&](std::span<const std::uint8_t> block) {
      const DecodedFrame d = decode_frame(block);
      if (d.error != FrameError::none) {
        ++rejected;
      } else if (d.frame == good) {
        good_seen = true;
      } else if (d.frame == damaged) {
        ++damaged_but_intact;
      } else {
        ++wrong;
      }
    });
    good_received += good_seen ? 1 : 0;
  }
  rejected += counters.framing + counters.oversize;
  RecordProperty("frames", std::to_string(n));
  RecordProperty("rejected", std::to_string(rejected));
  RecordProperty("damaged_but_intact", std::to_string(damaged_but_intact));
  std::printf("%llu damaged frames: %llu dropped (COBS, length, CRC or header), %llu survived intact, %llu wrong "
              "accepted; %llu of %llu good frames received\n",
              static_cast<unsigned long long>(n), static_cast<unsigned long long>(rejected),
              static_cast<unsigned long long>(damaged_but_intact),
              static_cast<unsigned long long>(wrong),
              static_cast<unsigned long long>(good_received), static_cast<unsigned long long>(n));
  EXPECT_EQ(wrong, 0U);
  EXPECT_EQ(good_received, n);
  // Every damaged frame is either dropped somewhere (COBS, length, CRC, header) or arrived intact
  // because the damage missed it; none vanishes uncounted.
  EXPECT_GE(rejected + damaged_but_intact, n);
}

}  // namespace
}  // namespace flatfloor::link
