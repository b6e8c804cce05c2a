// The receive path allocates nothing per byte or per frame, on bad input least of all: this program
// counts every operator new (replaced for the whole test binary) while a SerialDeframer and a
// Receiver take a long stream of garbage mixed with good frames, after a warm-up.

#include <gtest/gtest.h>

#include "count_new.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"

using flatfloor::tests::allocations;

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

// good frames, each after a burst of garbage: random bytes (zeros included, so short bad blocks),
// every third burst a run without a zero longer than any legal block (oversize).
Bytes stream(Sender& sender, std::mt19937& rng, int frames) {
  Bytes out;
  std::array<std::uint8_t, max_serial_bytes> serial{};
  for (int k = 0; k < frames; ++k) {
    const std::size_t garbage = k % 3 == 2 ? 2 * max_encoded_block : rng() % 40;
    for (std::size_t i = 0; i < garbage; ++i) {
      const auto byte = static_cast<std::uint8_t>(rng());
      out.push_back(k % 3 == 2 && byte == 0 ? 1 : byte);
    }
    Command command;
    command.x = 0.001 * (k % 100);
    Frame frame;
    EXPECT_FALSE(sender.prepare(command, frame));
    const std::size_t n = encode_serial(frame, serial);
    out.insert(out.end(), serial.begin(), serial.begin() + static_cast<long>(n));
  }
  return out;
}

TEST(LinkReceive, AllocatesNothingOnGarbageOrGoodFrames) {
  std::mt19937 rng(20261212);
  Sender sender(MessageFormat{});
  const Bytes warm_up = stream(sender, rng, 10);
  constexpr int frames = 3000;
  const Bytes input = stream(sender, rng, frames);

  SerialDeframer deframer;
  Receiver receiver(MessageFormat{}, Direction::uplink);
  LinkCounters framing;
  long received = 0;
  const auto on_block = [&](std::span<const std::uint8_t> block) {
    if (receiver.accept(block)) ++received;
  };
  deframer.feed(warm_up, framing, on_block);
  ASSERT_EQ(received, 10);
  const std::uint64_t oversize_before = framing.oversize;

  const long before = allocations.load();
  // A few bytes at a time, as a serial port delivers them.
  for (std::size_t at = 0; at < input.size(); at += 7) {
    const std::size_t n = std::min<std::size_t>(7, input.size() - at);
    deframer.feed(std::span<const std::uint8_t>(input.data() + at, n), framing, on_block);
  }
  EXPECT_EQ(allocations.load() - before, 0);
  EXPECT_EQ(received, 10 + frames);
  EXPECT_EQ(framing.oversize - oversize_before, static_cast<std::uint64_t>(frames / 3));
  EXPECT_GT(framing.framing + receiver.counters().bad_crc, 0U);
}

}  // namespace
}  // namespace flatfloor::link
