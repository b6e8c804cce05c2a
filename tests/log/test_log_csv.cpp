// `flatfloor log csv LOG DIR` (write_csvs): the exact text of the CSVs, where they go, and what
// happens with a torn log or a directory that cannot take them.

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <stdexcept>

#include "flatfloor/log/log.hpp"
#include "log_files.hpp"
#include "temp_dir.hpp"

namespace flatfloor::log {
namespace {

using tests::read_text;

class RunLogCsv : public tests::TempDirTest {
 protected:
  RunLogCsv() : TempDirTest("flatfloor-test-log-csv") {}
  std::string log_path() const { return (dir_ / "run.fflog").string(); }
  std::string out() const { return (dir_ / "csv").string(); }

  void write_example_log() {
    Writer writer(log_path(), "flatfloor-test");
    const StreamId state = writer.declare({"plant.state", {{"x", "m"}, {"yaw", "rad"}, {"mode", ""}}, false});
    const StreamId frames = writer.declare({"link.uplink", {{"seq", ""}}, true});
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const double rows[][3] = {{0.1, 1.0 / 3.0, 1}, {nan, -nan, 0}, {inf, -inf, -0.0}, {1e-300, 12345.678, 2}};
    const std::int64_t times[] = {0, 1'500'000'000, -1, 123'456'789'012};
    for (int i = 0; i < 4; ++i) writer.write(state, times[i], rows[i]);
    const std::uint8_t frame[] = {0x10, 0x07, 0x00, 0x2A, 0xFF};
    const double seq = 42;
    writer.write(frames, 100'000'000, {&seq, 1}, frame);
    writer.write(frames, 200'000'000, {&seq, 1});
  }
};

TEST_F(RunLogCsv, ContentIsExactly) {
  write_example_log();
  std::string warning = "untouched";
  const auto files = write_csvs(log_path(), out(), warning);
  EXPECT_EQ(warning, "");
  ASSERT_EQ(files.size(), 2U);
  EXPECT_EQ(files[0], out() + "/plant.state.csv");
  EXPECT_EQ(files[1], out() + "/link.uplink.csv");
  EXPECT_EQ(read_text(files[0]),
            "t [s],x [m],yaw [rad],mode\n"
            "0.000000000,0.10000000000000001,0.33333333333333331,1\n"
            "1.500000000,nan,nan,0\n"
            "-0.000000001,inf,-inf,-0\n"
            "123.456789012,1e-300,12345.678,2\n");
  EXPECT_EQ(read_text(files[1]),
            "t [s],seq,bytes\n"
            "0.100000000,42,1007002aff\n"
            "0.200000000,42,\n");
}

TEST_F(RunLogCsv, TimeIsExactAtTheExtremes) {
  {
    Writer writer(log_path(), "flatfloor-test");
    const StreamId s = writer.declare({"clock", {{"n", ""}}, false});
    const double zero = 0;
    writer.write(s, std::numeric_limits<std::int64_t>::min(), {&zero, 1});
    writer.write(s, std::numeric_limits<std::int64_t>::max(), {&zero, 1});
    writer.write(s, 999'999'999, {&zero, 1});
  }
  std::string warning;
  const auto files = write_csvs(log_path(), out(), warning);
  EXPECT_EQ(read_text(files.at(0)),
            "t [s],n\n"
            "-9223372036.854775808,0\n"
            "9223372036.854775807,0\n"
            "0.999999999,0\n");
}

TEST_F(RunLogCsv, CreatesTheDirectoryAndOverwritesOnlyItsOwnFiles) {
  write_example_log();
  const std::filesystem::path nested = dir_ / "a" / "b";
  std::string warning;
  write_csvs(log_path(), nested.string(), warning);
  EXPECT_TRUE(std::filesystem::exists(nested / "plant.state.csv"));

  std::filesystem::create_directories(dir_ / "csv");
  write("csv/plant.state.csv", "stale text that is longer than what replaces it .......................");
  write("csv/notes.txt", "kept");
  write_csvs(log_path(), out(), warning);
  EXPECT_EQ(read_text(dir_ / "csv" / "plant.state.csv").substr(0, 27), "t [s],x [m],yaw [rad],mode\n");
  EXPECT_EQ(read_text(dir_ / "csv" / "plant.state.csv"), read_text(nested / "plant.state.csv"));
  EXPECT_EQ(read_text(dir_ / "csv" / "notes.txt"), "kept");
}

TEST_F(RunLogCsv, TornLogGivesTheGoodRowsAndAWarning) {
  write_example_log();
  const auto bytes = testing::read_bytes(log_path());
  testing::write_bytes(log_path(), {bytes.begin(), bytes.end() - 3});  // into the last frame's CRC
  std::string warning;
  const auto files = write_csvs(log_path(), out(), warning);
  EXPECT_NE(warning.find(log_path() + ": record 8 at byte offset"), std::string::npos) << warning;
  EXPECT_NE(warning.find("torn last record"), std::string::npos) << warning;
  EXPECT_EQ(read_text(files.at(1)), "t [s],seq,bytes\n0.100000000,42,1007002aff\n");
}

TEST_F(RunLogCsv, StreamWithoutSamplesGetsItsHeader) {
  {
    Writer writer(log_path(), "flatfloor-test");
    writer.declare({"plant.dacs", {{"z", "count"}, {"pitch", "count"}, {"roll", "count"}}, false});
  }
  std::string warning;
  const auto files = write_csvs(log_path(), out(), warning);
  ASSERT_EQ(files.size(), 1U);
  EXPECT_EQ(read_text(files[0]), "t [s],z [count],pitch [count],roll [count]\n");
}

void expect_error_naming(const std::string& log, const std::string& dir, const std::string& named) {
  std::string warning;
  try {
    write_csvs(log, dir, warning);
    ADD_FAILURE() << "converted " << log << " into " << dir;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
  }
}

TEST_F(RunLogCsv, ErrorsNameTheFile) {
  const std::string not_a_log = write("notes.txt", "hello").string();
  expect_error_naming(not_a_log, out(), not_a_log + ": not a flatfloor run log");
  EXPECT_FALSE(std::filesystem::exists(out())) << "nothing is created for a file that is not a log";
  write_example_log();
  const std::string file = write("plain-file", "x").string();
  expect_error_naming(log_path(), file, file);
  std::filesystem::create_directories(dir_ / "csv" / "plant.state.csv");
  expect_error_naming(log_path(), out(), out() + "/plant.state.csv: cannot write: Is a directory");
}

}  // namespace
}  // namespace flatfloor::log
