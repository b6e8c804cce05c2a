// The `flatfloor` command line: bad input is exit 2 with one message naming what is wrong, and
// `flatfloor log csv` converts a log (a torn tail is a warning, a file that is not a log exit 1).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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
  // Takes `folder`'s run lock as a running launcher holds it; the descriptor, to close.
  static int hold_run_folder(const std::filesystem::path& folder) {
    std::filesystem::create_directories(folder);
    const int lock = open((folder / "run.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    EXPECT_GE(lock, 0);
    EXPECT_EQ(flock(lock, LOCK_EX), 0);
    return lock;
  }
  // What `command` says of a run folder another run holds.
  static std::string in_use(const std::string& command, const std::filesystem::path& folder) {
    return command + ": " + folder.string() + ": another run is using this folder (it holds " +
           (folder / "run.lock").string() + "); wait for it or choose another --out\n";
  }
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
  // Empty (an unset shell variable) is not the default.
  for (const char* option : {"--out", "--bus"}) {
    EXPECT_EQ(run({"run", FLATFLOOR_SOURCE_DIR "/config/scenarios/hold.toml", option, ""}), 2);
    EXPECT_THAT(output(), HasSubstr("expected a value, not an empty string"));
    EXPECT_EQ(run({"ace", FLATFLOOR_SOURCE_DIR "/config/ace/plan.toml", option, ""}), 2);
    EXPECT_THAT(output(), HasSubstr("expected a value, not an empty string"));
  }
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

// A damaged file the scenario points to: one line naming that file (and its line) first, exit 2,
// before any process starts or the run folder is made.
class DamagedFile : public Cli, public ::testing::WithParamInterface<const char*> {};

TEST_P(DamagedFile, IsFoundBeforeAnythingStarts) {
  const std::string kind = GetParam();
  const std::string config = FLATFLOOR_SOURCE_DIR "/config/";
  const auto copy = [&](const std::string& name, const std::string& from, const std::string& tail) {
    return write(name, tests::read_text(from) + tail).string();
  };
  std::string vehicle = config + "vehicle.toml", plant = config + "plant.toml",
              calibration = config + "scenarios/calibration/plant.toml",
              commands = config + "commands/hold.csv", link, sensors, bus = "udp";
  std::string damaged;  // the file the message must name first
  if (kind == "vehicle") damaged = vehicle = copy("vehicle.toml", vehicle, "\nbogus = 1\n");
  if (kind == "plant") damaged = plant = copy("plant.toml", plant, "\nbogus = 1\n");
  if (kind == "link") damaged = link = copy("link.toml", config + "link.toml", "\nbogus = 1\n");
  if (kind == "commands") damaged = commands = copy("hold.csv", commands, "12.5,1,2\n");
  if (kind == "calibration")
    damaged = calibration = write("calibration.toml", "[initom]\nsnrc = [nan, 1e-5, 1e-5]\n").string();
  if (kind == "sensors")
    damaged = sensors = write("sensors.toml", "[initom]\nsnrc = [1e-5, 1e-5, 1e-5]\n").string();
  std::string scenario_text = "name = \"damaged\"\nduration = 10.0\nclock = \"lockstep\"\n";
  if (kind == "bus") scenario_text += "bus = \"udp:10.1.2.3:5000\"\n";
  if (kind == "hand") {
    damaged = copy("pitch.dat", config + "hand/pitch.dat", "000000 00x000\n");
    scenario_text += "[mainframe]\nhand = \"" + damaged + "\"\nconfig = \"" + config +
                     "scenarios/mainframe/pitch.toml\"\n";
  } else {
    scenario_text += "[mainframe]\ncommands = \"" + commands + "\"\n";
  }
  if (!link.empty()) scenario_text += "[link]\nconfig = \"" + link + "\"\n";
  scenario_text += "[onboard]\nvehicle = \"" + vehicle + "\"\ncalibration = \"" + calibration + "\"\n";
  if (!sensors.empty()) scenario_text += "sensors = \"" + sensors + "\"\n";
  scenario_text += "[plant]\nconfig = \"" + plant + "\"\n[pass]\nexpect = \"complete\"\n";
  const auto scenario = write("damaged.toml", scenario_text);
  if (kind == "bus") damaged = scenario.string();
  const auto out = dir_ / "run";
  EXPECT_EQ(run({"run", scenario.string(), "--out", out.string(), "--no-plots"}), 2);
  const auto said = output();
  EXPECT_EQ(std::count(said.begin(), said.end(), '\n'), 1) << said;
  EXPECT_THAT(said, ::testing::StartsWith("flatfloor run: " + damaged + ":")) << said;
  if (kind == "calibration") {
    EXPECT_THAT(said, HasSubstr(damaged + ":2: initom.snrc laid over " + vehicle + ": "));
  }
  EXPECT_FALSE(std::filesystem::exists(out)) << "the run folder was made";
}

INSTANTIATE_TEST_SUITE_P(EachKind, DamagedFile,
                         ::testing::Values("vehicle", "plant", "link", "commands", "hand",
                                           "calibration", "sensors", "bus"));

// A run folder another run holds (its lock taken here, as a running launcher holds it): refused
// with exit 2 before anything in it is touched or any process started.
TEST_F(Cli, ARunFolderInUseIsRefused) {
  const auto out = dir_ / "out";
  const int lock = hold_run_folder(out);
  write("out/plant.fflog", "the first run's");
  EXPECT_EQ(run({"run", FLATFLOOR_SOURCE_DIR "/config/scenarios/pitch.toml", "--out", out.string()}),
            2);
  EXPECT_EQ(output(), in_use("flatfloor run", out));
  EXPECT_EQ(tests::read_text(out / "plant.fflog"), "the first run's");
  EXPECT_FALSE(std::filesystem::exists(out / "launch.txt"));
  close(lock);
}

// flatfloor ace writes its commands beside the run folder (DIR.commands.csv): only once it holds
// the folder, so that a second ace on a folder in use cannot replace the first's commands.
TEST_F(Cli, AnAceOnAFolderInUseLeavesItsCommandsAlone) {
  const auto out = dir_ / "ace";
  const int lock = hold_run_folder(out);
  write("ace.commands.csv", "the first run's");
  const std::string plan = FLATFLOOR_SOURCE_DIR "/config/ace/plan.toml";
  const std::string base = FLATFLOOR_SOURCE_DIR "/config/ace/base.toml";
  EXPECT_EQ(run({"ace", plan, "--scenario", base, "--out", out.string()}), 2);
  EXPECT_EQ(output(), in_use("flatfloor ace", out));
  EXPECT_EQ(tests::read_text(dir_ / "ace.commands.csv"), "the first run's");
  EXPECT_EQ(run({"ace", plan, "--link", "/dev/null", "--vehicle",
                 FLATFLOOR_SOURCE_DIR "/config/vehicle.toml", "--out", out.string()}),
            2);
  EXPECT_EQ(output(), in_use("flatfloor ace", out));
  EXPECT_EQ(tests::read_text(dir_ / "ace.commands.csv"), "the first run's");
  close(lock);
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
