// The shipped hand scripts of Tables 2-5 and 2-6 (config/hand/pitch.*, yaw-translate.*) fly the
// tables: the files through `simulate`, exactly as `flatfloor-mainframe simulate --config
// config/hand/X.toml --hand config/hand/X.dat` and `run` take them, give every printed cell.

#include <gtest/gtest.h>

#include <filesystem>
#include <iterator>
#include <string>

#include "flatfloor/mainframe/batch.hpp"
#include "report_tables_2_5_2_6.hpp"

namespace flatfloor::mainframe {
namespace {

using namespace test;

const std::filesystem::path hand_dir = std::filesystem::path(FLATFLOOR_SOURCE_DIR) / "config" / "hand";

std::vector<SimulationRow> fly(const std::string& name) {
  return simulate(load_config(hand_dir / (name + ".toml")), read_hand_file(hand_dir / (name + ".dat")));
}

TEST(HandScripts, PitchFliesTable2_5) {
  const auto rows = fly("pitch");
  // 24 s of words: the table's last row is the last word's.
  ASSERT_EQ(rows.size(), std::size(kTable25) * kCyclesPerRow - kCyclesPerRow + 1);
  for (const PitchRow& row : kTable25) {
    const Command& cmd = rows[static_cast<std::size_t>(row.time_s) * 10].command;
    SCOPED_TRACE("Table 2-5, t = " + std::to_string(row.time_s) + " s");
    EXPECT_EQ(four_decimals(cmd.pitch), row.pitch);
    if (!is_table25_typo(row.time_s, "X")) {
      EXPECT_EQ(four_decimals(cmd.x), row.x);
    }
    EXPECT_EQ(four_decimals(cmd.z), row.z);
    EXPECT_EQ(four_decimals(cmd.yaw), "0.0000");
    EXPECT_EQ(four_decimals(cmd.roll), "0.0000");
    EXPECT_EQ(four_decimals(cmd.y), "11.6680");
  }
}

TEST(HandScripts, YawTranslateFliesTable2_6) {
  const auto rows = fly("yaw-translate");
  ASSERT_EQ(rows.size(), std::size(kTable26) * kCyclesPerRow - kCyclesPerRow + 1);
  for (const TranslateYawRow& row : kTable26) {
    const Command& cmd = rows[static_cast<std::size_t>(row.time_s) * 10].command;
    SCOPED_TRACE("Table 2-6, t = " + std::to_string(row.time_s) + " s");
    EXPECT_EQ(four_decimals(cmd.x), row.x);
    EXPECT_EQ(four_decimals(cmd.y), row.y);
    EXPECT_EQ(four_decimals(cmd.z), row.z);
    EXPECT_EQ(four_decimals(cmd.yaw), row.yaw);
    EXPECT_EQ(four_decimals(cmd.pitch), "0.0000");
    EXPECT_EQ(four_decimals(cmd.roll), "0.0000");
  }
}

}  // namespace
}  // namespace flatfloor::mainframe
