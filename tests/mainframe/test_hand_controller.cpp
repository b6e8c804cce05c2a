// HNDCTL/FUDGE (listing lines 3549, 3726) and the HNDSGL.DAT reader (docs/omm-svx.md).

#include "flatfloor/mainframe/hand_controller.hpp"
#include "test_omm_reference.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace flatfloor::mainframe {
namespace {

using Eigen::Vector3d;
using test::word;
using ::testing::HasSubstr;

ModelParameters model() {
  ModelParameters m;
  m.acceleration = {0.1, 0.2, 0.3};
  m.body_rate = {0.01, 0.02, 0.03};
  return m;
}

TEST(Decode, NeutralIsNothing) {
  const BodyDemand d = decode(word("000000000000"), model());
  EXPECT_EQ(d.acceleration, Vector3d::Zero());
  EXPECT_EQ(d.rate, Vector3d::Zero());
}

// Table 2-2, bit by bit.
TEST(Decode, EachBitIsOneSignedAxis) {
  const Vector3d acc = model().acceleration, rate = model().body_rate;
  for (int axis = 0; axis < 3; ++axis) {
    std::string plus(12, '0'), minus(12, '0'), roll_plus(12, '0'), roll_minus(12, '0');
    plus[2 * axis] = '1';
    minus[2 * axis + 1] = '1';
    roll_plus[6 + 2 * axis] = '1';
    roll_minus[6 + 2 * axis + 1] = '1';
    const Vector3d unit = Vector3d::Unit(axis);
    EXPECT_EQ(decode(word(plus), model()).acceleration, acc.cwiseProduct(unit)) << plus;
    EXPECT_EQ(decode(word(minus), model()).acceleration, -acc.cwiseProduct(unit)) << minus;
    EXPECT_EQ(decode(word(roll_plus), model()).rate, rate.cwiseProduct(unit)) << roll_plus;
    EXPECT_EQ(decode(word(roll_minus), model()).rate, -rate.cwiseProduct(unit)) << roll_minus;
    EXPECT_EQ(decode(word(plus), model()).rate, Vector3d::Zero());
    EXPECT_EQ(decode(word(roll_plus), model()).acceleration, Vector3d::Zero());
  }
}

// §2.5 A (line 436): both bits of an axis on is that axis off; the other axes are unaffected.
TEST(Decode, BothBitsOfAnAxisCancel) {
  const BodyDemand d = decode(word("110110" "011011"), model());
  EXPECT_EQ(d.acceleration, Vector3d(0.0, -0.2, 0.3));
  EXPECT_EQ(d.rate, Vector3d(-0.01, 0.02, 0.0));
  const BodyDemand all = decode(word("111111111111"), model());
  EXPECT_EQ(all.acceleration, Vector3d::Zero());
  EXPECT_EQ(all.rate, Vector3d::Zero());
}

TEST(Decode, EveryAxisAtOnce) {
  const BodyDemand d = decode(word("100110" "011010"), model());
  EXPECT_EQ(d.acceleration, Vector3d(0.1, -0.2, 0.3));
  EXPECT_EQ(d.rate, Vector3d(-0.01, 0.02, 0.03));
}

class HandFile : public ::testing::Test {
 protected:
  // One file per test: ctest may run this program's tests in parallel.
  std::filesystem::path write(const std::string& text) {
    path_ = std::filesystem::path(FLATFLOOR_BINARY_DIR) /
            (std::string("HNDSGL_") +
             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".DAT");
    std::ofstream(path_, std::ios::binary) << text;
    return path_;
  }
  void TearDown() override {
    if (!path_.empty()) std::filesystem::remove(path_);
  }

  // The InputError message for text, or "" if it was accepted.
  std::string error_for(const std::string& text) {
    try {
      read_hand_file(write(text));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  std::filesystem::path path_;
};

TEST_F(HandFile, OneWordPerLine) {
  const auto words = read_hand_file(write("100000000000\n000000000001\n"));
  ASSERT_EQ(words.size(), 2u);
  EXPECT_EQ(words[0], word("100000000000"));
  EXPECT_EQ(words[1], word("000000000001"));
}

TEST_F(HandFile, SpacesTabsCrlfAndNoFinalNewline) {
  const auto words = read_hand_file(write("1 0 1 0 0 0  0 0 0 0 1 0\r\n\t010101010101 \n110000000011"));
  ASSERT_EQ(words.size(), 3u);
  EXPECT_EQ(words[0], word("101000000010"));
  EXPECT_EQ(words[1], word("010101010101"));
  EXPECT_EQ(words[2], word("110000000011"));
}

TEST_F(HandFile, EmptyFileIsNoMajorCycles) { EXPECT_TRUE(read_hand_file(write("")).empty()); }

TEST_F(HandFile, BadCharacterNamesFileLineAndColumn) {
  const std::string e = error_for("000000000000\n0000020000000\n");
  EXPECT_THAT(e, HasSubstr(path_.string() + ":2:"));
  EXPECT_THAT(e, HasSubstr("column 6"));
  EXPECT_THAT(e, HasSubstr("'2'"));
}

TEST_F(HandFile, ControlCharacterIsNamedByItsCode) {
  EXPECT_THAT(error_for(std::string("00000\x01" "000000\n")), HasSubstr("byte 1"));
}

TEST_F(HandFile, TooFewOrTooManyBits) {
  EXPECT_THAT(error_for("00000000000\n"), HasSubstr(":1: 11 bits; expected exactly 12"));
  EXPECT_THAT(error_for("000000000000\n0000000000000\n"), HasSubstr(":2: more than 12 bits"));
}

TEST_F(HandFile, BlankLineIsAnError) {
  EXPECT_THAT(error_for("000000000000\n\n000000000000\n"), HasSubstr(":2: blank line"));
  EXPECT_THAT(error_for("000000000000\n   \n"), HasSubstr(":2: blank line"));
  EXPECT_THAT(error_for("000000000000\n\r\n"), HasSubstr(":2: blank line"));
}

TEST(HandFileMissing, AFolderIsNotAFile) {
  EXPECT_THROW(read_hand_file(FLATFLOOR_BINARY_DIR), InputError);
}

TEST(HandFileMissing, NamesTheFile) {
  try {
    read_hand_file("/nonexistent/HNDSGL.DAT");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/HNDSGL.DAT: cannot open"));
  }
}

}  // namespace
}  // namespace flatfloor::mainframe
