// The `flatfloor` command line: bad input is exit 2 with one message naming what is wrong, and
// `flatfloor log csv` converts a log (a torn tail is a warning, a file that is not a log exit 1).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "flatfloor/log/log.hpp"
#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

using ::testing::HasSubstr;
using testing::launcher;
using testing::run_program;

class Cli : public tests::TempDirTest {
 protected:
  Cli() : TempDirTest("flatfloor-cli") {}

  int run(std::vector<std::string> args) {
    args.insert(args.begin(), launcher);
    return run_program(args, dir_ / "output.txt");
  }
  std::string output() const { return tests::read_text(dir_ / "output.txt"); }
};

TEST_F(Cli, BadScenarioIsExit2NamingFileAndLine) {
  const auto file = write("s.toml", "name = \"x\"\nduration = -1\n");
  EXPECT_EQ(run({"run", file.string()}), 2);
  EXPECT_THAT(output(), HasSubstr("flatfloor run: " + file.string() + ":2: duration: expected"));
  EXPECT_EQ(run({"run", (dir_ / "missing.toml").string()}), 2);
  EXPECT_THAT(output(), HasSubstr("missing.toml: cannot open the file for reading"));
}

TEST_F(Cli, BadOptionsAreExit2) {
  EXPECT_EQ(run({"run"}), 2);
  EXPECT_THAT(output(), HasSubstr("SCENARIO is required"));
  EXPECT_EQ(run({"fly"}), 2);
  EXPECT_EQ(run({"run", FLATFLOOR_SOURCE_DIR "/config/scenarios/hold.toml", "--bus", "can 0"}), 2);
  EXPECT_THAT(output(), HasSubstr("--bus can 0: expected udp, udp:GROUP:PORT or a CAN interface"));
}

TEST_F(Cli, ARunFolderHoldingOtherFilesIsRefused) {
  std::filesystem::create_directories(dir_ / "out");
  write("out/notes.md", "mine");
  EXPECT_EQ(run({"run", FLATFLOOR_SOURCE_DIR "/config/scenarios/pitch.toml", "--out",
                 (dir_ / "out").string()}),
            2);
  EXPECT_THAT(output(), HasSubstr("holds notes.md, which no run writes"));
}

// flatfloor ace --link: the simulated loop's options are refused, and a link that cannot open is
// the mainframe's failure in its own words.
TEST_F(Cli, AceOnTheVehicleRefusesTheSimulatedLoopsOptionsAndNamesAFailedLink) {
  const std::string plan = FLATFLOOR_SOURCE_DIR "/config/ace/plan.toml";
  EXPECT_EQ(run({"ace", plan, "--link", "/dev/null", "--scenario", "x.toml"}), 2);
  EXPECT_THAT(output(), HasSubstr("--scenario excludes --link"));
  EXPECT_EQ(run({"ace", plan, "--vehicle", "v.toml"}), 2);
  EXPECT_THAT(output(), HasSubstr("--vehicle requires --link"));
  EXPECT_EQ(run({"ace", plan, "--link", "/dev/null", "--vehicle", (dir_ / "none.toml").string()}), 2);
  EXPECT_THAT(output(), HasSubstr("none.toml: cannot open the file for reading"));
  const auto out = dir_ / "ground";
  EXPECT_EQ(run({"ace", plan, "--link", (dir_ / "no-such-tty").string(), "--vehicle",
                 FLATFLOOR_SOURCE_DIR "/config/vehicle.toml", "--out", out.string() + "/"}),
            1);
  EXPECT_THAT(output(), HasSubstr("flatfloor ace: failed: mainframe exited with status"));
  EXPECT_THAT(output(), HasSubstr("no-such-tty"));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "ground.commands.csv"))
      << "the schedule it flew, beside the run folder however --out ends";
}

TEST_F(Cli, LogCsv) {
  {
    log::Writer w((dir_ / "a.fflog").string(), "test");
    const auto id = w.declare({"plant.state", {{"x", "m"}}});
    w.write(id, 100'000'000, std::vector<double>{1.5});
  }
  EXPECT_EQ(run({"log", "csv", (dir_ / "a.fflog").string(), (dir_ / "csv").string()}), 0);
  EXPECT_THAT(output(), HasSubstr("plant.state.csv"));
  EXPECT_THAT(tests::read_text(dir_ / "csv" / "plant.state.csv"), HasSubstr("1.5"));

  std::ofstream(dir_ / "a.fflog", std::ios::app | std::ios::binary) << std::string("\x20\0\0", 3);
  EXPECT_EQ(run({"log", "csv", (dir_ / "a.fflog").string(), (dir_ / "csv2").string()}), 0)
      << "a torn tail: what was written before it is all there";
  EXPECT_THAT(output(), HasSubstr("warning"));

  write("not.fflog", "hello, world\n");
  EXPECT_EQ(run({"log", "csv", (dir_ / "not.fflog").string(), (dir_ / "csv3").string()}), 1);
  EXPECT_THAT(output(), HasSubstr("flatfloor log csv: "));
  EXPECT_THAT(output(), HasSubstr("not.fflog"));
}

// docs/log.md: only a torn last record is what a crash leaves; a CRC mismatch with records after
// it lost them, and the conversion says so with its exit status.
TEST_F(Cli, LogCsvFailsAfterDamageBeforeTheEnd) {
  const auto file = dir_ / "b.fflog";
  {
    log::Writer w(file.string(), "test");
    const auto id = w.declare({"plant.state", {{"x", "m"}}});
    for (int k = 0; k < 4; ++k) w.write(id, k * 100'000'000, std::vector<double>{1.5 + k});
  }
  // One bit of the last sample's value (its CRC is the record's last 4 bytes, its 8 value bytes
  // just before them): a CRC mismatch, with no record after it...
  std::string bytes = tests::read_text(file);
  bytes[bytes.size() - 6] ^= 0x01;
  write("last.fflog", bytes);
  EXPECT_EQ(run({"log", "csv", (dir_ / "last.fflog").string(), (dir_ / "csv-last").string()}), 1);
  EXPECT_THAT(output(), HasSubstr("CRC-32C mismatch"));
  // ...and the same in the second sample of four.
  bytes = tests::read_text(file);
  const std::size_t sample_bytes = 8 + 10 + 8 + 4;  // header, time and count, one value, CRC
  bytes[bytes.size() - 2 * sample_bytes - 6] ^= 0x01;
  write("middle.fflog", bytes);
  EXPECT_EQ(run({"log", "csv", (dir_ / "middle.fflog").string(), (dir_ / "csv-middle").string()}), 1);
  EXPECT_THAT(output(), HasSubstr("CRC-32C mismatch"));
  EXPECT_THAT(output(), HasSubstr("after 2 good records"));  // the declaration, the first sample
  EXPECT_EQ(tests::read_text(dir_ / "csv-middle" / "plant.state.csv"), "t [s],x [m]\n0.000000000,1.5\n")
      << "the records before the damage are still converted";
}

// The list of CSVs goes to stdout: when that cannot be written the command fails.
TEST_F(Cli, LogCsvFailsWhenStdoutCannotBeWritten) {
  struct stat st {};
  if (::stat("/dev/full", &st) != 0 || !S_ISCHR(st.st_mode)) GTEST_SKIP() << "no /dev/full";
  {
    log::Writer w((dir_ / "a.fflog").string(), "test");
    w.declare({"plant.state", {{"x", "m"}}});
  }
  const std::string command = launcher + " log csv " + (dir_ / "a.fflog").string() + " " +
                              (dir_ / "csv").string() + " >/dev/full 2>" +
                              (dir_ / "err.txt").string();
  const int raw = std::system(command.c_str());
  EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 1) << raw;
  EXPECT_THAT(tests::read_text(dir_ / "err.txt"),
              HasSubstr("flatfloor: stdout: write failed: No space left on device"));
}

}  // namespace
}  // namespace flatfloor::sim
