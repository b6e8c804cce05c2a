// The SocketCAN Bus on real kernel CAN: vcan0 and vcan1, natively where the kernel has them, else
// inside tests/rig/vcan-run. Without AF_CAN every test FAILS, saying so: a suite that skips
// silently would pass without testing anything. A test whose subject is an option the kernel (or
// qemu-user, running the aarch64 build) lacks is skipped, naming the option and its cost: the bus
// opens without it (socket_options.hpp). Registered with the ctest label "vcan".
//
//   tests/rig/vcan-run build/bin/test_socketcan
//   tests/rig/vcan-run ctest --test-dir build-aarch64 -L vcan    # the vehicle's build, qemu-aarch64

#include <gtest/gtest.h>
#include <linux/can.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "flatfloor/can/error_frame.hpp"
#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/link/isotp.hpp"

namespace flatfloor::can {
namespace {

using namespace std::chrono_literals;

// The bus's report of `option`, if this kernel lacks it.
const MissingOption* missing(const SocketCanBus& bus, const std::string& option) {
  for (const auto& m : bus.missing_options())
    if (m.option == option) return &m;
  return nullptr;
}

#define SKIP_WITHOUT(bus, option)                                                        \
  if (const auto* m = missing(bus, option)) GTEST_SKIP() << describe(*m, "vcan0")

Frame data_frame(std::uint32_t id, bool extended = false, bool remote = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.remote = remote;
  f.dlc = remote ? 0 : 3;
  f.data[0] = 0x11;
  f.data[1] = 0x22;
  f.data[2] = 0x33;
  return f;
}

class SocketCan : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      tx = std::make_unique<SocketCanBus>("vcan0");
      rx = std::make_unique<SocketCanBus>("vcan0");
      other = std::make_unique<SocketCanBus>("vcan1");
    } catch (const std::system_error& e) {
      FAIL() << e.what() << "\nThe SocketCAN suite needs vcan0 and vcan1 (ip link add dev vcan0 "
                            "type vcan); on a host without kernel CAN run it in tests/rig/vcan-run.";
    }
  }

  // Waits (up to 2 s per frame) for the frames the test expects, then checks that none follow.
  std::vector<Frame> drain(SocketCanBus& bus, std::size_t expected) {
    std::vector<Frame> got;
    while (got.size() < expected && bus.wait_readable(2000ms)) {
      while (auto f = bus.receive()) got.push_back(*f);
    }
    while (auto f = bus.receive()) got.push_back(*f);
    return got;
  }

  std::unique_ptr<SocketCanBus> tx, rx, other;
};

TEST_F(SocketCan, SendsAndReceivesEveryFrameKindWithKernelTimestamps) {
  if (missing(*rx, "SO_TIMESTAMPNS")) SKIP_WITHOUT(*rx, "SO_TIMESTAMP");
  // Microseconds where only SO_TIMESTAMP is there.
  const auto before = std::chrono::floor<std::chrono::microseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  const std::vector<Frame> sent = {data_frame(0x123), data_frame(0x1ABCDEF0, true),
                                   data_frame(0x124, false, true)};
  for (const Frame& f : sent) ASSERT_EQ(tx->send(f), SendStatus::sent);
  const auto got = drain(*rx, sent.size());
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i], sent[i]);
    EXPECT_GE(got[i].timestamp, std::chrono::duration_cast<std::chrono::nanoseconds>(before))
        << "SO_TIMESTAMPNS: the kernel's receive time, on CLOCK_REALTIME";
  }
  EXPECT_LE(got[0].timestamp, got[2].timestamp);
  EXPECT_TRUE(drain(*other, 0).empty()) << "vcan1 is another bus";
  EXPECT_EQ(rx->counters().received, 3U);
  EXPECT_EQ(tx->counters().sent, 3U);
}

TEST_F(SocketCan, NonBlockingReceiveAndWait) {
  EXPECT_FALSE(rx->receive());
  EXPECT_FALSE(rx->wait_readable(0ms));
  ASSERT_EQ(tx->send(data_frame(0x321)), SendStatus::sent);
  EXPECT_TRUE(rx->wait_readable(2000ms));
  EXPECT_TRUE(rx->receive());
  EXPECT_FALSE(rx->receive());
}

TEST_F(SocketCan, FiltersFollowTheEffRtrMaskRules) {
  const std::vector<Filter> filters = {
      {0x123, eff_flag | rtr_flag | sff_mask},  // 11-bit data frames 0x123 only
      {0x00000456 | eff_flag, eff_flag | eff_mask},  // the 29-bit 0x456 only, data or remote
      {0x200 | rtr_flag, rtr_flag | 0x700},    // remote frames 0x200..0x2FF, either format
  };
  rx->set_filters(filters);
  const std::vector<std::pair<Frame, bool>> cases = {
      {data_frame(0x123), true},
      {data_frame(0x123, true), false},
      {data_frame(0x123, false, true), false},
      {data_frame(0x456, true), true},
      {data_frame(0x456, true, true), true},
      {data_frame(0x456), false},
      {data_frame(0x2AB, false, true), true},
      {data_frame(0x2AB), false},
      {data_frame(0x000002AB, true, true), true},
  };
  std::vector<Frame> expected;
  for (const auto& [frame, passes] : cases) {
    ASSERT_EQ(tx->send(frame), SendStatus::sent);
    if (passes) expected.push_back(frame);
    // The loopback implementation must agree with the kernel on every case.
    bool any = false;
    for (const Filter& f : filters) any = any || matches(f, frame);
    EXPECT_EQ(any, passes) << "frame " << std::hex << raw_id(frame);
  }
  EXPECT_EQ(drain(*rx, expected.size()), expected);
}

TEST_F(SocketCan, InvertedAndEmptyFilters) {
  const Filter not_123{0x123 | inv_filter, sff_mask};
  rx->set_filters(std::span<const Filter>(&not_123, 1));
  tx->send(data_frame(0x123));
  tx->send(data_frame(0x124));
  const auto got = drain(*rx, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].id, 0x124U);
  rx->set_filters({});
  tx->send(data_frame(0x125));
  EXPECT_FALSE(rx->wait_readable(200ms)) << "an empty filter list receives nothing";
}

TEST_F(SocketCan, ErrorFramesAreDeliveredByMaskAndDecoded) {
  rx->set_error_mask(error_class::controller | error_class::bus_off);
  SKIP_WITHOUT(*rx, "CAN_RAW_ERR_FILTER");
  const Filter none_of_the_data{0x7FF, eff_flag | rtr_flag | sff_mask};
  rx->set_filters(std::span<const Filter>(&none_of_the_data, 1));
  // A controller's report, forged from a raw socket as can-utils' cansend would.
  Frame passive;
  passive.error = true;
  passive.id = error_class::controller | error_class::counters;
  passive.dlc = 8;
  passive.data[1] = 0x20;  // CAN_ERR_CRTL_TX_PASSIVE
  passive.data[6] = 135;
  Frame ack;
  ack.error = true;
  ack.id = error_class::no_ack;
  ack.dlc = 8;
  ASSERT_EQ(tx->send(ack), SendStatus::sent);
  ASSERT_EQ(tx->send(passive), SendStatus::sent);
  const auto got = drain(*rx, 1);
  ASSERT_EQ(got.size(), 1U) << "no-ack is outside the mask";
  const auto report = decode_error(got[0]);
  ASSERT_TRUE(report);
  EXPECT_EQ(report->state, BusState::passive);
  EXPECT_EQ(report->tx_errors, 135);
  EXPECT_EQ(rx->counters().error_frames, 1U);
}

TEST_F(SocketCan, ReceiveQueueOverflowIsCounted) {
  SKIP_WITHOUT(*rx, "SO_RXQ_OVFL");
  rx->set_receive_buffer(1);  // the kernel's minimum: a few frames
  constexpr std::uint64_t burst = 2000;
  for (std::uint64_t i = 0; i < burst; ++i) {
    ASSERT_NE(tx->send(data_frame(static_cast<std::uint32_t>(i & 0x7FF))), SendStatus::error);
  }
  std::uint64_t received = drain(*rx, 1).size();
  // SO_RXQ_OVFL rides on the next frame received, so one more reports the drops of the burst.
  tx->send(data_frame(0x7FF));
  received += drain(*rx, 1).size();
  const BusCounters c = rx->counters();
  EXPECT_GT(c.rx_dropped, 0U);
  EXPECT_EQ(received, c.received);
  EXPECT_EQ(c.received + c.rx_dropped, tx->counters().sent);
}

TEST_F(SocketCan, FullTransmitQueueNeverBlocksAndIsAccounted) {
  tx->set_send_buffer(1);
  constexpr std::uint64_t burst = 20000;
  for (std::uint64_t i = 0; i < burst; ++i) {
    ASSERT_NE(tx->send(data_frame(0x100)), SendStatus::error);
  }
  const BusCounters c = tx->counters();
  // Whether vcan ever answers ENOBUFS depends on the kernel; the accounting holds either way.
  EXPECT_EQ(c.sent + c.tx_dropped, burst);
  EXPECT_GE(c.tx_retries, c.tx_dropped * SocketCanBus::max_send_retries);
  std::printf("burst of %llu: %llu sent, %llu retries, %llu dropped\n",
              static_cast<unsigned long long>(burst), static_cast<unsigned long long>(c.sent),
              static_cast<unsigned long long>(c.tx_retries),
              static_cast<unsigned long long>(c.tx_dropped));
}

// The kernel refuses a CAN frame with ENOBUFS only when a queueing discipline drops it on enqueue:
// can_send() returns net_xmit_errno(NET_XMIT_DROP). vcan's own qdisc is noqueue, which never
// fills (the burst above), so this fixture shapes vcan1 with a token bucket whose bucket and queue
// hold one 16-byte frame each (CAN_MTU) at 8 kbit/s: one frame every 16 ms gets through, the rest
// are dropped. Deleting the root qdisc gives vcan1 back its noqueue. Needs sch_tbf in the guest
// (tests/rig/prepare.sh's modules) and root for tc.
class SocketCanFullQueue : public SocketCan {
 protected:
  void SetUp() override {
    SocketCan::SetUp();
    if (HasFatalFailure()) return;
    ASSERT_NO_FATAL_FAILURE(tc("qdisc replace dev vcan1 root tbf rate 8kbit burst 16 limit 16"));
    shaped_ = true;
    sender = std::make_unique<SocketCanBus>("vcan1");
  }

  void TearDown() override {
    if (shaped_) unshape();
  }

  void unshape() {
    shaped_ = false;
    tc("qdisc del dev vcan1 root");
  }

  static void tc(const std::string& arguments) {
    const std::string command = "tc " + arguments;
    const int status = std::system(command.c_str());
    ASSERT_EQ(status, 0) << command << " failed (wait status " << status
                         << "): needs root and sch_tbf, which the rig loads (tests/rig/prepare.sh's "
                            "modules; a rig cache from before it: rm build/rig/kernel-*/complete)";
  }

  std::unique_ptr<SocketCanBus> sender;  // on vcan1; the fixture's `other` listens there

 private:
  bool shaped_ = false;
};

TEST_F(SocketCanFullQueue, KernelEnobufsIsRetriedBoundedlyThenCountedAsDropped) {
  constexpr std::uint64_t burst = 200;
  for (std::uint64_t i = 0; i < burst; ++i) {
    ASSERT_NE(sender->send(data_frame(0x100)), SendStatus::error) << "frame " << i;
  }
  const BusCounters c = sender->counters();
  std::printf("tbf-shaped burst of %llu: %llu sent, %llu retries, %llu dropped\n",
              static_cast<unsigned long long>(burst), static_cast<unsigned long long>(c.sent),
              static_cast<unsigned long long>(c.tx_retries),
              static_cast<unsigned long long>(c.tx_dropped));
  // Every call came back with its frame accounted exactly once: none blocked, none vanished.
  EXPECT_EQ(c.sent + c.tx_dropped, burst);
  // The first frame leaves on the bucket's token and the second waits in the one-frame queue.
  EXPECT_GE(c.sent, 2U);
  EXPECT_GT(c.tx_dropped, 0U) << "the full queue was never hit";
  // A dropped frame used up exactly its retries; a frame that got in after waiting used fewer.
  EXPECT_GE(c.tx_retries, c.tx_dropped * SocketCanBus::max_send_retries);
  EXPECT_LE(c.tx_retries, burst * SocketCanBus::max_send_retries);

  // What the kernel answers underneath: at most one frame fits (a token or the queue's slot), so
  // writes straight on the socket soon fail, and with ENOBUFS (a full send buffer would be EAGAIN).
  can_frame raw{};
  raw.can_id = 0x100;
  std::uint64_t raw_sent = 0;
  int raw_errno = 0;
  for (int i = 0; i < 100 && raw_errno == 0; ++i) {
    if (write(sender->fd(), &raw, sizeof raw) == static_cast<ssize_t>(sizeof raw)) {
      ++raw_sent;
    } else {
      raw_errno = errno;
    }
  }
  EXPECT_EQ(raw_errno, ENOBUFS) << std::strerror(raw_errno);

  // The kernel echoes a frame to the bus's other sockets only once the qdisc took it: the listener
  // sees exactly the frames counted as sent, none of those counted as dropped.
  EXPECT_EQ(drain(*other, c.sent + raw_sent).size(), c.sent + raw_sent);

  ASSERT_NO_FATAL_FAILURE(unshape());
  constexpr std::uint64_t after = 10;
  for (std::uint64_t i = 0; i < after; ++i) {
    ASSERT_EQ(sender->send(data_frame(0x101)), SendStatus::sent);
  }
  const BusCounters restored = sender->counters();
  EXPECT_EQ(restored.sent, c.sent + after);
  EXPECT_EQ(restored.tx_retries, c.tx_retries) << "noqueue never refuses";
  EXPECT_EQ(restored.tx_dropped, c.tx_dropped);
  EXPECT_EQ(drain(*other, after).size(), after);
}

TEST_F(SocketCan, IsoTpLinkFrameCrossesTheKernelBus) {
  using flatfloor::link::IsoTpChannel;
  using flatfloor::link::IsoTpClock;
  IsoTpChannel mainframe(*tx, flatfloor::link::IsoTpConfig{0x100, 0x101});
  IsoTpChannel tom_b(*rx, flatfloor::link::IsoTpConfig{0x101, 0x100});
  std::vector<std::uint8_t> pdu(44);
  for (std::size_t i = 0; i < pdu.size(); ++i) pdu[i] = static_cast<std::uint8_t>(i * 7);
  ASSERT_TRUE(mainframe.send(pdu, IsoTpClock::now()));
  std::vector<std::uint8_t> got;
  const auto give_up = IsoTpClock::now() + 5s;
  while (got.empty() && IsoTpClock::now() < give_up) {
    rx->wait_readable(10ms);
    tom_b.poll(IsoTpClock::now(), [&](std::span<const std::uint8_t> p) { got.assign(p.begin(), p.end()); });
    mainframe.poll(IsoTpClock::now(), [](std::span<const std::uint8_t>) {});
  }
  EXPECT_EQ(got, pdu);
  EXPECT_EQ(mainframe.counters().sent, 1U);
}

// The rig's kernel has every option; qemu-user lacks some, and the bus opens all the same and says
// which (each once, with its cost).
TEST_F(SocketCan, MissingOptionsAreReportedNotFatal) {
  rx->set_filters({});
  rx->set_error_mask(error_class::all);
  for (const auto& m : rx->missing_options()) {
    std::printf("%s\n", describe(m, "vcan0").c_str());
    EXPECT_FALSE(m.reason.empty());
    EXPECT_FALSE(m.cost.empty());
  }
#if defined(__x86_64__)
  EXPECT_TRUE(rx->missing_options().empty()) << "the host build runs on the rig's own kernel";
#endif
}

TEST(SocketCanOpen, UnknownInterfaceIsAClearError) {
  try {
    SocketCanBus bus("nosuchcan9");
    FAIL() << "opened an interface that does not exist";
  } catch (const std::system_error& e) {
    const std::string what = e.what();
    if (e.code().value() == EAFNOSUPPORT) {
      FAIL() << what << "\nRun the SocketCAN suite in tests/rig/vcan-run.";
    }
    EXPECT_NE(what.find("nosuchcan9"), std::string::npos) << what;
    EXPECT_NE(what.find("SIOCGIFINDEX"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace flatfloor::can
