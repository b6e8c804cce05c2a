// The dissector's text formats: words, types, hex, candump log lines, JSON.

#include <gtest/gtest.h>

#include <stdexcept>

#include "flatfloor/link/dissector.hpp"

namespace flatfloor::link {
namespace {

TEST(Dissector, ParsesTypesByNameOrNumber) {
  EXPECT_EQ(parse_type("telemetry"), 0x20);
  EXPECT_EQ(parse_type("0x7e"), 0x7E);
  EXPECT_EQ(parse_type("17"), 17);
  EXPECT_THROW(parse_type("256"), std::invalid_argument);
  EXPECT_THROW(parse_type("cmd"), std::invalid_argument);
}

TEST(Dissector, ParsesWordsSignedUnsignedAndHex) {
  EXPECT_EQ(parse_words("1, -1,0xFFFF,-32768"),
            (std::vector<std::uint16_t>{1, 0xFFFF, 0xFFFF, 0x8000}));
  EXPECT_TRUE(parse_words("").empty());
  EXPECT_THROW(parse_words("1,,2"), std::invalid_argument);
  EXPECT_THROW(parse_words("65536"), std::invalid_argument);
  EXPECT_THROW(parse_words("-32769"), std::invalid_argument);
  EXPECT_THROW(parse_words("1.5"), std::invalid_argument);
  std::string many = "0";
  for (std::size_t i = 0; i < max_payload_words; ++i) many += ",0";
  EXPECT_THROW(parse_words(many), std::invalid_argument);
  try {
    parse_words("1,2,zz");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("word 3 is \"zz\""), std::string::npos) << e.what();
  }
}

TEST(Dissector, HexBothWays) {
  const std::vector<std::uint8_t> b = {0x00, 0xAB, 0x10};
  EXPECT_EQ(hex_bytes(b), "00 AB 10");
  EXPECT_EQ(*parse_hex("00 ab\t10\n"), b);
  EXPECT_EQ(*parse_hex("00AB10"), b);
  EXPECT_FALSE(parse_hex("0"));
  EXPECT_FALSE(parse_hex("0g"));
}

TEST(Dissector, CandumpLinesBothWays) {
  can::Frame f;
  f.id = 0x100;
  f.dlc = 3;
  f.data = {1, 2, 0xFF};
  EXPECT_EQ(candump_line(f, "vcan0", 1.5), "(1.500000) vcan0 100#0102FF");
  EXPECT_EQ(*parse_candump_line("(1.500000) vcan0 100#0102FF"), f);
  can::Frame e;
  e.id = 0x1ABCDEF0;
  e.extended = true;
  EXPECT_EQ(candump_line(e, "can1", 0), "(0.000000) can1 1ABCDEF0#");
  EXPECT_EQ(*parse_candump_line(" (0.000000) can1 1ABCDEF0# "), e);
  can::Frame r;
  r.id = 0x7FF;
  r.remote = true;
  EXPECT_EQ(candump_line(r, "vcan0", 0), "(0.000000) vcan0 7FF#R");
  EXPECT_TRUE(parse_candump_line("(0.0) vcan0 7FF#R")->remote);
  for (const char* bad : {"", "vcan0 100#00", "(0.0) vcan0", "(0.0) vcan0 100-00",
                          "(0.0) vcan0 1000#00", "(0.0) vcan0 800#00", "(0.0) vcan0 100#0",
                          "(0.0) vcan0 100#000102030405060708", "(0.0) vcan0 100##0011",
                          "(0.0) vcan0 xyz#00"}) {
    EXPECT_FALSE(parse_candump_line(bad)) << bad;
  }
}

TEST(Dissector, JsonOfAFrame) {
  const std::vector<std::uint16_t> w = {0xFF9D, 7};
  EXPECT_EQ(frame_json(raw_frame(0x10, 3, w)),
            R"({"type": "command", "seq": 3, "words": [-99, 7]})");
}

TEST(Dissector, CountsPerDirectionOnCan) {
  Dissector d(MessageFormat{}, 0x100, 0x101);
  std::vector<Frame> out;
  // The 8-byte stop frame of docs/protocol.md (seq 43), as a first and a consecutive frame, on
  // each identifier: on the downlink a stop travels the wrong way.
  for (const char* line : {"(0.0) vcan0 100#10081100002BC572", "(0.0) vcan0 101#300000",
                           "(0.0) vcan0 100#2175A7", "(0.0) vcan0 101#10081100002BC572",
                           "(0.0) vcan0 101#2175A7", "(0.0) vcan0 300#0100",
                           "(0.0) vcan0 100#0800", "garbage"}) {
    d.feed_candump(line, out);
  }
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].type, MessageType::stop);
  EXPECT_EQ(out[0].seq, 43);
  const LinkCounters c = d.link_counters();
  EXPECT_EQ(c.accepted, 1U);
  EXPECT_EQ(c.reject, 1U);
  EXPECT_NE(d.counters_json().find(R"("isotp_malformed": 1, "isotp_timeouts": 0, "bad_lines": 1)"),
            std::string::npos)
      << d.counters_json();
}

}  // namespace
}  // namespace flatfloor::link
