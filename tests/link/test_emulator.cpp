// The link emulator in simulated time: delay and jitter bounds, the rate limit, counters that
// match the injected faults at the receiving end, and outage windows (their config too).
// Deterministic: time is a parameter, and the seed fixes every draw.

#include <gtest/gtest.h>

#include <array>
#include <functional>
#include <map>
#include <vector>

#include "flatfloor/link/config.hpp"
#include "flatfloor/link/emulator.hpp"
#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "support.hpp"
#include "temp_dir.hpp"

namespace flatfloor::link {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;
using Time = EmulatorClock::time_point;

const MessageFormat format{};

struct Arrival {
  Time at;
  Received what;
};

// Commands at 10 Hz (the major cycle of report line 6757) through one channel into a TOM-B
// receiver; every step of simulated time is either the next send or the channel's next delivery.
struct Relay {
  Channel channel;
  Receiver receiver{format, Direction::uplink};
  SerialDeframer deframer;
  std::map<std::uint16_t, Time> sent_at;
  std::map<std::uint16_t, Frame> sent;
  std::vector<Arrival> arrivals;

  Relay(const ChannelConfig& config, std::uint64_t seed) : channel(config, seed) {}

  void deliver(Time now) {
    channel.deliver_due(now, [&](std::span<const std::uint8_t> unit) {
      Bytes line = {0};
      line.insert(line.end(), unit.begin(), unit.end());
      line.push_back(0);
      deframer.feed(line, receiver.counters(), [&](std::span<const std::uint8_t> block) {
        if (auto r = receiver.accept(block)) arrivals.push_back({now, *r});
      });
    });
  }

  void send_commands(int count, std::chrono::nanoseconds period) {
    test::MessageSource source(7);
    Sender sender(format);
    Time next_send{};
    for (int i = 0; i < count; ++i) {
      while (channel.next_due() && *channel.next_due() < next_send) deliver(*channel.next_due());
      deliver(next_send);
      Frame f;
      Command c = source.command();
      EXPECT_FALSE(sender.prepare(c, f));
      std::array<std::uint8_t, max_serial_bytes> out{};
      const std::size_t n = encode_serial(f, out);
      // The unit the emulator sees: the frame between its delimiters.
      channel.push(std::span<const std::uint8_t>(out.data() + 1, n - 2), next_send);
      sent_at[f.seq] = next_send;
      sent[f.seq] = f;
      next_send += period;
    }
    while (channel.next_due()) deliver(*channel.next_due());
  }

  void expect_no_wrong_frames() const {
    for (const Arrival& a : arrivals) EXPECT_EQ(a.what.frame, sent.at(a.what.frame.seq));
  }
};

// A command frame on the serial line: 25 bytes, delimiters included (docs/protocol.md).
constexpr double command_bits = 8.0 * 25;

TEST(Emulator, CommandArrivesAfterDelayWithinJitter) {
  const ChannelConfig up{270ms, 20ms, 10e3};
  Relay run(up, 1);
  run.send_commands(200, 100ms);
  ASSERT_EQ(run.arrivals.size(), 200U);
  const auto transmission = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(command_bits / 10e3));  // 20 ms
  EXPECT_EQ(transmission, 20ms);
  std::chrono::nanoseconds shortest = 1h, longest{0};
  for (const Arrival& a : run.arrivals) {
    const auto latency = a.at - run.sent_at.at(a.what.frame.seq);
    EXPECT_GE(latency, transmission + 270ms);
    EXPECT_LE(latency, transmission + 290ms);
    shortest = std::min<std::chrono::nanoseconds>(shortest, latency);
    longest = std::max<std::chrono::nanoseconds>(longest, latency);
  }
  // The jitter is used, not just bounded.
  EXPECT_LT(shortest, transmission + 275ms);
  EXPECT_GT(longest, transmission + 285ms);
  run.expect_no_wrong_frames();
  EXPECT_EQ(run.receiver.counters(), (LinkCounters{200, 0, 0, 0, 0, 0, 0})) << "jitter never reorders";
}

TEST(Emulator, ThroughputRespectsTheRateLimit) {
  const ChannelConfig up{0ns, 0ns, 10e3};
  Relay run(up, 1);
  run.send_commands(500, 0ns);  // a burst: everything queued at t = 0
  ASSERT_EQ(run.arrivals.size(), 500U);
  for (std::size_t k = 0; k < run.arrivals.size(); ++k) {
    // The k-th frame cannot leave before k + 1 frames' worth of bits have crossed at 10 kbit/s.
    const double earliest = (static_cast<double>(k) + 1) * command_bits / 10e3;
    EXPECT_GE(std::chrono::duration<double>(run.arrivals[k].at.time_since_epoch()).count(),
              earliest - 1e-9);
  }
  const double elapsed =
      std::chrono::duration<double>(run.arrivals.back().at.time_since_epoch()).count();
  const double throughput = 500 * command_bits / elapsed;
  EXPECT_LE(throughput, 10e3 * (1 + 1e-9));
  EXPECT_GE(throughput, 10e3 * 0.999) << "and the link is kept busy";
}

TEST(Emulator, OneCommandStreamFitsTheUplink) {
  // 10 Hz of 25-byte frames is 2 kbit/s, a fifth of the 10 kbit/s uplink: no queue builds up.
  const ChannelConfig up{0ns, 0ns, 10e3};
  Relay run(up, 1);
  run.send_commands(100, 100ms);
  for (const Arrival& a : run.arrivals) {
    EXPECT_EQ(a.at - run.sent_at.at(a.what.frame.seq), 20ms);
  }
}

std::uint64_t trailing_missing(const Relay& run, std::uint64_t sent) {
  const std::uint16_t last = run.arrivals.back().what.frame.seq;
  return sent - 1 - last;
}

TEST(Emulator, LossShowsAsSequenceGaps) {
  ChannelConfig up{0ns, 0ns, 0.0};
  up.loss = 0.1;
  Relay run(up, 11);
  run.send_commands(1000, 100ms);
  const ChannelCounters& e = run.channel.counters();
  const LinkCounters& r = run.receiver.counters();
  EXPECT_GT(e.lost, 50U);
  EXPECT_EQ(r.accepted + e.lost, 1000U);
  EXPECT_EQ(r.seq_gap + trailing_missing(run, 1000), e.lost);
  run.expect_no_wrong_frames();
}

TEST(Emulator, DuplicatesAreCountedAndDropped) {
  ChannelConfig up{50ms, 0ns, 0.0};
  up.duplicate = 0.1;
  Relay run(up, 12);
  run.send_commands(1000, 100ms);
  EXPECT_GT(run.channel.counters().duplicated, 50U);
  EXPECT_EQ(run.channel.counters().delivered, 1000U + run.channel.counters().duplicated);
  EXPECT_EQ(run.receiver.counters().accepted, 1000U);
  EXPECT_EQ(run.receiver.counters().duplicate, run.channel.counters().duplicated);
}

TEST(Emulator, ReorderedFramesAreRejectedAsStale) {
  ChannelConfig up{50ms, 0ns, 0.0};
  up.reorder = 0.1;
  up.reorder_delay = 150ms;  // overtaken by the next frame, 100 ms later
  Relay run(up, 13);
  run.send_commands(1000, 100ms);
  const ChannelCounters& e = run.channel.counters();
  const LinkCounters& r = run.receiver.counters();
  EXPECT_GT(e.reordered, 50U);
  EXPECT_EQ(r.duplicate, e.reordered);
  EXPECT_EQ(r.accepted + e.reordered, 1000U);
  EXPECT_EQ(r.seq_gap + trailing_missing(run, 1000), e.reordered);
  run.expect_no_wrong_frames();
}

TEST(Emulator, BitErrorsAreCaughtAndNothingWrongGetsThrough) {
  ChannelConfig up{0ns, 0ns, 0.0};
  up.bit_error_rate = 1e-3;  // about one frame in six hit
  Relay run(up, 14);
  run.send_commands(3000, 100ms);
  const ChannelCounters& e = run.channel.counters();
  const LinkCounters& r = run.receiver.counters();
  EXPECT_GT(e.corrupted, 200U);
  EXPECT_GE(e.bits_flipped, e.corrupted);
  EXPECT_EQ(r.accepted + e.corrupted, 3000U);
  EXPECT_GE(r.bad_crc + r.framing + r.oversize + r.reject, e.corrupted);
  EXPECT_EQ(r.seq_gap + trailing_missing(run, 3000), e.corrupted);
  run.expect_no_wrong_frames();
}

TEST(Emulator, SameSeedSameOutputOtherSeedOtherOutput) {
  ChannelConfig up{270ms, 20ms, 10e3, 0.05, 1e-4, 0.05, 0.05, 150ms};
  const auto trace = [&](std::uint64_t seed) {
    Relay run(up, seed);
    run.send_commands(300, 100ms);
    std::vector<std::pair<Time, std::uint16_t>> t;
    for (const Arrival& a : run.arrivals) t.emplace_back(a.at, a.what.frame.seq);
    return t;
  };
  EXPECT_EQ(trace(5), trace(5));
  EXPECT_NE(trace(5), trace(6));
}

// Units of one byte (their entry number) pushed every 100 ms from `first` on, but for those
// `skip` names; what came out, in order, and when.
std::vector<std::pair<Time, std::uint8_t>> pulse(Channel& channel, Time first, int count,
                                                 const std::function<bool(int)>& skip = {}) {
  std::vector<std::pair<Time, std::uint8_t>> out;
  const auto collect = [&](Time now) {
    channel.deliver_due(now, [&](std::span<const std::uint8_t> unit) {
      out.emplace_back(now, unit[0]);
    });
  };
  for (int i = 0; i < count; ++i) {
    const Time now = first + i * 100ms;
    collect(now);
    if (skip && skip(i + 1)) continue;
    const std::array<std::uint8_t, 1> unit = {static_cast<std::uint8_t>(i + 1)};
    channel.push(unit, now);
  }
  while (channel.next_due()) collect(*channel.next_due());
  return out;
}

TEST(Outages, UnitsEnteringInsideAWindowAreCutTheRestArrive) {
  ChannelConfig up{500ms, 0ns, 0.0};
  up.outages = {{1s, 1500ms}, {3s, 3200ms}};
  Channel channel(up, 1);
  const auto out = pulse(channel, Time{}, 40);  // t = 0.0 .. 3.9 s
  // Cut: entered at 1.0 .. 1.4 s (units 11..15) and 3.0, 3.1 s (31, 32). The windows are
  // half-open: 1.5 s and 3.2 s pass.
  std::vector<std::uint8_t> expected;
  for (int i = 1; i <= 40; ++i)
    if (!(i >= 11 && i <= 15) && i != 31 && i != 32) expected.push_back(static_cast<std::uint8_t>(i));
  std::vector<std::uint8_t> got;
  for (const auto& [at, unit] : out) got.push_back(unit);
  EXPECT_EQ(got, expected);
  for (const auto& [at, unit] : out) EXPECT_EQ(at, Time{} + (unit - 1) * 100ms + 500ms) << int{unit};
  const ChannelCounters& c = channel.counters();
  EXPECT_EQ(c.units, 40U);
  EXPECT_EQ(c.cut, 7U);
  EXPECT_EQ(c.delivered, 33U);
  EXPECT_EQ(c.lost + c.overflow, 0U) << "a cut is counted as a cut only";
}

TEST(Outages, UnitsAlreadyOnTheirWayCrossTheWindow) {
  // Entered at 0.5 .. 0.9 s, due at 1.0 .. 1.4 s, inside the window: past the cut, they arrive.
  ChannelConfig up{500ms, 0ns, 0.0};
  up.outages = {{1s, 2s}};
  Channel channel(up, 1);
  const auto out = pulse(channel, Time{}, 10);
  ASSERT_EQ(out.size(), 10U);
  EXPECT_EQ(channel.counters().cut, 0U);
}

TEST(Outages, WindowsAreMeasuredFromTheChannelsOrigin) {
  // The process passes its start as the origin; windows are emulator time, not clock time.
  ChannelConfig up{0ns, 0ns, 0.0};
  up.outages = {{200ms, 400ms}};
  const Time origin = Time{} + 1000s;
  Channel channel(up, 1, origin);
  const auto out = pulse(channel, origin, 6);
  std::vector<std::uint8_t> got;
  for (const auto& [at, unit] : out) got.push_back(unit);
  EXPECT_EQ(got, (std::vector<std::uint8_t>{1, 2, 5, 6}));
  Channel at_epoch(up, 1);
  EXPECT_EQ(pulse(at_epoch, origin, 6).size(), 6U) << "1000 s after its origin: no outage";
}

TEST(Outages, ACutUnitDrawsNothingAndTakesNoTimeOnTheLink) {
  // With loss, jitter and a rate limit on, a run with a window gives exactly the run without it
  // whose sender kept quiet during the window: a cut unit neither draws from the generator nor
  // occupies the link.
  ChannelConfig up{270ms, 20ms, 10e3, 0.3};
  ChannelConfig uncut = up;
  up.outages = {{1s, 2s}};
  Channel cut(up, 9);
  Channel quiet(uncut, 9);
  const auto in_window = [](int unit) { return unit >= 11 && unit <= 20; };
  const auto out = pulse(cut, Time{}, 50);
  EXPECT_EQ(out, pulse(quiet, Time{}, 50, in_window));
  EXPECT_EQ(cut.counters().cut, 10U);
  EXPECT_EQ(cut.counters().lost, quiet.counters().lost);
  EXPECT_GT(cut.counters().lost, 5U) << "the loss draws are in play";
}

class OutageConfig : public tests::TempDirTest {
 protected:
  OutageConfig() : TempDirTest("flatfloor-link") {}
  std::string error_of(const std::string& text) {
    const auto file = write("link.toml", text);
    try {
      load_link_config(file);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
};

TEST_F(OutageConfig, WindowsAreReadPerDirection) {
  const auto file = write("link.toml",
                          "[emulator.uplink]\noutages = [[20.0, 22.0], [30, 30.5]]\n"
                          "[emulator.downlink]\noutages = [[0.0, 0.1]]\n");
  const LinkConfig c = load_link_config(file);
  EXPECT_EQ(c.emulator.uplink.outages, (std::vector<Outage>{{20s, 22s}, {30s, 30500ms}}));
  EXPECT_EQ(c.emulator.downlink.outages, (std::vector<Outage>{{0s, 100ms}}));
  EXPECT_TRUE(LinkConfig{}.emulator.uplink.outages.empty()) << "none by default";
  const LinkConfig shipped = load_link_config(FLATFLOOR_SOURCE_DIR "/config/link.toml");
  EXPECT_TRUE(shipped.emulator.uplink.outages.empty());
  EXPECT_TRUE(shipped.emulator.downlink.outages.empty());
}

TEST_F(OutageConfig, BadWindowsNameFileLineAndWhatWasExpected) {
  const std::string section = "[emulator.uplink]\n\n";
  const auto check = [&](const std::string& value, const std::string& field,
                         const std::string& expected) {
    const std::string what = error_of(section + "outages = " + value + "\n");
    EXPECT_NE(what.find("link.toml:3: " + field + ": expected " + expected), std::string::npos)
        << value << " -> " << what;
  };
  check("[[22.0, 20.0]]", "emulator.uplink.outages[0]", "start < end, got [22, 20]");
  check("[[1.0, 1.0]]", "emulator.uplink.outages[0]", "start < end");
  check("[[0.0, 1.0], [-1.0, 2.0]]", "emulator.uplink.outages[1]", "[start, end] with times in s");
  check("[[0.0, inf]]", "emulator.uplink.outages[0]", "[start, end] with times in s, finite");
  check("[[nan, 1.0]]", "emulator.uplink.outages[0]", "[start, end] with times in s, finite");
  check("[[0.0, 2e9]]", "emulator.uplink.outages[0]", "[start, end] with times in s, finite, 0..1e9");
  check("[[1.0]]", "emulator.uplink.outages[0]", "[start, end], two times in s");
  check("[[1.0, 2.0, 3.0]]", "emulator.uplink.outages[0]", "[start, end], two times in s");
  check("[1.0, 2.0]", "emulator.uplink.outages[0]", "[start, end], two times in s");
  check("[[\"a\", 2.0]]", "emulator.uplink.outages[0]", "[start, end] with times in s");
  check("20.0", "emulator.uplink.outages", "a list of [start, end] windows in s");
}

TEST(UnitSplitter, SplitsAtDelimitersAndCapsLongUnits) {
  UnitSplitter splitter;
  std::vector<Bytes> units;
  const auto collect = [&](std::span<const std::uint8_t> u) { units.emplace_back(u.begin(), u.end()); };
  splitter.feed(Bytes{0, 0, 1, 2, 0, 3}, collect);
  splitter.feed(Bytes{4, 0}, collect);
  ASSERT_EQ(units.size(), 2U);
  EXPECT_EQ(units[0], (Bytes{1, 2}));
  EXPECT_EQ(units[1], (Bytes{3, 4}));
  units.clear();
  splitter.feed(Bytes(UnitSplitter::max_unit + 5, 9), collect);
  splitter.feed(Bytes{0}, collect);
  ASSERT_EQ(units.size(), 2U);
  EXPECT_EQ(units[0].size(), UnitSplitter::max_unit);
  EXPECT_EQ(units[1].size(), 5U);
}

}  // namespace
}  // namespace flatfloor::link
