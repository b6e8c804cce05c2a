// The CAN Bus on the in-process loopback: SocketCAN's filter rule (EFF/RTR mask cases, inversion),
// delivery to the other ports only, error frames by mask and their decoding, the drop counter.

#include <gtest/gtest.h>

#include <vector>

#include "flatfloor/can/error_frame.hpp"
#include "flatfloor/can/loopback.hpp"

namespace flatfloor::can {
namespace {

Frame data_frame(std::uint32_t id, bool extended = false, bool remote = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.remote = remote;
  f.dlc = 2;
  f.data[0] = 0xAB;
  f.data[1] = 0xCD;
  return f;
}

TEST(Filter, RawIdCarriesTheFlags) {
  EXPECT_EQ(raw_id(data_frame(0x123)), 0x123U);
  EXPECT_EQ(raw_id(data_frame(0x123, true)), 0x80000123U);
  EXPECT_EQ(raw_id(data_frame(0x123, false, true)), 0x40000123U);
  EXPECT_EQ(raw_id(data_frame(0xFFFF)), 0x7FFU) << "an 11-bit id keeps 11 bits";
}

TEST(Filter, MaskWithoutFlagsPassesBothFormats) {
  const Filter f{0x123, sff_mask};
  EXPECT_TRUE(matches(f, data_frame(0x123)));
  EXPECT_TRUE(matches(f, data_frame(0x123, true)));
  EXPECT_TRUE(matches(f, data_frame(0x123, false, true)));
  EXPECT_FALSE(matches(f, data_frame(0x124)));
}

TEST(Filter, EffAndRtrInTheMaskSelectFormatAndKind) {
  const Filter only_sff_data{0x123, eff_flag | rtr_flag | sff_mask};
  EXPECT_TRUE(matches(only_sff_data, data_frame(0x123)));
  EXPECT_FALSE(matches(only_sff_data, data_frame(0x123, true)));
  EXPECT_FALSE(matches(only_sff_data, data_frame(0x123, false, true)));
  const Filter only_eff{0x123 | eff_flag, eff_flag | eff_mask};
  EXPECT_TRUE(matches(only_eff, data_frame(0x123, true)));
  EXPECT_FALSE(matches(only_eff, data_frame(0x123)));
  const Filter only_remote{0x123 | rtr_flag, rtr_flag | sff_mask};
  EXPECT_TRUE(matches(only_remote, data_frame(0x123, false, true)));
  EXPECT_FALSE(matches(only_remote, data_frame(0x123)));
  const Filter range{0x120, 0x7F0};
  EXPECT_TRUE(matches(range, data_frame(0x12F)));
  EXPECT_FALSE(matches(range, data_frame(0x130)));
}

TEST(Filter, InvertedFilterPassesEverythingElse) {
  const Filter not_123{0x123 | inv_filter, sff_mask};
  EXPECT_FALSE(matches(not_123, data_frame(0x123)));
  EXPECT_TRUE(matches(not_123, data_frame(0x124)));
}

TEST(Loopback, DeliversToOtherPortsThroughTheirFilters) {
  LoopbackBus bus([] { return std::chrono::nanoseconds(42); });
  LoopbackPort& a = bus.open();
  LoopbackPort& b = bus.open();
  LoopbackPort& c = bus.open();
  const Filter only_200{0x200, eff_flag | rtr_flag | sff_mask};
  c.set_filters(std::span<const Filter>(&only_200, 1));
  ASSERT_EQ(a.send(data_frame(0x100)), SendStatus::sent);
  EXPECT_FALSE(a.receive()) << "no echo of one's own frames";
  const auto got = b.receive();
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, data_frame(0x100));
  EXPECT_EQ(got->timestamp, std::chrono::nanoseconds(42));
  EXPECT_FALSE(c.wait_readable(std::chrono::milliseconds(0)));
  a.send(data_frame(0x200));
  EXPECT_TRUE(c.wait_readable(std::chrono::milliseconds(0)));
  EXPECT_EQ(c.receive()->id, 0x200U);
  EXPECT_EQ(b.receive()->id, 0x200U);
  b.set_filters({});
  a.send(data_frame(0x300));
  EXPECT_FALSE(b.receive()) << "an empty filter list receives nothing";
  Frame too_long = data_frame(1);
  too_long.dlc = 9;
  EXPECT_EQ(a.send(too_long), SendStatus::error);
  EXPECT_EQ(a.counters().sent, 3U);
  EXPECT_EQ(b.counters().received, 2U);
}

TEST(Loopback, FullQueueDropsAndCounts) {
  LoopbackBus bus;
  LoopbackPort& tx = bus.open();
  LoopbackPort& rx = bus.open();
  const std::size_t sent = LoopbackPort::queue_capacity + 10;
  for (std::size_t i = 0; i < sent; ++i) tx.send(data_frame(static_cast<std::uint32_t>(i & 0x7FF)));
  std::size_t received = 0;
  while (auto f = rx.receive()) {
    EXPECT_EQ(f->id, received) << "the oldest frames survive, in order";
    ++received;
  }
  EXPECT_EQ(received, LoopbackPort::queue_capacity);
  EXPECT_EQ(rx.counters().rx_dropped, 10U);
}

TEST(Loopback, ErrorFramesReachOnlyPortsThatAskForTheirClass) {
  LoopbackBus bus;
  LoopbackPort& quiet = bus.open();
  LoopbackPort& watcher = bus.open();
  watcher.set_error_mask(error_class::bus_off | error_class::controller);
  Frame passive;
  passive.id = error_class::controller | error_class::counters;
  passive.dlc = 8;
  passive.data[1] = 0x20;  // CAN_ERR_CRTL_TX_PASSIVE
  passive.data[6] = 130;
  passive.data[7] = 4;
  bus.inject_error(passive);
  Frame ack;
  ack.id = error_class::no_ack;
  ack.dlc = 8;
  bus.inject_error(ack);
  EXPECT_FALSE(quiet.receive());
  const auto got = watcher.receive();
  ASSERT_TRUE(got);
  EXPECT_TRUE(got->error);
  EXPECT_FALSE(watcher.receive()) << "no-ack is not in the mask";
  EXPECT_EQ(watcher.counters().error_frames, 1U);
  const auto report = decode_error(*got);
  ASSERT_TRUE(report);
  EXPECT_EQ(report->state, BusState::passive);
  EXPECT_EQ(report->tx_errors, 130);
  EXPECT_EQ(report->rx_errors, 4);
}

TEST(ErrorFrame, DecodesStatesCountersAndRestart) {
  EXPECT_FALSE(decode_error(data_frame(0x100)));
  Frame f;
  f.error = true;
  f.id = error_class::bus_off;
  EXPECT_EQ(decode_error(f)->state, BusState::bus_off);
  f.id = error_class::controller;
  f.data[1] = 0x04;  // RX warning
  EXPECT_EQ(decode_error(f)->state, BusState::warning);
  f.data[1] = 0x01;  // RX overflow
  EXPECT_TRUE(decode_error(f)->controller_overflow);
  EXPECT_EQ(decode_error(f)->state, BusState::active);
  f.id = error_class::counters;
  f.data[6] = 100;
  f.data[7] = 0;
  EXPECT_EQ(decode_error(f)->state, BusState::warning) << "96 and above: warning";
  f.data[7] = 128;
  EXPECT_EQ(decode_error(f)->state, BusState::passive) << "128 and above: passive";
  f.id = error_class::restarted;
  const auto restarted = decode_error(f);
  EXPECT_TRUE(restarted->restarted);
  EXPECT_FALSE(restarted->tx_errors) << "no counters without the counters class";
}

}  // namespace
}  // namespace flatfloor::can
