// The shipped scenarios with the real programs, in lockstep over the userspace bus: each one's
// summary JSON holds the figures the issue asks for (docs/scenarios.md).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

using testing::expect_all_passed;
using testing::run_flatfloor;
using namespace std::chrono_literals;

class Scenarios : public tests::TempDirTest {
 protected:
  Scenarios() : TempDirTest("flatfloor-scenario-runs") {}
};

TEST_F(Scenarios, HoldSettlesAndHoldsThroughTheDelayedLink) {
  const auto run = run_flatfloor("hold", dir_);
  expect_all_passed(run, dir_);
  const auto& s = run.summary;
  EXPECT_EQ(s["outcome"], "complete");
  EXPECT_DOUBLE_EQ(s["simulated_s"].get<double>(), 100.0);
  // The command reaches TOM-B 0.5 s after it is sent: nothing settles before that.
  EXPECT_GT(s["settling_time_s"].get<double>(), 0.5);
  EXPECT_LE(s["settling_time_s"].get<double>(), 40.0);
  EXPECT_LE(s["worst_after_settling"]["position_m"].get<double>(), 0.005);
  EXPECT_LE(s["worst_after_settling"]["yaw_deg"].get<double>(), 0.5);
  EXPECT_LE(s["final_error"]["position_m"].get<double>(), 0.005);
  EXPECT_GT(s["firings"].get<int>(), 0);
  EXPECT_GT(s["propellant_used_kg"].get<double>(), 0.0);
  EXPECT_LT(s["propellant_used_kg"].get<double>(), 136.4) << "the tank holds 136.4 kg";
  EXPECT_TRUE(s["notes"].empty()) << s["notes"];
  // The run folder: the logs as CSV, the emulator's config, each process's stderr.
  for (const char* f : {"csv/plant.state.csv", "csv/mainframe.command.csv", "link-emu.toml",
                        "vehicle.toml", "plant.stderr", "launch.txt"})
    EXPECT_TRUE(std::filesystem::exists(run.out / f)) << f;
}

// Column `name` of a CSV written by `flatfloor log csv` ("name [unit]" headers), with its times.
std::vector<std::pair<double, double>> csv_column(const std::filesystem::path& file,
                                                  const std::string& name) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::size_t column = 0;
  bool found = false;
  for (std::size_t at = 0, i = 0; at <= line.size(); ++i) {
    const auto end = std::min(line.find(',', at), line.size());
    const auto header = line.substr(at, end - at);
    if (header == name || header.rfind(name + " [", 0) == 0) {
      column = i;
      found = true;
    }
    at = end + 1;
  }
  EXPECT_TRUE(found) << file << " has no column " << name;
  std::vector<std::pair<double, double>> values;
  while (found && std::getline(in, line)) {
    std::vector<std::string> fields;
    for (std::size_t at = 0; at <= line.size();) {
      const auto end = std::min(line.find(',', at), line.size());
      fields.push_back(line.substr(at, end - at));
      at = end + 1;
    }
    values.emplace_back(std::stod(fields.at(0)), std::stod(fields.at(column)));
  }
  return values;
}

TEST_F(Scenarios, LinkCutHoldsSafelyAndRecoversWithoutAJump) {
  const auto run = run_flatfloor("link-cut", dir_);
  expect_all_passed(run, dir_);
  EXPECT_LE(run.summary["largest_jump_m"].get<double>(), 0.01);
  EXPECT_LE(run.summary["settling_time_s"].get<double>(), 50.0) << "settled before the cut";
  // The emulator cut frames both ways, and TOM-B's first telemetry after the cut reports the
  // safe hold of its link watchdog (HoldCause 2), which the next commands clear.
  const auto counters = nlohmann::json::parse(tests::read_text(run.out / "emu.stdout"));
  EXPECT_GT(counters["uplink"]["cut"].get<int>(), 0);
  EXPECT_GT(counters["downlink"]["cut"].get<int>(), 0);
  const auto hold = csv_column(run.out / "csv" / "mainframe.telemetry.csv", "hold");
  const auto first_after = std::find_if(hold.begin(), hold.end(),
                                        [](const auto& h) { return h.first >= 52.0; });
  ASSERT_NE(first_after, hold.end());
  EXPECT_EQ(first_after->second, 2.0) << "at " << first_after->first << " s";
  EXPECT_EQ(hold.back().second, 0.0) << "the hold ends when commands come again";
}

// The cut while the base is moving: from three cycles after the last command reached TOM-B
// (10.4 s) until commands reach it again (12.5 s) no thruster is loaded, and the approach resumes.
TEST_F(Scenarios, LinkCutDuringTheApproachStopsEveryThrusterThenResumes) {
  const auto run = run_flatfloor("link-cut-approach", dir_);
  expect_all_passed(run, dir_);
  const auto loaded = csv_column(run.out / "csv" / "plant.counters.csv", "loaded");
  int during = 0;
  int before = 0;
  int after = 0;
  for (const auto& [t, n] : loaded) {
    if (t > 10.75 && t < 12.45) during += n > 0;
    if (t > 9.0 && t < 10.4) before += n > 0;
    if (t > 12.6 && t < 14.0) after += n > 0;
  }
  EXPECT_EQ(during, 0) << "a thruster was loaded during the safe hold";
  EXPECT_GT(before, 0) << "the base was still being driven when the link went";
  EXPECT_GT(after, 0) << "the approach resumed";
  const auto hold = csv_column(run.out / "csv" / "mainframe.telemetry.csv", "hold");
  const auto first_after = std::find_if(hold.begin(), hold.end(),
                                        [](const auto& h) { return h.first >= 12.0; });
  ASSERT_NE(first_after, hold.end());
  EXPECT_EQ(first_after->second, 2.0) << "at " << first_after->first << " s";
}

// Jet 1 stuck off in the plant from the start, the executive told so: the optimal allocator
// works without it and the hold passes as the hold does.
TEST_F(Scenarios, HoldWithAJetFailedPassesOnTheOptimalAllocator) {
  const auto run = run_flatfloor("hold-jet-failed", dir_);
  expect_all_passed(run, dir_);
  EXPECT_EQ(run.summary["outcome"], "complete");
  EXPECT_LE(run.summary["worst_after_settling"]["position_m"].get<double>(), 0.005);
  EXPECT_LE(run.summary["worst_after_settling"]["yaw_deg"].get<double>(), 0.5);
}

TEST_F(Scenarios, DacDiesAbortsWithMinus99AndEveryThrusterOff) {
  const auto run = run_flatfloor("dac-dies", dir_);
  expect_all_passed(run, dir_);
  const auto& s = run.summary;
  EXPECT_EQ(s["outcome"], "abort");
  EXPECT_GT(s["abort_telemetry_s"].get<double>(), 10.0) << "after the fault at 10 s";
  EXPECT_LE(s["thrusters_off_after_abort_s"].get<double>(), 0.1);
  EXPECT_LT(s["simulated_s"].get<double>(), 12.0) << "the run ends at the abort";
  // TOM-B says what failed.
  const auto said = tests::read_text(run.out / "onboard.stderr");
  EXPECT_NE(said.find("flatfloor-onboard: the devices' fault: heartbeat lost: the DAC node (0x11), at t = 10."),
            std::string::npos)
      << said;
}

TEST_F(Scenarios, BitErrorsDoNotBreakTheHold) {
  const auto run = run_flatfloor("ber", dir_);
  expect_all_passed(run, dir_);
  // The emulator really damaged frames: its counters, printed at exit.
  const auto counters = tests::read_text(run.out / "emu.stdout");
  EXPECT_EQ(counters.find("\"corrupted\": 0,"), std::string::npos) << counters;
}

TEST_F(Scenarios, CollisionStopsTheRunAndSaysWhere) {
  const auto run = run_flatfloor("collision", dir_);
  expect_all_passed(run, dir_);
  const auto& c = run.summary["collision"];
  ASSERT_TRUE(c.is_object());
  // The +x edge is at 13.106 m; TOM-B's corner reaches it with its centre 0.787 m short.
  EXPECT_NEAR(c["x_m"].get<double>(), 13.1064 - 0.7874, 0.05);
  EXPECT_LT(run.summary["simulated_s"].get<double>(), 300.0) << "stopped before the duration";
}

TEST_F(Scenarios, PitchIsTracked) {
  const auto run = run_flatfloor("pitch", dir_);
  expect_all_passed(run, dir_);
  const auto& t = run.summary["tracking"];
  EXPECT_GT(t["samples"].get<int>(), 200);
  EXPECT_LE(t["rms_position_m"].get<double>(), 0.02);
}

TEST_F(Scenarios, YawTranslateIsTracked) {
  const auto run = run_flatfloor("yaw-translate", dir_);
  expect_all_passed(run, dir_);
  EXPECT_LE(run.summary["tracking"]["rms_position_m"].get<double>(), 2.0);
}

TEST_F(Scenarios, ZRateDriveKeepsTheCommandedRate) {
  // Rate mode: Z at 0.016 m/s for 10 s. Once the drive runs at that rate the resolvers read ten
  // steps of their 12 bits a cycle, exactly 0.016 m/s, inside epsl_rate: its DAC keeps the rate's
  // count, 0.016 * DACCAL = 655.04 -> 655; it is not dropped to DACCOF and restarted
  // (docs/onboard.md, deviation 4). plant.dacs logs each change: on once, off once.
  const auto run = run_flatfloor("z-rate", dir_);
  expect_all_passed(run, dir_);
  std::vector<std::pair<double, double>> changes;
  for (const auto& sample : csv_column(run.out / "csv" / "plant.dacs.csv", "z"))
    if (changes.empty() || sample.second != changes.back().second) changes.push_back(sample);
  ASSERT_EQ(changes.size(), 3U) << "the Z DAC changed " << changes.size() - 1 << " times";
  EXPECT_EQ(changes[1].second, 655.0);
  EXPECT_LE(changes[1].first, 0.3) << "the command is taken in the first cycles";
  EXPECT_EQ(changes[2].second, 0.0);
  EXPECT_GE(changes[2].first, 10.0) << "stopped only when the command stops";
  // 9.8 s at 655 / 40940 m/s (the DAC on from 0.2 s to 10 s).
  const auto z = csv_column(run.out / "csv" / "plant.state.csv", "z");
  ASSERT_FALSE(z.empty());
  EXPECT_NEAR(z.back().second, 9.8 * 655.0 / 40940.0, 1e-3);
}

TEST_F(Scenarios, LockstepIsDeterministic) {
  const auto first = run_flatfloor("pitch", dir_ / "a");
  const auto second = run_flatfloor("pitch", dir_ / "b");
  for (const char* key : {"firings", "propellant_used_kg", "tracking", "final_error"})
    EXPECT_EQ(first.summary[key], second.summary[key]) << key;
  // The logs too, byte for byte: the bus's frames of one instant reach the plant in an order the
  // scheduler chooses, and are logged in id order.
  int compared = 0;
  for (const auto& e : std::filesystem::directory_iterator(first.out / "csv")) {
    const auto name = e.path().filename();
    EXPECT_TRUE(tests::read_text(e.path()) == tests::read_text(second.out / "csv" / name))
        << name << " differs between two runs";
    ++compared;
  }
  EXPECT_GE(compared, 10);
  EXPECT_TRUE(std::filesystem::exists(first.out / "csv" / "can.csv"));
}

// The launcher SIGKILLed mid-run, with one of its processes stopped (SIGSTOP) so that the others
// are caught waiting on it in lockstep: every one of them exits, the stopped one once continued.
// None waits out a lockstep timeout (30 s or more) for a peer that will never answer.
class Orphans : public Scenarios, public ::testing::WithParamInterface<const char*> {};

std::vector<pid_t> children_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
  return {std::istream_iterator<pid_t>(in), std::istream_iterator<pid_t>()};
}

std::string name_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/comm");
  std::string name;
  std::getline(in, name);
  return name;
}

TEST_P(Orphans, KillingTheLauncherLeavesNoProcessRunning) {
  // Orphans are handed to this process, which can then wait for them.
  ASSERT_EQ(prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  std::vector<std::string> args = {testing::launcher, "run",
                                   FLATFLOOR_SOURCE_DIR "/config/scenarios/hold.toml", "--out",
                                   (dir_ / "run").string(), "--no-plots"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, (dir_ / "launcher.txt").c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t launcher = -1;
  ASSERT_EQ(posix_spawn(&launcher, argv[0], &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);

  // The plant, the mainframe, the emulator and the on-board executive, each its program.
  // /proc's comm: the program's name cut to 15 characters.
  const std::string held = (std::string("flatfloor-") + GetParam()).substr(0, 15);
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  std::vector<pid_t> children;
  pid_t stopped = -1;
  while (stopped < 0 && std::chrono::steady_clock::now() < give_up) {
    children = children_of(launcher);
    std::vector<std::string> names;
    for (const pid_t c : children) names.push_back(name_of(c));
    const auto it = std::find(names.begin(), names.end(), held);
    const bool all_started = children.size() == 4 &&
                             std::all_of(names.begin(), names.end(), [](const std::string& n) {
                               return n.rfind("flatfloor-", 0) == 0;
                             });
    if (all_started && it != names.end()) {
      stopped = children[static_cast<std::size_t>(it - names.begin())];
      ASSERT_EQ(kill(stopped, SIGSTOP), 0);
    } else {
      std::this_thread::sleep_for(10ms);  // polling a condition
    }
  }
  ASSERT_GT(stopped, 0) << "the run's four processes never appeared";
  ASSERT_EQ(kill(launcher, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);

  // Reaped (they are ours now) or, if not yet, still there: a bound, not a timing.
  const auto wait_gone = [](pid_t pid, std::chrono::seconds bound) {
    const auto end = std::chrono::steady_clock::now() + bound;
    while (std::chrono::steady_clock::now() < end) {
      if (waitpid(pid, nullptr, WNOHANG) == pid) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  };
  for (const pid_t c : children) {
    if (c == stopped) continue;
    EXPECT_TRUE(wait_gone(c, 20s)) << name_of(c) << " outlived the launcher";
  }
  ASSERT_EQ(kill(stopped, SIGCONT), 0);
  EXPECT_TRUE(wait_gone(stopped, 20s)) << held << " outlived the launcher once continued";
  for (const pid_t c : children) kill(c, SIGKILL);  // none, unless a check above failed
  for (const pid_t c : children) waitpid(c, nullptr, WNOHANG);
  prctl(PR_SET_CHILD_SUBREAPER, 0);
}

INSTANTIATE_TEST_SUITE_P(HeldProcess, Orphans, ::testing::Values("plant", "mainframe"));

}  // namespace
}  // namespace flatfloor::sim
