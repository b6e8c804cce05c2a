// The device protocol's frames byte by byte (docs/can.md, worked out by hand), the decoders'
// checks, and the project's decoder against config/flatfloor.dbc read by an independent reader.

#include "flatfloor/drivers/protocol.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "dbc.hpp"

namespace flatfloor::drivers {
namespace {

std::vector<int> bytes(const can::Frame& f) {
  return {f.data.begin(), f.data.begin() + f.dlc};
}

TEST(DeviceProtocol, IdentifiersAreFunctionCodePlusNodeId) {
  const NodeIds n;
  EXPECT_EQ(encode_sync(1).id, 0x080U);
  EXPECT_EQ(encode_emergency(n.counters, {}).id, 0x090U);
  EXPECT_EQ(encode_counter_status(n.counters, {0, 0, 1}).id, 0x190U);
  EXPECT_EQ(encode_counter_load(n.counters, {{LoadRecord{1, 1}}, 1}).id, 0x210U);
  EXPECT_EQ(encode_counter_readback(n.counters, {1, {}, 3}).id, 0x290U);
  EXPECT_EQ(encode_control(function::rpdo2, n.counters, Control::all_off).id, 0x310U);
  EXPECT_EQ(encode_dac_set(n.dacs, {}).id, 0x211U);
  EXPECT_EQ(encode_resolver_angles(n.resolvers, {}).id, 0x192U);
  EXPECT_EQ(encode_inertial_sample(n.inertial, {0, 6, 1, {}}).id, 0x193U);
  EXPECT_EQ(encode_nav_fix(n.navigation, {}).id, 0x194U);
  EXPECT_EQ(encode_heartbeat(n.navigation, NodeState::operational).id, 0x714U);
}

TEST(DeviceProtocol, FramesByteByByte) {
  EXPECT_EQ(bytes(encode_sync(7)), (std::vector<int>{7}));
  // Channel 3 for 300 ticks (0x012C), channel 40 for 1: little-endian counts.
  EXPECT_EQ(bytes(encode_counter_load(0x10, {{LoadRecord{3, 300}, LoadRecord{40, 1}}, 2})),
            (std::vector<int>{3, 0x2C, 0x01, 40, 0x01, 0x00}));
  // Channels 1 and 10 on (bits 0 and 9), 258 accepted, SYNC 5.
  EXPECT_EQ(bytes(encode_counter_status(0x10, {0x201, 258, 5})),
            (std::vector<int>{0x01, 0x02, 0, 0, 0, 0x02, 0x01, 5}));
  EXPECT_EQ(bytes(encode_counter_readback(0x10, {40, {9, 0, 0}, 1})), (std::vector<int>{40, 9, 0}));
  // -2047 = 0xF801, 2047 = 0x07FF.
  EXPECT_EQ(bytes(encode_dac_set(0x11, {-2047, 2047, 1})),
            (std::vector<int>{0x01, 0xF8, 0xFF, 0x07, 0x01, 0x00}));
  EXPECT_EQ(bytes(encode_dac_output(0x11, {{0, 0, -1}, 0})),
            (std::vector<int>{0, 0, 0, 0, 0xFF, 0xFF, 0}));
  EXPECT_EQ(bytes(encode_resolver_angles(0x12, {{0xFFF0, 0x1000, 0}, 240})),
            (std::vector<int>{0xF0, 0xFF, 0x00, 0x10, 0, 0, 240}));
  // Sample 2 of 6: (2 | (6 - 1) << 4) = 0x52.
  EXPECT_EQ(bytes(encode_inertial_sample(0x13, {2, 6, 9, {-2, 3, 256}})),
            (std::vector<int>{0x52, 9, 0xFE, 0xFF, 3, 0, 0x00, 0x01}));
  EXPECT_EQ(bytes(encode_nav_fix(0x14, {no_fix, 1, -1, 3})),
            (std::vector<int>{0x00, 0x80, 1, 0, 0xFF, 0xFF, 3}));
  EXPECT_EQ(bytes(encode_emergency(0x11, {emergency_code::output_current, 1})),
            (std::vector<int>{0x10, 0x23, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_heartbeat(0x14, NodeState::operational)), (std::vector<int>{5}));
}

TEST(DeviceProtocol, DecodersRejectWrongLengthsAndOutOfRangeValues) {
  CounterLoad load;
  auto f = encode_counter_load(0x10, {{LoadRecord{1, 5}}, 1});
  f.dlc = 4;
  EXPECT_EQ(decode_counter_load(f, load), FrameError::bad_length);
  EXPECT_EQ(decode_counter_load(encode_counter_load(0x10, {{LoadRecord{0, 5}}, 1}), load),
            FrameError::out_of_range);
  EXPECT_EQ(decode_counter_load(encode_counter_load(0x10, {{LoadRecord{41, 5}}, 1}), load),
            FrameError::out_of_range);
  onboard::DacCounts dacs{};
  auto d = encode_dac_set(0x11, {});
  d.data[4] = 0x00;
  d.data[5] = 0x08;  // 2048
  EXPECT_EQ(decode_dac_set(d, dacs), FrameError::out_of_range);
  std::uint8_t counter = 0;
  EXPECT_EQ(decode_sync(encode_sync(0), counter), FrameError::out_of_range);
  EXPECT_EQ(decode_sync(encode_sync(241), counter), FrameError::out_of_range);
  InertialSample s;
  auto i = encode_inertial_sample(0x13, {0, 2, 1, {}});
  i.data[0] = 0x12;  // index 2 of 2
  EXPECT_EQ(decode_inertial_sample(i, s), FrameError::out_of_range);
  NodeState state{};
  EXPECT_EQ(decode_heartbeat(encode_heartbeat(0x10, static_cast<NodeState>(0x33)), state),
            FrameError::out_of_range);
  CounterReadback r;
  auto rb = encode_counter_readback(0x10, {2, {}, 3});
  EXPECT_EQ(decode_counter_readback(rb, r), FrameError::out_of_range) << "not a group start";
  EXPECT_EQ(next_sync_counter(240), 1);
}

// One frame of every kind: the project's decoder and the DBC agree on the name and on every
// signal, and the DBC's length is the frame's (or its longest form).
TEST(DeviceProtocol, TheDecoderAgreesWithTheDbc) {
  const testing::Dbc dbc(FLATFLOOR_SOURCE_DIR "/config/flatfloor.dbc");
  const NodeIds n;
  const std::vector<can::Frame> frames = {
      encode_sync(17),
      encode_counter_load(n.counters, {{LoadRecord{3, 300}, LoadRecord{40, 65535}}, 2}),
      encode_counter_load(n.counters, {{LoadRecord{7, 12}}, 1}),
      encode_control(function::rpdo2, n.counters, Control::read_back),
      encode_counter_status(n.counters, {0xFFFFFFFFFFULL, 65535, 240}),
      encode_counter_readback(n.counters, {1, {10, 20, 30}, 3}),
      encode_counter_readback(n.counters, {40, {5, 0, 0}, 1}),
      encode_dac_set(n.dacs, {-2047, 0, 2047}),
      encode_dac_output(n.dacs, {{-5, 6, -7}, 0}),
      encode_resolver_angles(n.resolvers, {{65535, 0, 4096}, 1}),
      encode_inertial_sample(n.inertial, {15, 16, 3, {-32768, 32767, -1}}),
      encode_nav_fix(n.navigation, {-32768, 32767, -300, 9}),
      encode_emergency(n.dacs, {emergency_code::sync_lost, 0x11}),
      encode_heartbeat(n.counters, NodeState::operational),
      encode_heartbeat(n.navigation, NodeState::pre_operational),
  };
  for (const auto& f : frames) {
    SCOPED_TRACE(testing::split_description(describe(f).value_or("?")).first);
    const auto ours = describe(f, n);
    ASSERT_TRUE(ours.has_value());
    std::string name;
    const auto theirs = dbc.decode(f, &name);
    ASSERT_TRUE(theirs.has_value()) << "the DBC lacks the frame or a value is outside its range";
    const auto [our_name, our_signals] = testing::split_description(*ours);
    EXPECT_EQ(our_name, name);
    EXPECT_EQ(our_signals, *theirs);
    EXPECT_LE(f.dlc, dbc.message(f.id)->dlc);
  }
}

TEST(DeviceProtocol, WorstCaseFrameLengthsIncludeBitStuffing) {
  // ISO 11898's worst case: 8 bytes, 11-bit identifier: 98 stuffable bits, 24 stuff bits, 13 more.
  EXPECT_EQ(worst_case_bits(8), 135);
  EXPECT_EQ(worst_case_bits(8, true), 160);
  EXPECT_EQ(worst_case_bits(0), 34 + 8 + 13);  // 55
  EXPECT_EQ(worst_case_bits(1), 42 + 10 + 13);  // 65
}

TEST(DeviceProtocol, BadFramesAreNotDescribed) {
  auto f = encode_nav_fix(0x14, {});
  f.dlc = 6;
  EXPECT_FALSE(describe(f).has_value());
  EXPECT_FALSE(describe(encode_heartbeat(0x55, NodeState::operational)).has_value())
      << "no such node";
}

}  // namespace
}  // namespace flatfloor::drivers
