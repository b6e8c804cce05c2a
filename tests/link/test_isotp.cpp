// ISO 15765-2 on the loopback bus, in simulated time: single and segmented PDUs both ways, flow
// control with block size and STmin, the wait and overflow statuses, the timeouts, sequence errors
// and malformed frames. The frame bytes are checked against ISO 15765-2's layout, by hand.

#include <gtest/gtest.h>

#include <numeric>
#include <vector>

#include "flatfloor/can/loopback.hpp"
#include "flatfloor/link/isotp.hpp"

namespace flatfloor::link {
namespace {

using Bytes = std::vector<std::uint8_t>;
using namespace std::chrono_literals;

Bytes counting(std::size_t n) {
  Bytes b(n);
  std::iota(b.begin(), b.end(), std::uint8_t{1});
  return b;
}

can::Frame frame(std::uint32_t id, Bytes data) {
  can::Frame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

Bytes payload(const can::Frame& f) { return Bytes(f.data.begin(), f.data.begin() + f.dlc); }

struct Pair : ::testing::Test {
  can::LoopbackBus bus{[] { return std::chrono::nanoseconds(0); }};
  can::LoopbackPort& mainframe_port = bus.open();
  can::LoopbackPort& tom_b_port = bus.open();
  can::LoopbackPort& sniffer = bus.open();  // sees every frame, as candump would
  IsoTpConfig up{0x100, 0x101};
  IsoTpConfig down{0x101, 0x100};
  IsoTpChannel mainframe{mainframe_port, up};
  IsoTpChannel tom_b{tom_b_port, down};
  IsoTpClock::time_point now{};
  std::vector<Bytes> at_mainframe, at_tom_b;

  void poll_both() {
    mainframe.poll(now, [&](std::span<const std::uint8_t> p) { at_mainframe.emplace_back(p.begin(), p.end()); });
    tom_b.poll(now, [&](std::span<const std::uint8_t> p) { at_tom_b.emplace_back(p.begin(), p.end()); });
  }
  void run(int rounds = 8) {
    for (int i = 0; i < rounds; ++i) poll_both();
  }
  std::vector<can::Frame> wire() {
    std::vector<can::Frame> frames;
    while (auto f = sniffer.receive()) frames.push_back(*f);
    return frames;
  }
};

TEST(IsoTpFrames, CountAndLayout) {
  EXPECT_EQ(isotp_frame_count(1), 1U);
  EXPECT_EQ(isotp_frame_count(7), 1U);
  EXPECT_EQ(isotp_frame_count(8), 2U);
  EXPECT_EQ(isotp_frame_count(13), 2U);
  EXPECT_EQ(isotp_frame_count(14), 3U);
  EXPECT_EQ(isotp_frame_count(22), 4U);  // a command frame: 6 + 7 + 7 + 2
  const Bytes pdu = counting(22);
  std::array<std::uint8_t, 8> out{};
  EXPECT_EQ(isotp_frame(pdu, 0, out), 8U);
  EXPECT_EQ(Bytes(out.begin(), out.end()), (Bytes{0x10, 22, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(isotp_frame(pdu, 3, out), 3U);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 3), (Bytes{0x23, 21, 22}));
  const Bytes small = counting(3);
  EXPECT_EQ(isotp_frame(small, 0, out), 4U);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 4), (Bytes{0x03, 1, 2, 3}));
}

TEST(IsoTpFrames, StMinEncoding) {
  EXPECT_EQ(decode_st_min(0), 0us);
  EXPECT_EQ(decode_st_min(0x7F), 127ms);
  EXPECT_EQ(decode_st_min(0xF1), 100us);
  EXPECT_EQ(decode_st_min(0xF9), 900us);
  EXPECT_EQ(decode_st_min(0x80), 127ms) << "reserved";
  EXPECT_EQ(decode_st_min(0xFA), 127ms) << "reserved";
}

TEST_F(Pair, SingleFrameBothWays) {
  ASSERT_TRUE(mainframe.send(counting(7), now));
  ASSERT_TRUE(tom_b.send(counting(2), now));
  run();
  ASSERT_EQ(at_tom_b.size(), 1U);
  EXPECT_EQ(at_tom_b[0], counting(7));
  ASSERT_EQ(at_mainframe.size(), 1U);
  EXPECT_EQ(at_mainframe[0], counting(2));
  EXPECT_EQ(mainframe.counters().sent, 1U);
  EXPECT_EQ(tom_b.counters().received, 1U);
}

TEST_F(Pair, SegmentedPduWithFlowControl) {
  const Bytes pdu = counting(40);
  ASSERT_TRUE(mainframe.send(pdu, now));
  EXPECT_TRUE(mainframe.sending());
  EXPECT_FALSE(mainframe.send(pdu, now)) << "one PDU at a time";
  EXPECT_EQ(mainframe.counters().busy, 1U);
  run();
  ASSERT_EQ(at_tom_b.size(), 1U);
  EXPECT_EQ(at_tom_b[0], pdu);
  EXPECT_FALSE(mainframe.sending());
  const auto frames = wire();
  // FF (bytes 1-6), FC from TOM-B on 0x101, then CFs of 7, 7, 7, 7 and 6 bytes.
  ASSERT_EQ(frames.size(), 7U);
  EXPECT_EQ(frames[0].id, 0x100U);
  EXPECT_EQ(payload(frames[1]), (Bytes{0x30, 0, 0}));
  EXPECT_EQ(frames[1].id, 0x101U);
  EXPECT_EQ(payload(frames[2])[0], 0x21);
  EXPECT_EQ(payload(frames[6]), (Bytes{0x25, 35, 36, 37, 38, 39, 40}));
}

TEST_F(Pair, SequenceNumbersWrapAfterFifteen) {
  const Bytes pdu = counting(isotp_max_pdu);  // 72 bytes: FF + 10 CFs (SN 1..10)
  ASSERT_TRUE(mainframe.send(pdu, now));
  run(20);
  ASSERT_EQ(at_tom_b.size(), 1U);
  EXPECT_EQ(at_tom_b[0], pdu);
  // Reassembly across the SN wrap is checked by feeding the receiver directly.
  IsoTpReceiver rx;
  IsoTpCounters c;
  Bytes ff = {0x10, 0x48, 1, 2, 3, 4, 5, 6};
  EXPECT_EQ(rx.on_frame(ff, now, c), IsoTpReceiver::Event::first_frame);
  for (std::uint8_t k = 1; k <= 9; ++k) {
    EXPECT_EQ(rx.on_frame(Bytes{static_cast<std::uint8_t>(0x20 | k), 0, 0, 0, 0, 0, 0, 0}, now, c),
              IsoTpReceiver::Event::none);
  }
  EXPECT_EQ(rx.on_frame(Bytes{0x2A, 0, 0, 0, 0, 0, 0, 0}, now, c), IsoTpReceiver::Event::complete);
  EXPECT_EQ(rx.pdu().size(), 72U);
}

TEST_F(Pair, BlockSizeAndStMinPaceTheSender) {
  // Identifiers of its own, so that the fixture's channels stay out of it. The receiver asks for
  // blocks of 2 frames, 5 ms apart.
  can::LoopbackPort& port = bus.open();
  IsoTpConfig tx{0x200, 0x201};
  IsoTpConfig rx{0x201, 0x200, false, 2, 5};
  can::LoopbackPort& rx_port = bus.open();
  IsoTpChannel sender(port, tx);
  IsoTpChannel receiver(rx_port, rx);
  std::vector<Bytes> got;
  const auto poll = [&] {
    sender.poll(now, [](std::span<const std::uint8_t>) {});
    receiver.poll(now, [&](std::span<const std::uint8_t> p) { got.emplace_back(p.begin(), p.end()); });
  };
  wire();
  ASSERT_TRUE(sender.send(counting(30), now));  // FF + 4 CFs
  poll();  // FF out, FC back
  poll();  // FC read: CF1 out; the next is 5 ms away
  auto frames = wire();
  ASSERT_EQ(frames.size(), 3U);
  EXPECT_EQ(payload(frames[1]), (Bytes{0x30, 2, 5}));
  EXPECT_EQ(payload(frames[2])[0], 0x21);
  ASSERT_TRUE(sender.next_deadline());
  EXPECT_EQ(*sender.next_deadline(), now + 5ms);
  now += 4ms;
  poll();
  EXPECT_TRUE(wire().empty()) << "STmin not yet elapsed";
  now += 1ms;
  poll();  // CF2 ends the block: the receiver sends FC again
  poll();
  frames = wire();
  ASSERT_GE(frames.size(), 2U);
  EXPECT_EQ(payload(frames[0])[0], 0x22);
  EXPECT_EQ(payload(frames[1]), (Bytes{0x30, 2, 5}));
  now += 5ms;
  poll();
  now += 5ms;
  poll();
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0], counting(30));
}

TEST_F(Pair, WaitOverflowAndTimeout) {
  // A peer that answers "wait", then "overflow": the sender gives up, counted as refused.
  can::LoopbackPort& fake_peer = bus.open();
  ASSERT_TRUE(mainframe.send(counting(20), now));
  wire();
  fake_peer.send(frame(0x101, {0x31, 0, 0}));
  now += 900ms;
  mainframe.poll(now, [](std::span<const std::uint8_t>) {});
  now += 900ms;  // 1.8 s after the FF, but the wait restarted N_Bs
  mainframe.poll(now, [](std::span<const std::uint8_t>) {});
  EXPECT_TRUE(mainframe.sending());
  fake_peer.send(frame(0x101, {0x32, 0, 0}));
  mainframe.poll(now, [](std::span<const std::uint8_t>) {});
  EXPECT_FALSE(mainframe.sending());
  EXPECT_EQ(mainframe.counters().refused, 1U);
  // No flow control at all: N_Bs expires.
  while (tom_b_port.receive()) {
  }
  ASSERT_TRUE(mainframe.send(counting(20), now));
  while (tom_b_port.receive()) {
  }  // TOM-B never sees the FF
  now += 1001ms;
  mainframe.poll(now, [](std::span<const std::uint8_t>) {});
  EXPECT_FALSE(mainframe.sending());
  EXPECT_EQ(mainframe.counters().timeouts, 1U);
  fake_peer.send(frame(0x101, {0x30, 0, 0}));
  mainframe.poll(now, [](std::span<const std::uint8_t>) {});
  EXPECT_EQ(mainframe.counters().malformed, 1U) << "flow control out of context";
}

TEST_F(Pair, ReceiverFaults) {
  can::LoopbackPort& fake_peer = bus.open();
  const auto poll = [&] {
    tom_b.poll(now, [&](std::span<const std::uint8_t> p) { at_tom_b.emplace_back(p.begin(), p.end()); });
  };
  // A CF without FF, an SF of length 0, an SF longer than its DLC, an FF of 7 bytes, an unknown PCI.
  for (const Bytes& bad : {Bytes{0x21, 1}, Bytes{0x00}, Bytes{0x05, 1, 2}, Bytes{0x10, 7, 1, 2, 3, 4, 5, 6},
                           Bytes{0x10, 9, 1, 2}, Bytes{0x45, 0}, Bytes{}}) {
    fake_peer.send(frame(0x100, bad));
  }
  poll();
  EXPECT_EQ(tom_b.counters().malformed, 7U);
  // An FF too long for a link frame: flow control "overflow" goes back.
  wire();
  fake_peer.send(frame(0x100, {0x10, 200, 1, 2, 3, 4, 5, 6}));
  poll();
  EXPECT_EQ(tom_b.counters().overflows, 1U);
  const auto frames = wire();
  ASSERT_EQ(frames.size(), 2U);
  EXPECT_EQ(payload(frames[1]), (Bytes{0x32, 0, 0}));
  // A CF out of order ends the reception.
  fake_peer.send(frame(0x100, {0x10, 20, 1, 2, 3, 4, 5, 6}));
  fake_peer.send(frame(0x100, {0x22, 1, 2, 3, 4, 5, 6, 7}));
  fake_peer.send(frame(0x100, {0x21, 1, 2, 3, 4, 5, 6, 7}));
  poll();
  EXPECT_EQ(tom_b.counters().sequence_errors, 1U);
  EXPECT_EQ(tom_b.counters().malformed, 8U) << "the CF after the abort has no FF";
  // A CF too short for what remains.
  fake_peer.send(frame(0x100, {0x10, 9, 1, 2, 3, 4, 5, 6}));
  fake_peer.send(frame(0x100, {0x21, 7}));
  poll();
  EXPECT_EQ(tom_b.counters().malformed, 9U);
  // A reception interrupted by a new SF loses the old PDU, keeps the new one.
  fake_peer.send(frame(0x100, {0x10, 9, 1, 2, 3, 4, 5, 6}));
  fake_peer.send(frame(0x100, {0x01, 0x55}));
  poll();
  ASSERT_EQ(at_tom_b.size(), 1U);
  EXPECT_EQ(at_tom_b[0], (Bytes{0x55}));
  // N_Cr: the next CF never comes.
  fake_peer.send(frame(0x100, {0x10, 9, 1, 2, 3, 4, 5, 6}));
  poll();
  ASSERT_TRUE(tom_b.next_deadline());
  now += 1001ms;
  poll();
  EXPECT_EQ(tom_b.counters().timeouts, 1U);
  EXPECT_FALSE(tom_b.next_deadline());
  // Frames on other identifiers, remote and error frames are not the channel's.
  fake_peer.send(frame(0x300, {0x01, 1}));
  EXPECT_EQ(at_tom_b.size(), 1U);
}

TEST_F(Pair, EmptyOrOversizedPduIsNotSent) {
  EXPECT_FALSE(mainframe.send({}, now));
  EXPECT_FALSE(mainframe.send(counting(isotp_max_pdu + 1), now));
  EXPECT_FALSE(mainframe.sending());
}

}  // namespace
}  // namespace flatfloor::link
