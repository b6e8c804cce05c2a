// The launcher without the real programs: the command lines it builds for each process, the run
// folder it prepares, the process group's starts, exits and stops, and whole runs against small
// stand-in scripts that speak the lockstep protocol on the descriptors they were handed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "flatfloor/sim/launcher.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

const fs::path scenarios = fs::path(FLATFLOOR_SOURCE_DIR) / "config" / "scenarios";

std::vector<std::string> args_of(const std::vector<ProcessSpec>& specs, const std::string& name) {
  for (const auto& s : specs)
    if (s.name == name) return s.args;
  ADD_FAILURE() << "no process " << name;
  return {};
}

// Fixed descriptor numbers, so the expected command lines can be written out.
Wiring fake_wiring(bool emulated, const std::vector<std::string>& names) {
  Wiring w;
  w.ground = {10, "/dev/pts/70"};
  if (emulated) w.vehicle = Wiring::Pty{11, "/dev/pts/71"};
  int fd = 20;
  for (const auto& n : names) {
    w.lockstep[n] = {fd, fd + 1, fd + 2, fd + 3};
    fd += 4;
  }
  w.bus = "udp:239.255.70.70:40000";
  return w;
}

TEST(Plan, HoldThroughTheEmulatorInLockstep) {
  const auto s = load_scenario(scenarios / "hold.toml");
  EXPECT_THAT(followers(s), ElementsAre("mainframe", "emu", "onboard"));
  const auto specs = plan(s, fake_wiring(true, followers(s)), "/run", "/bin/ff");
  ASSERT_EQ(specs.size(), 4u);
  EXPECT_EQ(specs[0].program, "/bin/ff/flatfloor-plant") << "the device nodes start first";
  EXPECT_EQ(specs[1].name, "mainframe");
  const auto commands = (scenarios / "../commands/hold.csv").lexically_normal().string();
  EXPECT_THAT(args_of(specs, "mainframe"),
              ElementsAre("run", "--commands", commands, "--device", "fd:10", "--log",
                          "/run/mainframe.fflog", "--lockstep", "mainframe:20:23",
                          "--lockstep-input", "emu.to_ground"));
  EXPECT_THAT(specs[1].keep_fds, ElementsAre(10, 20, 23));
  EXPECT_THAT(args_of(specs, "emu"),
              ElementsAre("--config", "/run/link-emu.toml", "--ground", "/dev/pts/70", "--vehicle",
                          "fd:11", "--lockstep", "emu:24:27", "--lockstep-ground-input",
                          "mainframe.link_tx", "--lockstep-vehicle-input", "onboard.link_tx"));
  // The vehicle config with the scenario's calibration laid over it, written into the run.
  EXPECT_THAT(args_of(specs, "onboard"),
              ElementsAre("--config", "/run/vehicle.toml", "--device", "/dev/pts/71", "--devices-interface",
                          "udp:239.255.70.70:40000", "--log", "/run/onboard.fflog", "--lockstep",
                          "onboard:28:31", "--lockstep-input", "emu.to_vehicle"));
  const auto plant_config = (scenarios / "../plant.toml").lexically_normal().string();
  EXPECT_THAT(args_of(specs, "plant"),
              ElementsAre("--config", plant_config, "--bus", "udp:239.255.70.70:40000",
                          "--duration", "100", "--log", "/run/plant.fflog", "--summary-json",
                          "/run/plant.json", "--follower", "mainframe:22:21", "--follower",
                          "emu:26:25", "--follower", "onboard:30:29", "--can-input",
                          "onboard.can_tx"));
  EXPECT_THAT(specs[0].keep_fds, ElementsAre(22, 21, 26, 25, 30, 29));
}

TEST(Plan, DirectLinkHandScriptAndFaults) {
  auto s = load_scenario(scenarios / "dac-dies.toml");
  EXPECT_THAT(followers(s), ElementsAre("mainframe", "onboard"));
  auto specs = plan(s, fake_wiring(false, followers(s)), "/run", "/bin/ff");
  ASSERT_EQ(specs.size(), 3u) << "no emulator";
  EXPECT_THAT(args_of(specs, "mainframe"), ::testing::Contains("onboard.link_tx"));
  const auto onboard = args_of(specs, "onboard");
  EXPECT_THAT(onboard, ::testing::Contains("/dev/pts/70")) << "the mainframe's pty, far end";
  EXPECT_THAT(onboard, ::testing::Contains("mainframe.link_tx"));
  const auto plant = args_of(specs, "plant");
  EXPECT_THAT(plant, ::testing::Contains("dac-dies@10.0"));

  s = load_scenario(scenarios / "pitch.toml");
  specs = plan(s, fake_wiring(false, followers(s)), "/run", "/bin/ff");
  const auto mainframe = args_of(specs, "mainframe");
  EXPECT_THAT(mainframe, ::testing::Contains("--hand"));
  EXPECT_THAT(mainframe, ::testing::Contains((scenarios / "mainframe/pitch.toml").string()));
  EXPECT_THAT(args_of(specs, "plant"), ::testing::Contains("5,0,0")) << "--initial x,y,yaw";
}

// --onboard-program: another command runs the onboard (the vehicle's build under qemu-aarch64),
// with the same options after its own words.
TEST(Plan, TheOnboardProgramIsTheCommandGiven) {
  auto s = load_scenario(scenarios / "hold.toml");
  const auto usual = args_of(plan(s, fake_wiring(true, followers(s)), "/run", "/bin/ff"), "onboard");
  s.onboard.program = {"/usr/bin/qemu-aarch64", "-L", "/usr/aarch64-linux-gnu", "b/flatfloor-onboard"};
  const auto specs = plan(s, fake_wiring(true, followers(s)), "/run", "/bin/ff");
  const auto onboard = std::find_if(specs.begin(), specs.end(),
                                    [](const ProcessSpec& p) { return p.name == "onboard"; });
  ASSERT_NE(onboard, specs.end());
  EXPECT_EQ(onboard->program, "/usr/bin/qemu-aarch64");
  std::vector<std::string> expected = {"-L", "/usr/aarch64-linux-gnu", "b/flatfloor-onboard"};
  expected.insert(expected.end(), usual.begin(), usual.end());
  EXPECT_EQ(onboard->args, expected);
  EXPECT_EQ(specs[0].program, "/bin/ff/flatfloor-plant") << "only the onboard's is replaced";
}

TEST(ProgramWords, SplitsAtSpacesAndFindsTheProgramOnPath) {
  const auto words = program_words("  sh  -c   true ");
  ASSERT_EQ(words.size(), 3U);
  EXPECT_EQ(fs::path(words[0]).filename(), "sh");
  EXPECT_TRUE(fs::path(words[0]).is_absolute()) << words[0];
  EXPECT_EQ(words[1], "-c");
  EXPECT_EQ(words[2], "true");
  EXPECT_EQ(program_words("/bin/sh x")[0], "/bin/sh");
  for (const char* bad : {"", "   ", "no-such-program-flatfloor", "/no/such/flatfloor-onboard"}) {
    try {
      program_words(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("--onboard-program")) << bad;
    }
  }
}

TEST(Plan, RealTimeHasNoLockstep) {
  auto s = load_scenario(scenarios / "hold.toml");
  s.clock = ClockMode::realtime;
  EXPECT_TRUE(followers(s).empty());
  for (const auto& spec : plan(s, fake_wiring(true, {}), "/run", "/bin/ff"))
    for (const auto& a : spec.args) {
      EXPECT_THAT(a, ::testing::Not(HasSubstr("--lockstep"))) << spec.name;
      EXPECT_NE(a, "--follower") << spec.name;
    }
}

TEST(EmulatorConfig, TheScenariosLinkSection) {
  auto s = load_scenario(scenarios / "link-cut.toml");
  s.link.bit_error_rate = 1e-4;
  s.link.jitter = 0.02;
  const auto text = emulator_config(s);
  EXPECT_THAT(text, HasSubstr("[emulator]\nseed = 1\n"));
  for (const char* direction : {"uplink", "downlink"})
    EXPECT_THAT(text, HasSubstr(std::string("[emulator.") + direction +
                                "]\ndelay = 0.5\njitter = 0.02\nbit_error_rate = 0.0001\n"
                                "outages = [[50, 52]]\n"));
}

TEST(ChooseBus, UdpGetsAFreshPortInterfacesPassThrough) {
  EXPECT_EQ(choose_bus("vcan0").spec, "vcan0");
  EXPECT_EQ(choose_bus("udp:239.255.1.2:5000").spec, "udp:239.255.1.2:5000");
  EXPECT_LT(choose_bus("vcan0").hold.fd(), 0);
  const auto bus = choose_bus("udp");
  EXPECT_THAT(bus.spec, ::testing::StartsWith("udp:239.255.70.70:"));
  EXPECT_GT(std::stoi(bus.spec.substr(bus.spec.rfind(':') + 1)), 0);
  EXPECT_GE(bus.hold.fd(), 0);
}

// Many runs choosing at once, from threads and from another process: while each holds its
// choice, no two share a port. (Chosen and let go at once, 800 picks from the ~28,000 ephemeral
// ports repeat one with a probability of 1 - 1e-5: the kernel draws them at random.)
TEST(ChooseBus, RunsAtTheSameTimeNeverShareABus) {
  constexpr int threads = 4;
  constexpr int per_thread = 150;
  constexpr int in_child = 200;
  int ports[2];
  int parent_done[2];
  ASSERT_EQ(pipe(ports), 0);
  ASSERT_EQ(pipe(parent_done), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ports[0]);
    close(parent_done[1]);
    std::vector<ChosenBus> mine;
    std::string text;
    for (int i = 0; i < in_child; ++i) {
      mine.push_back(choose_bus("udp"));
      text += mine.back().spec + "\n";
    }
    // Held until the parent has chosen all of its own and closed its end.
    const bool ok = write(ports[1], text.data(), text.size()) == static_cast<ssize_t>(text.size());
    char wait_for_parent = 0;
    [[maybe_unused]] const auto n = read(parent_done[0], &wait_for_parent, 1);
    _exit(ok ? 0 : 1);
  }
  close(ports[1]);
  close(parent_done[0]);
  std::vector<std::vector<ChosenBus>> chosen(threads);
  {
    std::vector<std::thread> pickers;
    for (int t = 0; t < threads; ++t)
      pickers.emplace_back([&, t] {
        for (int i = 0; i < per_thread; ++i) chosen[t].push_back(choose_bus("udp"));
      });
    for (auto& p : pickers) p.join();
  }
  std::set<std::string> specs;
  for (const auto& c : chosen)
    for (const auto& b : c) specs.insert(b.spec);
  std::string text;
  char chunk[4096];
  while (std::count(text.begin(), text.end(), '\n') < in_child) {
    const ssize_t n = read(ports[0], chunk, sizeof chunk);
    if (n <= 0) break;
    text.append(chunk, static_cast<std::size_t>(n));
  }
  close(ports[0]);
  close(parent_done[1]);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_EQ(status, 0);
  std::istringstream lines(text);
  int from_child = 0;
  for (std::string line; std::getline(lines, line); ++from_child) specs.insert(line);
  EXPECT_EQ(from_child, in_child);
  EXPECT_EQ(specs.size(), static_cast<std::size_t>(threads * per_thread + in_child))
      << "two runs were handed the same bus";
}

class RunDir : public tests::TempDirTest {
 protected:
  RunDir() : TempDirTest("flatfloor-launcher") {}
};

TEST_F(RunDir, CreatedClearedOrRefused) {
  std::ostringstream progress;
  const auto run = dir_ / "out" / "hold";
  { const auto held = prepare_run_dir(run, progress); }
  EXPECT_TRUE(fs::is_directory(run));
  EXPECT_EQ(progress.str(), "");

  std::ofstream(run / "plant.fflog") << "x";
  std::ofstream(run / "plant.stderr") << "x";
  fs::create_directories(run / "csv");
  { const auto held = prepare_run_dir(run, progress); }
  EXPECT_EQ(fs::directory_iterator(run)->path().filename(), fs::path(run_lock_file));
  EXPECT_EQ(std::distance(fs::directory_iterator(run), fs::directory_iterator()), 1);
  EXPECT_THAT(progress.str(), HasSubstr("clearing " + run.string() + " (the previous run's 3 files)"));

  std::ofstream(run / "plant.json") << "{}";
  std::ofstream(run / "notes.md") << "mine";
  try {
    const auto held = prepare_run_dir(run, progress);
    FAIL() << "cleared a folder with a file no run writes";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("holds notes.md, which no run writes; refusing to clear it"));
  }
  EXPECT_TRUE(fs::exists(run / "notes.md"));
  EXPECT_TRUE(fs::exists(run / "plant.json"));

  std::ofstream(dir_ / "file") << "x";
  EXPECT_THROW(static_cast<void>(prepare_run_dir(dir_ / "file", progress)), std::runtime_error);
}

// A folder another run holds is refused before anything in it is touched, and is free again once
// that run lets go.
TEST_F(RunDir, ASecondRunOnTheSameFolderIsRefused) {
  std::ostringstream progress;
  const auto run = dir_ / "out";
  std::optional<Held> first = prepare_run_dir(run, progress);
  std::ofstream(run / "plant.fflog") << "the first run's";
  try {
    const auto second = prepare_run_dir(run, progress);
    FAIL() << "a second run took a folder the first holds";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(run.string() + ": another run is using this folder"));
  }
  EXPECT_EQ(tests::read_text(run / "plant.fflog"), "the first run's");
  first.reset();
  { const auto second = prepare_run_dir(run, progress); }
  EXPECT_FALSE(fs::exists(run / "plant.fflog"));

  // Any holder of the lock counts, not only this process's runs.
  const int other = open((run / run_lock_file).c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(other, 0);
  ASSERT_EQ(flock(other, LOCK_EX), 0);
  EXPECT_THROW(static_cast<void>(prepare_run_dir(run, progress)), std::runtime_error);
  close(other);
}

class Processes : public tests::TempDirTest {
 protected:
  Processes() : TempDirTest("flatfloor-processes") {}

  static ProcessSpec sh(const std::string& name, const std::string& script,
                        std::vector<int> keep = {}) {
    return {name, "/bin/bash", {"-c", script}, std::move(keep)};
  }

  // The next exit, skipping nothing else: these tests send no signals unless they say so.
  static ProcessGroup::Event next_exit(ProcessGroup& group) {
    const auto e = group.wait(std::chrono::seconds(30));
    EXPECT_EQ(e.kind, ProcessGroup::Event::Kind::exited);
    return e;
  }
};

TEST_F(Processes, ExitStatusesAndStderr) {
  ProcessGroup group(dir_);
  group.start(sh("three", "echo said >&2; exit 3"));
  auto e = next_exit(group);
  EXPECT_EQ(e.name, "three");
  EXPECT_EQ(e.status, 3);
  EXPECT_EQ(tests::read_text(dir_ / "three.stderr"), "said\n");
  ASSERT_EQ(group.cpu_seconds().count("three"), 1u) << "its CPU time, from wait4";
  EXPECT_GE(group.cpu_seconds().at("three"), 0.0);

  group.start(sh("killed", "kill -KILL $$"));
  e = next_exit(group);
  EXPECT_EQ(e.status, 128 + SIGKILL);
  EXPECT_EQ(group.running_count(), 0u);
}

TEST_F(Processes, OnlyTheGivenDescriptorsAreInherited) {
  int kept[2];
  int other[2];
  ASSERT_EQ(pipe2(kept, O_CLOEXEC), 0);
  ASSERT_EQ(pipe2(other, O_CLOEXEC), 0);
  ProcessGroup group(dir_);
  group.start(sh("child",
                 "echo hello >&" + std::to_string(kept[1]) + "; [ -e /proc/self/fd/" +
                     std::to_string(other[1]) + " ] && exit 1; exit 0",
                 {kept[1]}));
  close(kept[1]);
  EXPECT_EQ(next_exit(group).status, 0) << "a descriptor not asked for stays behind";
  char buffer[16] = {};
  EXPECT_EQ(read(kept[0], buffer, sizeof buffer), 6);
  EXPECT_STREQ(buffer, "hello\n");
  for (const int fd : {kept[0], other[0], other[1]}) close(fd);
}

TEST_F(Processes, AProgramThatCannotRun) {
  ProcessGroup group(dir_);
  try {
    group.start({"ghost", dir_ / "no-such-program", {}, {}});
    FAIL() << "started a missing program";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("ghost: cannot run " + (dir_ / "no-such-program").string()));
  }
  EXPECT_EQ(group.running_count(), 0u);
}

TEST_F(Processes, StopAllTermsThenKills) {
  int ready[2];
  ASSERT_EQ(pipe2(ready, O_CLOEXEC), 0);
  ProcessGroup group(dir_);
  // One ends on SIGTERM; the other ignores it (exec keeps SIG_IGN) and is killed after the grace.
  group.start(sh("polite", "exec tail -f /dev/null"));
  group.start(sh("stubborn", "trap '' TERM; echo >&" + std::to_string(ready[1]) +
                                 "; exec tail -f /dev/null",
                 {ready[1]}));
  close(ready[1]);
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1) << "the trap is set";
  close(ready[0]);
  EXPECT_TRUE(group.running("polite"));
  const auto exits = group.stop_all(std::chrono::milliseconds(300));
  ASSERT_EQ(exits.size(), 2u);
  for (const auto& e : exits)
    EXPECT_EQ(e.status, 128 + (e.name == "polite" ? SIGTERM : SIGKILL)) << e.name;
  EXPECT_EQ(group.running_count(), 0u);
}

TEST_F(Processes, SigintToTheLauncherIsAnEvent) {
  ProcessGroup group(dir_);
  group.start(sh("idle", "exec tail -f /dev/null"));
  ASSERT_EQ(raise(SIGINT), 0);  // blocked: it waits in the signalfd
  const auto e = group.wait(std::chrono::seconds(30));
  EXPECT_EQ(e.kind, ProcessGroup::Event::Kind::signal);
  EXPECT_EQ(e.signal, SIGINT);
  EXPECT_TRUE(group.running("idle")) << "children do not get the launcher's signals";
  group.stop_all(std::chrono::seconds(5));
}

// A follower: checks its serial device, then answers ticks until "end". STANDIN_<NAME>_EXIT
// makes it exit with that status at its first tick instead; STANDIN_<NAME>_SAY is its last word.
// STANDIN_<NAME>_STOP=FILE: it writes its pid there and stops itself (SIGSTOP) at once;
// STANDIN_<NAME>_AFTER_STOP=FILE: it waits until the process of that pid is stopped.
constexpr const char* follower_script = R"(#!/bin/bash
name=$(basename "$0" | sed 's/^flatfloor-//; s/link-//')
while [ $# -gt 0 ]; do
  case "$1" in
    --lockstep) ep=$2; shift ;;
    --device|--vehicle) dev=$2; shift ;;
  esac
  shift
done
case "$dev" in
  fd:*) [ -e /proc/self/fd/${dev#fd:} ] || { echo "$name: $dev is not open" >&2; exit 9; } ;;
  *) [ -c "$dev" ] || { echo "$name: no device $dev" >&2; exit 9; } ;;
esac
rest=${ep#*:}; r=${rest%%:*}; w=${rest#*:}
eval "code=\${STANDIN_$(echo $name | tr a-z A-Z)_EXIT:-}"
eval "say=\${STANDIN_$(echo $name | tr a-z A-Z)_SAY:-}"
eval "stop=\${STANDIN_$(echo $name | tr a-z A-Z)_STOP:-}"
eval "after=\${STANDIN_$(echo $name | tr a-z A-Z)_AFTER_STOP:-}"
if [ -n "$stop" ]; then echo $$ > "$stop.new"; mv "$stop.new" "$stop"; kill -STOP $$; fi
if [ -n "$after" ]; then
  while :; do
    if [ -s "$after" ]; then
      state=$(sed 's/.*) //' /proc/$(cat "$after")/stat | cut -c1); [ "$state" = T ] && break
    fi
    sleep 0.01
  done
fi
while read -r line <&$r; do
  case "$line" in
    end) exit 0 ;;
    tick*) if [ -n "$code" ]; then echo "$say" >&2; exit "$code"; fi
           set -- $line; echo "done $2" >&$w ;;
  esac
done
exit 7
)";

// The plant: one tick to every follower in turn, then end to each; STANDIN_PLANT_EXIT is its
// status; STANDIN_PLANT_INTERRUPT makes it send SIGINT to the launcher and wait to be stopped.
constexpr const char* plant_script = R"(#!/bin/bash
set -- "$@"
ends=""
for a in "$@"; do
  case "$prev" in --follower) ends="$ends ${a#*:}" ;; esac
  prev=$a
done
if [ -n "$STANDIN_PLANT_INTERRUPT" ]; then kill -INT $PPID; exec tail -f /dev/null; fi
for e in $ends; do
  r=${e%%:*}; w=${e#*:}
  echo "tick 1 0" >&$w
  read -r answer <&$r || { echo "plant: a follower left" >&2; exit 3; }
done
for e in $ends; do echo end >&${e#*:}; done
exit ${STANDIN_PLANT_EXIT:-0}
)";

class StandIns : public tests::TempDirTest {
 protected:
  StandIns() : TempDirTest("flatfloor-standins") {}

  void SetUp() override {
    TempDirTest::SetUp();
    fs::create_directories(dir_ / "bin");
    for (const char* name : {"flatfloor-mainframe", "flatfloor-link-emu", "flatfloor-onboard"})
      install(name, follower_script);
    install("flatfloor-plant", plant_script);
    write("commands.csv", "t,yaw,x,y,z,pitch,roll,mode\n0,0,0,0,0,0,0,1\n");
    // Checked before anything starts, as every file a scenario names.
    write("vehicle.toml", tests::read_text(fs::path(FLATFLOOR_SOURCE_DIR) / "config/vehicle.toml"));
    for (const char* v : {"STANDIN_MAINFRAME_EXIT", "STANDIN_MAINFRAME_SAY", "STANDIN_ONBOARD_EXIT",
                          "STANDIN_ONBOARD_SAY", "STANDIN_PLANT_EXIT", "STANDIN_PLANT_INTERRUPT",
                          "STANDIN_ONBOARD_STOP", "STANDIN_MAINFRAME_AFTER_STOP"})
      unsetenv(v);
    options_.bin_dir = dir_ / "bin";
    options_.run_dir = dir_ / "run";
    options_.stop_grace = std::chrono::seconds(5);
  }

  void install(const std::string& name, const std::string& script) {
    const auto file = write("bin/" + name, script);
    fs::permissions(file, fs::perms::owner_all);
  }

  Scenario scenario(const std::string& link) {
    return load_scenario(write("s.toml", "name = \"standin\"\nduration = 1.0\n"
                                         "[mainframe]\ncommands = \"commands.csv\"\n"
                                         "[onboard]\nvehicle = \"vehicle.toml\"\n" +
                                             link));
  }

  RunReport run(const Scenario& s) {
    std::ostringstream progress;
    auto report = run_scenario(s, options_, progress);
    progress_ = progress.str();
    return report;
  }

  LaunchOptions options_;
  std::string progress_;
};

TEST_F(StandIns, ACompleteRunThroughTheEmulator) {
  const auto report = run(scenario("[link]\ndelay = 0.5\n"));
  EXPECT_EQ(report.summary.outcome, Outcome::complete) << report.summary.failure;
  EXPECT_TRUE(report.summary.passed()) << format_summary(report.summary);
  EXPECT_EQ(report.run_dir, dir_ / "run");
  EXPECT_TRUE(fs::exists(dir_ / "run" / "link-emu.toml"));
  EXPECT_THAT(tests::read_text(dir_ / "run" / "launch.txt"), HasSubstr("flatfloor-plant"));
  // No real logs: the figures are missing, and say so.
  EXPECT_THAT(report.summary.notes, ::testing::Contains(HasSubstr("plant.fflog")));
  EXPECT_THAT(progress_, HasSubstr("through the link emulator"));
}

TEST_F(StandIns, TheVehicleAborting) {
  setenv("STANDIN_ONBOARD_EXIT", "4", 1);
  setenv("STANDIN_ONBOARD_SAY", "hardware failure: DAC node silent", 1);
  const auto report = run(scenario(""));
  EXPECT_EQ(report.summary.outcome, Outcome::abort);
  EXPECT_THAT(progress_, HasSubstr("onboard exited with status 4: hardware failure: DAC node silent"));
}

TEST_F(StandIns, AnUnexpectedExitStopsTheRest) {
  setenv("STANDIN_MAINFRAME_EXIT", "1", 1);
  setenv("STANDIN_MAINFRAME_SAY", "hand.dat:3: expected 12 digits", 1);
  const auto report = run(scenario("[link]\ndelay = 0.5\n"));
  EXPECT_EQ(report.summary.outcome, Outcome::failed);
  EXPECT_THAT(report.summary.failure,
              HasSubstr("mainframe exited with status 1: hand.dat:3: expected 12 digits"));
  EXPECT_FALSE(report.summary.passed());
}

// TOM-B stopped (SIGSTOP): the mainframe then fails on its lost telemetry, but the blame is TOM-B's.
TEST_F(StandIns, AStoppedProcessIsNamedNotThePeerThatNoticed) {
  const auto pid_file = dir_ / "onboard.pid";
  setenv("STANDIN_ONBOARD_STOP", pid_file.c_str(), 1);
  setenv("STANDIN_MAINFRAME_AFTER_STOP", pid_file.c_str(), 1);
  setenv("STANDIN_MAINFRAME_EXIT", "1", 1);
  setenv("STANDIN_MAINFRAME_SAY", "no telemetry for 3 s: the link is lost", 1);
  options_.stop_grace = std::chrono::seconds(1);
  const auto report = run(scenario(""));
  EXPECT_EQ(report.summary.outcome, Outcome::failed);
  // The blame first; the exits after it in the order they were reaped (under load the plant's,
  // seeing its follower's pipe close, can come before the mainframe's own).
  EXPECT_THAT(report.summary.failure,
              ::testing::StartsWith("onboard stopped answering: it is stopped (SIGSTOP or a "
                                    "debugger); then "));
  EXPECT_THAT(report.summary.failure,
              HasSubstr("mainframe exited with status 1: no telemetry for 3 s: the link is lost"));
  EXPECT_THAT(progress_, HasSubstr("flatfloor: onboard stopped answering"));
}

TEST_F(StandIns, ACollision) {
  setenv("STANDIN_PLANT_EXIT", "6", 1);
  auto s = scenario("");
  s.pass.expect = Expect::collision;
  const auto report = run(s);
  EXPECT_EQ(report.summary.outcome, Outcome::collision);
  // The plant's summary JSON is missing here, so the collision criterion fails with "none".
  EXPECT_FALSE(report.summary.passed());
}

TEST_F(StandIns, CtrlCStopsEverything) {
  setenv("STANDIN_PLANT_INTERRUPT", "1", 1);
  const auto report = run(scenario("[link]\ndelay = 0.5\n"));
  EXPECT_EQ(report.summary.outcome, Outcome::interrupted);
  EXPECT_THAT(progress_, HasSubstr("interrupted: stopping the run"));
}

TEST_F(StandIns, AMissingProgramIsAFailedRun) {
  fs::remove(dir_ / "bin" / "flatfloor-onboard");
  const auto report = run(scenario(""));
  EXPECT_EQ(report.summary.outcome, Outcome::failed);
  EXPECT_THAT(report.summary.failure, HasSubstr("onboard: cannot run"));
}

}  // namespace
}  // namespace flatfloor::sim
