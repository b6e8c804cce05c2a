// Issue 7's hardware half: `flatfloor ace PLAN --link DEVICE` flies a plan on a TOM-B it did not
// start, and `flatfloor-calib` fits the executive's own log. The vehicle here is what a board
// runs: flatfloor-onboard by itself in real time, its link a pty (the board's serial line), its
// devices flatfloor-plant's nodes on a private bus or, in the vcan rig, on vcan0 (the board's
// can0); the test is the vehicle's operator and the ground's both, as on the floor.
#include <gtest/gtest.h>

#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <thread>

#include "flatfloor/log/log.hpp"
#include "flatfloor/sim/launcher.hpp"
#include "flatfloor/sim/scenario.hpp"

#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

#ifndef FLATFLOOR_ACE_VCAN
#define FLATFLOOR_ACE_VCAN 0  // test_ace_vehicle_vcan (the vcan rig's) sets it to 1
#endif
#if FLATFLOOR_ACE_VCAN
#define AceOnTheVehicle AceOnTheVehicleOverVcan  // ctest needs the two variants' names apart
#endif

namespace flatfloor::sim {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path source = FLATFLOOR_SOURCE_DIR;
const fs::path bin = FLATFLOOR_BINARY_DIR "/bin";

class AceOnTheVehicle : public tests::TempDirTest {
 protected:
  AceOnTheVehicle() : TempDirTest("flatfloor-ace-vehicle") {}
  ~AceOnTheVehicle() override {
    for (const int fd : {master_, slave_})
      if (fd >= 0) close(fd);
  }

  // The board's serial line: raw, TOM-B on the master (inherited), the mainframe on the slave.
  void open_line() {
    char name[256] = {};
    ASSERT_EQ(openpty(&master_, &slave_, name, nullptr, nullptr), 0);
    termios t{};
    tcgetattr(slave_, &t);
    cfmakeraw(&t);
    tcsetattr(slave_, TCSANOW, &t);
    slave_name_ = name;
  }

  int master_ = -1;
  int slave_ = -1;
  std::string slave_name_;
};

// config/plant.toml with ten times the rotational and four times the translational friction:
// each run of the plan comes to rest within seconds, so that the real-time flight stays short.
std::string quick_plant() {
  std::string text = tests::read_text(source / "config/plant.toml");
  text = tests::replaced(text, "translational_friction = 0.005 ", "translational_friction = 0.02 ");
  return tests::replaced(text, "rotational_friction = 0.0005 ", "rotational_friction = 0.005 ");
}

// The executive's ACE firings: loads of six channels (both sides of a pair, or a couple) with one
// count of whole major cycles.
struct AceLoad {
  double t = 0.0;  // s
  std::vector<std::size_t> channels;
  double count = 0.0;
};

std::vector<AceLoad> ace_loads(const std::vector<log::Sample>& rows) {
  std::vector<AceLoad> loads;
  for (const auto& row : rows) {
    AceLoad load{static_cast<double>(row.t_ns) * 1e-9, {}, 0.0};
    bool one_count = true;
    for (std::size_t c = 0; c < row.values.size(); ++c) {
      if (row.values[c] == 0.0) continue;
      one_count = one_count && (load.channels.empty() || row.values[c] == load.count);
      load.channels.push_back(c);
      load.count = row.values[c];
    }
    if (load.channels.size() == 6 && one_count && std::fmod(load.count, 1000.0) == 0.0)
      loads.push_back(load);
  }
  return loads;
}

// The plant's counter node took `load` within 20 ms: a row of its counters stream (loaded,
// on, then ch1..ch40 left) with every channel of the load at its count, or a couple of ticks
// less (the load's frames come one by one). The plant stamps the row with the tick it had
// integrated to when the frames came, a little before the executive's stamp, taken as it sent.
bool taken(const AceLoad& load, const std::vector<log::Sample>& plant_counters) {
  return std::any_of(plant_counters.begin(), plant_counters.end(), [&](const log::Sample& row) {
    const double t = static_cast<double>(row.t_ns) * 1e-9;
    if (t < load.t - 0.005 || t > load.t + 0.02) return false;
    return std::all_of(load.channels.begin(), load.channels.end(), [&](std::size_t c) {
      const double left = row.values[2 + c];
      return left <= load.count && left >= load.count - 20.0;
    });
  });
}

struct MatchedSamples {
  std::size_t recorded = 0;  // in the executive's log
  std::size_t matched = 0;   // found, in order, among the plant's (the same three raw counts)
  std::vector<double> differences;  // s: of their times, sorted
  double quantile(double q) const {
    return differences.at(static_cast<std::size_t>(q * static_cast<double>(differences.size() - 1)));
  }
};

MatchedSamples match_samples(const std::vector<log::Sample>& recorded,
                             const std::vector<log::Sample>& plant) {
  MatchedSamples m;
  m.recorded = recorded.size();
  std::size_t next = 0;
  for (const auto& s : recorded) {
    for (std::size_t k = next; k < plant.size() && plant[k].t_ns < s.t_ns + 500'000'000; ++k) {
      if (!std::equal(s.values.begin(), s.values.end(), plant[k].values.begin())) continue;
      ++m.matched;
      m.differences.push_back(std::abs(static_cast<double>(s.t_ns - plant[k].t_ns)) * 1e-9);
      next = k + 1;
      break;
    }
  }
  std::sort(m.differences.begin(), m.differences.end());
  return m;
}

TEST_F(AceOnTheVehicle, ThePlanFliesOverTheLinkAndTheExecutivesOwnLogIsFitted) {
  open_line();
  const auto plant = write("plant.toml", quick_plant());
  // The executive knows the plant's navigation scale, as the board's config would.
  const auto vehicle = write("vehicle.toml",
                             calibrated_vehicle(source / "config/vehicle.toml",
                                                source / "config/scenarios/calibration/plant.toml"));
  const auto board = dir_ / "board";
  fs::create_directories(board);
  // The board's can0: kernel SocketCAN inside the vcan rig (label vcan), else a private UDP bus.
  const ChosenBus chosen = choose_bus(FLATFLOOR_ACE_VCAN ? "vcan0" : "udp");
  const std::string& bus = chosen.spec;
  const auto onboard_log = board / "onboard.fflog";
  // The executive boots before its nodes, as a board may: it waits for their heartbeats before
  // it sends them anything (its GOHOME would be lost, and the read-back then a failure).
  ProcessGroup tom_b(board);
  std::vector<std::string> onboard_args = {"--config", vehicle.string(), "--device",
                                           "fd:" + std::to_string(master_), "--devices-interface",
                                           bus, "--log", onboard_log.string()};
  // The rig's emulated machine stalls a process now and then for longer than the watchdog's
  // 0.25 s (the nodes' heartbeats then stop: 0.5 s once, in 13 flights there); a board's
  // consumer time is set for its bus, this one for the emulator.
  if (FLATFLOOR_ACE_VCAN) onboard_args.insert(onboard_args.end(), {"--heartbeat-timeout", "1"});
  tom_b.start({"onboard", bin / "flatfloor-onboard", onboard_args, {master_}});
  tom_b.start({"plant", bin / "flatfloor-plant",
               {"--config", plant.string(), "--bus", bus, "--duration", "600", "--log",
                (board / "plant.fflog").string()},
               {}});

  const auto out = dir_ / "ground";
  const int ace = testing::run_program(
      {testing::launcher, "ace", (source / "tests/sim/scenarios/data/ace-realtime-plan.toml").string(),
       "--link", slave_name_, "--vehicle", vehicle.string(), "--out", out.string(),
       "--reposition", "5"},
      dir_ / "ace.txt");
  ASSERT_EQ(ace, 0) << std::ifstream(dir_ / "ace.txt").rdbuf() << "\nonboard: "
                    << std::ifstream(tom_b.stderr_path("onboard")).rdbuf();
  EXPECT_NE(tests::read_text(dir_ / "ace.txt").find("flew 4 ACE runs"), std::string::npos);
  // The mainframe's Stop ends TOM-B's run: every thruster off, exit 0.
  ProcessGroup::Event e;
  do {
    e = tom_b.wait(10s);
  } while (e.kind == ProcessGroup::Event::Kind::exited && e.name != "onboard");
  ASSERT_EQ(e.kind, ProcessGroup::Event::Kind::exited) << "TOM-B still runs after the Stop";
  EXPECT_EQ(e.status, 0) << std::ifstream(tom_b.stderr_path("onboard")).rdbuf();
  tom_b.stop_all(5s);

  // The executive's log holds what the vehicle did: every ACE firing it loaded is one the
  // plant's counter node took, and the samples it recorded are the plant's, near their times.
  const auto plant_log = (board / "plant.fflog").string();
  const auto firings = ace_loads(log::read_stream(onboard_log.string(), "onboard.counters"));
  const auto counters = log::read_stream(plant_log, "plant.counters");
  ASSERT_EQ(firings.size(), 4u) << "one load per ACE firing";
  for (std::size_t k = 0; k < firings.size(); ++k)
    EXPECT_TRUE(taken(firings[k], counters)) << "firing " << k + 1 << " at " << firings[k].t;
  const auto samples = match_samples(log::read_stream(onboard_log.string(), "onboard.inertial"),
                                     log::read_stream(plant_log, "plant.inertial"));
  // Six samples a cycle TOM-B flew (it took a command each), but for the cycles whose readings
  // missed the executive's budget, a tenth of the cycle (FLAG 1, a gap): 1 in 100 at most on the
  // host, up to 6 in 100 in the rig's emulated machine (docs/plant.md, "Real time").
  const auto cycles = log::read_stream(onboard_log.string(), "onboard.command").size();
  EXPECT_GE(samples.recorded, 5 * cycles) << cycles << " cycles";
  EXPECT_GE(samples.matched, samples.recorded * 999 / 1000) << "the recorded samples are the plant's";
  // Spread between two SYNCs, a sample's time is the plant's within a few milliseconds (median
  // 0.2 ms on the host, 2.8 in the rig's emulated machine), and within three samples' length
  // (16.7 ms each) but after a late cycle (99th percentile 15 ms on the host, 22 in the rig);
  // the first cycle's samples are what the sampler held since it started. A stamp at the wrong
  // SYNC is a period off, 100 ms.
  EXPECT_LT(samples.quantile(0.5), 0.005);
  EXPECT_LT(samples.quantile(0.99), 0.05);

  const auto result = dir_ / "fit.json";
  ASSERT_EQ(testing::run_program({(bin / "flatfloor-calib").string(), onboard_log.string(),
                                  "--vehicle", vehicle.string(), "-o", result.string()},
                                 dir_ / "calib.txt"),
            0)
      << std::ifstream(dir_ / "calib.txt").rdbuf();
  const auto fit = nlohmann::json::parse(std::ifstream(result));
  int used = 0;
  for (const auto& r : fit["runs"]) used += r.value("used", false);
  EXPECT_EQ(used, 4) << "the four runs, found by the commands TOM-B took\n"
                     << std::ifstream(dir_ / "calib.txt").rdbuf();
  // config/plant.toml's sensors and thrust drop, and the frictions above. Real time on a shared
  // machine adds timing scatter the fit's sigma does not know (docs/calibration.md, "On the
  // vehicle": errors up to 0.1 % of the scales, 2 to 4 sigma); the bounds are several times
  // that, and far inside what a broken record gives (a drive or samples out of step: 2 to 6 %).
  const std::map<std::string, std::pair<double, double>> truth = {
      {"gyro_scale", {1e-5, 0.005e-5}},         {"gyro_offset", {2e-4, 4e-6}},
      {"accel_x_scale", {1e-5, 0.01e-5}},       {"friction_rotation", {0.005, 0.0001}},
      {"friction_translation", {0.02, 0.0004}}, {"drop_factor", {0.8, 0.05}}};
  int checked = 0;
  for (const auto& p : fit["parameters"]) {
    const auto it = truth.find(p["name"].get<std::string>());
    if (it == truth.end()) continue;
    ++checked;
    ASSERT_TRUE(p["fitted"].get<bool>()) << it->first;
    EXPECT_NEAR(p["value"].get<double>(), it->second.first, it->second.second) << it->first;
  }
  EXPECT_EQ(checked, static_cast<int>(truth.size()));
}

// A board whose nodes never come up: TOM-B says what it waits for, then which never beat, drives
// nothing, and stops as on a hardware failure (exit 4), before it opens its link.
TEST_F(AceOnTheVehicle, TomBNamesTheNodesThatNeverSentAHeartbeat) {
  open_line();
  const ChosenBus chosen = choose_bus(FLATFLOOR_ACE_VCAN ? "vcan0" : "udp");
  const std::string& bus = chosen.spec;
  const int status = testing::run_program(
      {(bin / "flatfloor-onboard").string(), "--config", (source / "config/vehicle.toml").string(),
       "--device", slave_name_, "--devices-interface", bus, "--devices-timeout", "0.3"},
      dir_ / "onboard.txt");
  EXPECT_EQ(status, 4);
  const std::string nodes =
      "the down-counter node (0x10), the DAC node (0x11), the resolver node (0x12), the "
      "gyro/accelerometer node (0x13), the navigation node (0x14)";
  EXPECT_EQ(tests::read_text(dir_ / "onboard.txt"),
            "flatfloor-onboard: waiting for " + nodes + " (their heartbeats)\n" +
                "flatfloor-onboard: hardware failure: no heartbeat from " + nodes +
                " within 0.3 s of start-up; every thruster off, DACs at zero\n");
}

TEST_F(AceOnTheVehicle, TomBRefusesAHeartbeatTimeoutShorterThanItsCycle) {
  open_line();
  const ChosenBus bus = choose_bus("udp");
  const int status = testing::run_program(
      {(bin / "flatfloor-onboard").string(), "--config", (source / "config/vehicle.toml").string(),
       "--device", slave_name_, "--devices-interface", bus.spec, "--heartbeat-timeout",
       "0.05"},
      dir_ / "onboard.txt");
  EXPECT_EQ(status, 2);
  EXPECT_EQ(tests::read_text(dir_ / "onboard.txt"),
            "flatfloor-onboard: --heartbeat-timeout 0.05: expected s from one major cycle (0.1) to 60\n");
}

// A stop while TOM-B waits for its nodes (systemctl stop on a board whose CAN is down) ends it
// at once, as a stop does: exit 0.
TEST_F(AceOnTheVehicle, TomBStopsWhileWaitingForItsNodes) {
  open_line();
  const ChosenBus chosen = choose_bus(FLATFLOOR_ACE_VCAN ? "vcan0" : "udp");
  const std::string& bus = chosen.spec;
  ProcessGroup tom_b(dir_);
  tom_b.start({"onboard", bin / "flatfloor-onboard",
               {"--config", (source / "config/vehicle.toml").string(), "--device", slave_name_,
                "--devices-interface", bus},
               {}});
  const auto said = [&] { return tests::read_text(tom_b.stderr_path("onboard")); };
  const auto give_up = std::chrono::steady_clock::now() + 10s;
  while (said().find("waiting for") == std::string::npos && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(5ms);
  ASSERT_NE(said().find("waiting for"), std::string::npos) << said();
  const auto exits = tom_b.stop_all(5s);
  ASSERT_EQ(exits.size(), 1u);
  EXPECT_EQ(exits[0].status, 0) << said();
  EXPECT_NE(said().find("flatfloor-onboard: terminated (SIGTERM, SIGINT, or the simulation's end) "
                        "while waiting for the devices; every thruster off, DACs at zero\n"),
            std::string::npos)
      << said();
}

}  // namespace
}  // namespace flatfloor::sim
