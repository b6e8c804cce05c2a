// The emulator's queue cap in simulated time: a sender faster than the rate limit is dropped at the
// cap (counted as overflow) instead of growing the queue, and so the latency, without bound.

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "flatfloor/link/config.hpp"
#include "flatfloor/link/emulator.hpp"

namespace flatfloor::link {
namespace {

using namespace std::chrono_literals;
using Time = EmulatorClock::time_point;

// 23 bytes + 2 delimiters = 200 bits: 20 ms on a 10 kbit/s link.
const std::vector<std::uint8_t> unit(23, 0x5A);

ChannelConfig capped(std::size_t limit) {
  ChannelConfig c;
  c.rate_bps = 10e3;
  c.queue_limit = limit;
  return c;
}

TEST(EmulatorQueue, ABurstBeyondTheCapOverflows) {
  Channel channel(capped(4), 1);
  for (int i = 0; i < 10; ++i) channel.push(unit, Time{});
  EXPECT_EQ(channel.queued(), 4U);
  EXPECT_EQ(channel.counters().units, 10U);
  EXPECT_EQ(channel.counters().overflow, 6U);

  // The dropped units never occupied the link: the four kept leave 20, 40, 60, 80 ms after entry.
  std::vector<Time> left;
  while (auto due = channel.next_due()) {
    channel.deliver_due(*due, [&](std::span<const std::uint8_t>) { left.push_back(*due); });
  }
  EXPECT_EQ(left, (std::vector<Time>{Time{} + 20ms, Time{} + 40ms, Time{} + 60ms, Time{} + 80ms}));
  EXPECT_EQ(channel.counters().delivered, 4U);

  // Room again once the queue has drained.
  channel.push(unit, Time{} + 100ms);
  EXPECT_EQ(channel.queued(), 1U);
  EXPECT_EQ(channel.counters().overflow, 6U);
}

TEST(EmulatorQueue, ASenderAtTwiceTheRateKeepsABoundedLatency) {
  constexpr std::size_t limit = 8;
  Channel channel(capped(limit), 1);
  std::vector<Time> entered;  // of the units kept, in order (no reordering configured)
  std::size_t delivered = 0;
  auto worst = 0ns;
  const auto deliver = [&](Time now) {
    channel.deliver_due(now, [&](std::span<const std::uint8_t>) {
      worst = std::max(worst, std::chrono::duration_cast<std::chrono::nanoseconds>(
                                  now - entered[delivered]));
      ++delivered;
    });
  };
  // One unit every 10 ms for 10 s; the link carries one every 20 ms.
  for (int k = 0; k < 1000; ++k) {
    const Time now = Time{} + k * 10ms;
    deliver(now);
    const auto overflow = channel.counters().overflow;
    channel.push(unit, now);
    if (channel.counters().overflow == overflow) entered.push_back(now);
    ASSERT_LE(channel.queued(), limit);
  }
  while (auto due = channel.next_due()) deliver(*due);

  EXPECT_EQ(delivered, entered.size());
  EXPECT_EQ(channel.counters().delivered + channel.counters().overflow, 1000U);
  // The link runs flat out: 10 s / 20 ms = 500 units, plus the queue drained at the end.
  EXPECT_GE(delivered, 500U);
  EXPECT_LE(delivered, 500U + limit + 1);
  // A kept unit waits behind at most limit units already queued, 20 ms each, then its own 20 ms.
  EXPECT_LE(worst, (limit + 1) * 20ms);
  EXPECT_GE(worst, (limit - 1) * 20ms);
}

TEST(EmulatorQueue, TheCapIsConfiguredPerDirection) {
  const LinkConfig checked_in = load_link_config(FLATFLOOR_SOURCE_DIR "/config/link.toml");
  EXPECT_EQ(checked_in.emulator.uplink.queue_limit, 512U);
  EXPECT_EQ(checked_in.emulator.downlink.queue_limit, 512U);
  EXPECT_EQ(ChannelConfig{}.queue_limit, 512U);

  const auto path = std::filesystem::temp_directory_path() /
                    ("flatfloor-emulator-queue-" + std::to_string(getpid()) + ".toml");
  std::ofstream(path) << "[emulator.downlink]\nqueue_limit = 0\n";
  std::string error = "no error";
  try {
    load_link_config(path);
  } catch (const ConfigError& e) {
    error = e.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(error.find(":2: emulator.downlink.queue_limit: expected a number of frames, 1..1000000"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace flatfloor::link
