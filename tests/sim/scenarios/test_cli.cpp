// The `flatfloor` command line: bad input is exit 2 with one message naming what is wrong, and
// `flatfloor log csv` converts a log (a torn tail is a warning, a file that is not a log exit 1).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
  EXPECT_EQ(run({"run", FLATFLOOR_SOURCE_DIR "/config/scenarios/hold.toml", "--onboard-program",
                 "no-such-program-flatfloor -x"}),
            2);
  EXPECT_THAT(output(), HasSubstr("--onboard-program: no-such-program-flatfloor is not on PATH"));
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

}  // namespace
}  // namespace flatfloor::sim
