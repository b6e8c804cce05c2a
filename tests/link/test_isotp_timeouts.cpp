// The ISO-TP sender cannot stay "sending" for ever: a peer that answers flow control "wait" without
// end is cut off after N_WFTmax waits, and a bus that stays busy after N_As; both count as timeouts,
// the channel is idle again and the next PDU goes out. Simulated time, a scripted bus.

#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "flatfloor/link/isotp.hpp"

namespace flatfloor::link {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

// A bus that records what is sent, refuses it while `busy`, and delivers frames queued by the test.
class ScriptedBus final : public can::Bus {
 public:
  bool busy = false;
  std::vector<can::Frame> sent;
  std::deque<can::Frame> incoming;

  can::SendStatus send(const can::Frame& frame) override {
    if (busy) return can::SendStatus::busy;
    sent.push_back(frame);
    return can::SendStatus::sent;
  }
  std::optional<can::Frame> receive() override {
    if (incoming.empty()) return std::nullopt;
    can::Frame f = incoming.front();
    incoming.pop_front();
    return f;
  }
  bool wait_readable(std::chrono::milliseconds) override { return !incoming.empty(); }
  void set_filters(std::span<const can::Filter>) override {}
  void set_error_mask(std::uint32_t) override {}
  can::BusCounters counters() const override { return {}; }

  void flow_control(std::uint8_t status) {
    can::Frame f;
    f.id = 0x101;
    f.dlc = 3;
    f.data[0] = static_cast<std::uint8_t>(0x30 | status);
    incoming.push_back(f);
  }
};

const Bytes pdu(20, 0x42);  // FF + 2 CFs

struct Timeouts : ::testing::Test {
  ScriptedBus bus;
  IsoTpConfig config;  // tx 0x100, rx 0x101, N_Bs = N_As = 1 s, N_WFTmax = 10
  IsoTpClock::time_point now{};

  void poll(IsoTpChannel& channel) { channel.poll(now, [](std::span<const std::uint8_t>) {}); }
};

TEST_F(Timeouts, EndlessWaitStopsAfterNWftMax) {
  config.n_wft_max = 3;
  IsoTpChannel channel(bus, config);
  ASSERT_TRUE(channel.send(pdu, now));
  ASSERT_EQ(bus.sent.size(), 1U);  // the first frame
  for (int k = 1; k <= 3; ++k) {
    now += 900ms;  // within N_Bs each time: only the count of waits ends it
    bus.flow_control(1);
    poll(channel);
    EXPECT_TRUE(channel.sending()) << "wait " << k << " of 3 is taken";
  }
  now += 900ms;
  bus.flow_control(1);
  poll(channel);
  EXPECT_FALSE(channel.sending()) << "the fourth wait is one too many";
  EXPECT_EQ(channel.counters().timeouts, 1U);

  // The count starts again with the next PDU, which goes through.
  ASSERT_TRUE(channel.send(pdu, now));
  bus.flow_control(1);
  poll(channel);
  bus.flow_control(0);
  poll(channel);
  EXPECT_FALSE(channel.sending());
  EXPECT_EQ(channel.counters().sent, 1U);
  EXPECT_EQ(bus.sent.size(), 4U);  // FF, then FF and two CFs
  EXPECT_EQ(channel.counters().busy, 0U);
}

TEST_F(Timeouts, NoWaitAllowedWhenNWftMaxIsZero) {
  config.n_wft_max = 0;
  IsoTpChannel channel(bus, config);
  ASSERT_TRUE(channel.send(pdu, now));
  bus.flow_control(1);
  poll(channel);
  EXPECT_FALSE(channel.sending());
  EXPECT_EQ(channel.counters().timeouts, 1U);
}

TEST_F(Timeouts, ABusThatStaysBusyExpiresNAs) {
  IsoTpChannel channel(bus, config);
  bus.busy = true;
  ASSERT_TRUE(channel.send(pdu, now));
  EXPECT_TRUE(bus.sent.empty());
  now += 1000ms;  // exactly N_As: still allowed
  poll(channel);
  EXPECT_TRUE(channel.sending());
  now += 1ms;
  poll(channel);
  EXPECT_FALSE(channel.sending());
  EXPECT_EQ(channel.counters().timeouts, 1U);

  // A busy bus in the middle of a PDU: the consecutive frame is given up the same way.
  bus.busy = false;
  ASSERT_TRUE(channel.send(pdu, now));
  ASSERT_EQ(bus.sent.size(), 1U);
  bus.busy = true;
  bus.flow_control(0);
  poll(channel);
  EXPECT_TRUE(channel.sending());
  now += 1001ms;
  poll(channel);
  EXPECT_FALSE(channel.sending());
  EXPECT_EQ(channel.counters().timeouts, 2U);

  // And the channel is free for the next PDU.
  bus.busy = false;
  ASSERT_TRUE(channel.send(Bytes{1, 2, 3}, now));
  EXPECT_EQ(channel.counters().sent, 1U);
  EXPECT_EQ(channel.counters().busy, 0U);
}

}  // namespace
}  // namespace flatfloor::link
