// Scenario files: the shipped ones load with the figures docs/scenarios.md gives them, and every
// mistake in a file is one error naming the file, the line and what was expected.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <toml++/toml.h>

#include "flatfloor/config/error.hpp"
#include "flatfloor/sim/scenario.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr double degree = std::numbers::pi / 180.0;
const fs::path scenarios = fs::path(FLATFLOOR_SOURCE_DIR) / "config" / "scenarios";

TEST(ShippedScenarios, EveryOneLoads) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(scenarios)) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    const auto s = load_scenario(entry.path());
    EXPECT_EQ(s.name, entry.path().stem().string()) << "a scenario's name is its file's name";
    EXPECT_FALSE(s.description.empty());
    ++count;
  }
  EXPECT_EQ(count, 12);
}

TEST(ShippedScenarios, HoldIsChapter45ThroughTheDelayedLink) {
  const auto s = load_scenario(scenarios / "hold.toml");
  EXPECT_EQ(s.duration, 100.0);
  EXPECT_EQ(s.clock, ClockMode::lockstep);
  EXPECT_EQ(s.bus, "udp");
  EXPECT_EQ(s.mainframe.commands, (scenarios / "../commands/hold.csv").lexically_normal());
  EXPECT_TRUE(s.mainframe.hand.empty());
  EXPECT_EQ(s.link.delay, 0.5);
  EXPECT_TRUE(s.link.emulated());
  EXPECT_EQ(s.onboard.vehicle, (scenarios / "../vehicle.toml").lexically_normal());
  EXPECT_EQ(s.pass.expect, Expect::complete);
  EXPECT_EQ(s.pass.settle_position, 0.005);
  EXPECT_NEAR(*s.pass.settle_yaw, 0.5 * degree, 1e-15);
  EXPECT_EQ(s.pass.hold_for, 60.0);
}

TEST(ShippedScenarios, FaultsOutagesAndHandScripts) {
  const auto cut = load_scenario(scenarios / "link-cut.toml");
  ASSERT_EQ(cut.link.outages.size(), 1u);
  EXPECT_EQ(cut.link.outages[0].start, 50.0);
  EXPECT_EQ(cut.link.outages[0].end, 52.0);
  EXPECT_EQ(cut.pass.no_jump, 0.01);

  const auto dac = load_scenario(scenarios / "dac-dies.toml");
  ASSERT_EQ(dac.plant.faults.size(), 1u);
  EXPECT_EQ(dac.plant.faults[0].kind, "dac-dies");
  EXPECT_EQ(dac.plant.faults[0].time, 10.0);
  EXPECT_EQ(dac.plant.faults[0].text, "dac-dies@10.0");
  EXPECT_FALSE(dac.link.emulated()) << "one pty pair, no emulator";
  EXPECT_EQ(dac.pass.expect, Expect::abort);

  const auto ber = load_scenario(scenarios / "ber.toml");
  EXPECT_EQ(ber.link.bit_error_rate, 1e-4);
  EXPECT_EQ(ber.link.seed, 7u);

  const auto pitch = load_scenario(scenarios / "pitch.toml");
  EXPECT_EQ(pitch.mainframe.hand, (scenarios / "../hand/pitch.dat").lexically_normal());
  EXPECT_EQ(pitch.mainframe.config, scenarios / "mainframe/pitch.toml");
  ASSERT_TRUE(pitch.plant.initial.has_value());
  EXPECT_EQ(pitch.plant.initial->x, 5.0);

  EXPECT_EQ(load_scenario(scenarios / "collision.toml").pass.expect, Expect::collision);
}

class ScenarioErrors : public tests::TempDirTest {
 protected:
  ScenarioErrors() : TempDirTest("flatfloor-scenarios") {}

  void SetUp() override {
    TempDirTest::SetUp();
    write("commands.csv", "t,yaw,x,y,z,pitch,roll,mode\n0,0,0,0,0,0,0,1\n");
    write("vehicle.toml", "");
    write("hand.dat", "000000 000000\n");
  }

  // A valid scenario; the tests change one line of it.
  static std::string valid() {
    return "name = \"t\"\n"                       // 1
           "duration = 10.0\n"                    // 2
           "[mainframe]\n"                        // 3
           "commands = \"commands.csv\"\n"        // 4
           "[onboard]\n"                          // 5
           "vehicle = \"vehicle.toml\"\n"         // 6
           "[link]\n"                             // 7
           "delay = 0.5\n"                        // 8
           "[plant]\n"                            // 9
           "faults = [\"dac-dies@5\"]\n"          // 10
           "[pass]\n"                             // 11
           "settle_position = 0.005\n";           // 12
  }

  // The message of the ConfigError that loading `text` throws ("" if it loads).
  std::string error_of(const std::string& text) {
    const auto file = write("s.toml", text);
    try {
      load_scenario(file);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  }

  std::string at(int line) const { return (dir_ / "s.toml").string() + ":" + std::to_string(line); }
};

TEST_F(ScenarioErrors, TheValidOneLoads) {
  const auto file = write("s.toml", valid());
  const auto s = load_scenario(file);
  EXPECT_EQ(s.mainframe.commands, dir_ / "commands.csv");
  EXPECT_EQ(s.onboard.vehicle, dir_ / "vehicle.toml");
  EXPECT_FALSE(s.plant.initial.has_value());
  EXPECT_EQ(s.pass.track_from, 0.0);
  EXPECT_FALSE(s.pass.hold_for.has_value());
}

TEST_F(ScenarioErrors, SyntaxAndMissingFile) {
  EXPECT_THAT(error_of("name = \"t\"\nduration = = 1\n"), HasSubstr(at(2)));
  EXPECT_THAT(error_of(""), HasSubstr("missing key 'name'"));
  try {
    load_scenario(dir_ / "absent.toml");
    FAIL() << "no error for a missing file";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("absent.toml"));
  }
}

TEST_F(ScenarioErrors, TopLevel) {
  const auto text = valid();
  EXPECT_THAT(error_of(tests::replaced(text, "name = \"t\"\n", "")), HasSubstr("missing key 'name'"));
  EXPECT_THAT(error_of(tests::replaced(text, "name = \"t\"", "name = \"a/b\"")),
              HasSubstr(at(1) + ": name: expected letters, digits"));
  EXPECT_THAT(error_of(tests::replaced(text, "name = \"t\"", "name = 3")),
              HasSubstr(at(1) + ": name: expected a string, got a integer"));
  EXPECT_THAT(error_of(tests::replaced(text, "duration = 10.0\n", "")),
              HasSubstr("missing key 'duration'"));
  EXPECT_THAT(error_of(tests::replaced(text, "duration = 10.0", "duration = -1")),
              HasSubstr(at(2) + ": duration: expected a time in s, > 0"));
  EXPECT_THAT(error_of(tests::replaced(text, "duration = 10.0", "duration = nan")),
              HasSubstr(at(2) + ": duration"));
  EXPECT_THAT(error_of(tests::replaced(text, "duration = 10.0", "duration = 10.0\nclock = \"fast\"")),
              HasSubstr(at(3) + ": clock: expected one of \"lockstep\", \"realtime\", got \"fast\""));
  EXPECT_THAT(error_of(tests::replaced(text, "duration = 10.0", "duration = 10.0\nbus = \"a b\"")),
              HasSubstr(at(3) + ": bus: expected \"udp\""));
  EXPECT_THAT(error_of(tests::replaced(text, "duration = 10.0", "duration = 10.0\nspeed = 2")),
              HasSubstr(at(3) + ": unknown key 'speed'"));
}

TEST_F(ScenarioErrors, Mainframe) {
  const auto text = valid();
  EXPECT_THAT(error_of(tests::replaced(text, "[mainframe]\ncommands = \"commands.csv\"\n", "")),
              HasSubstr("missing table [mainframe]"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"", "")),
              HasSubstr(at(3) + ": [mainframe]: expected exactly one of 'commands'"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"",
                                       "commands = \"commands.csv\"\nhand = \"hand.dat\"")),
              HasSubstr("expected exactly one of"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands.csv", "missing.csv")),
              HasSubstr(at(4) + ": mainframe.commands: " + (dir_ / "missing.csv").string() +
                        " is not a file (relative paths are taken from the scenario's folder)"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"",
                                       "commands = \"commands.csv\"\nintegrator = \"exact\"")),
              HasSubstr(at(3) + ": [mainframe]: 'config', 'dat' and 'integrator' are OMM's and "
                                "need 'hand'"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"",
                                       "hand = \"hand.dat\"\ndat = \"commands.csv\"")),
              HasSubstr(at(5) + ": mainframe.dat: " + (dir_ / "commands.csv").string() +
                        " is not a folder"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"",
                                       "hand = \"hand.dat\"\nintegrator = \"euler\"")),
              HasSubstr(at(5) + ": mainframe.integrator: expected one of \"report\", \"exact\""));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"",
                                       "commands = \"commands.csv\"\nhands = 1")),
              HasSubstr(at(5) + ": unknown key 'mainframe.hands'"));
  EXPECT_THAT(error_of(tests::replaced(text, "commands = \"commands.csv\"", "commands = \"\"")),
              HasSubstr(at(4) + ": mainframe.commands: expected a path, got an empty string"));
}

TEST_F(ScenarioErrors, Link) {
  const auto text = valid();
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "delay = -0.5")),
              HasSubstr(at(8) + ": link.delay: expected a time in s from 0 to 60, got -0.5"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "jitter = 61")),
              HasSubstr(at(8) + ": link.jitter: expected a time in s from 0 to 60"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "delay = \"0.5\"")),
              HasSubstr(at(8) + ": link.delay: expected a number, got a string"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "bit_error_rate = 2")),
              HasSubstr(at(8) + ": link.bit_error_rate: expected a probability from 0 to 1"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "seed = 1.5")),
              HasSubstr(at(8) + ": link.seed: expected an integer"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "outages = [[3, 2]]")),
              HasSubstr(at(8) + ": link.outages: expected [start, end] in s with 0 <= start < end"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "outages = [[3, 20]]")),
              HasSubstr("<= the duration (10 s), got [3, 20]"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "outages = [[1, 2, 3]]")),
              HasSubstr(at(8) + ": link.outages[]: expected an array of 2 numbers"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "outages = [[4, 6], [1, 5]]")),
              HasSubstr(at(8) + ": link.outages: [4, 6] overlaps [1, 5]"));
  EXPECT_THAT(error_of(tests::replaced(text, "delay = 0.5", "outages = 3")),
              HasSubstr(at(8) + ": link.outages: expected an array, got a integer"));
}

TEST_F(ScenarioErrors, OnboardDefaultsToTheConfigFolder) {
  // ../vehicle.toml from the scenario's folder: absent here.
  EXPECT_THAT(error_of(tests::replaced(valid(), "[onboard]\nvehicle = \"vehicle.toml\"\n", "")),
              HasSubstr("onboard.vehicle (absent: ../vehicle.toml)"));
  EXPECT_THAT(error_of(tests::replaced(valid(), "vehicle = \"vehicle.toml\"", "vehicle = 1")),
              HasSubstr(at(6) + ": onboard.vehicle: expected a string"));
}

TEST_F(ScenarioErrors, Plant) {
  const auto text = valid();
  EXPECT_THAT(error_of(tests::replaced(text, "dac-dies@5", "dac-dies")),
              HasSubstr(at(10) + ": plant.faults: \"dac-dies\": expected \"kind@T\""));
  EXPECT_THAT(error_of(tests::replaced(text, "dac-dies@5", "dac-dies@5s")),
              HasSubstr("\"dac-dies@5s\": expected \"kind@T\""));
  EXPECT_THAT(error_of(tests::replaced(text, "dac-dies@5", "@5")), HasSubstr("\"@5\""));
  EXPECT_THAT(error_of(tests::replaced(text, "dac-dies@5", "dac-dies@10")),
              HasSubstr("from 0 to the duration (10 s)"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]", "faults = [5]")),
              HasSubstr(at(10) + ": plant.faults: expected strings \"kind@T\", got a integer"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]", "initial_yaw_deg = 3")),
              HasSubstr(at(10) + ": plant.initial_yaw_deg needs plant.initial_position"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]",
                                       "initial_position = [1.0]")),
              HasSubstr(at(10) + ": plant.initial_position: expected an array of 2 numbers"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]",
                                       "initial_position = [1.0, 500]")),
              HasSubstr(at(10) + ": plant.initial_position[1]: expected a position in m"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]",
                                       "initial_position = [1.0, 2.0]\ninitial_yaw_deg = 720")),
              HasSubstr(at(11) + ": plant.initial_yaw_deg: expected an angle in degrees"));

  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]", "faults = [\"dac-die@5\"]")),
              HasSubstr(": plant.faults: \"dac-die@5\": unknown fault 'dac-die' (expected dac-dies, "
                        "nav-lost, counters-dead or jet-off:N, N a JETBUF channel 1..40)"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]", "faults = [\"jet-off:41@5\"]")),
              HasSubstr("unknown fault 'jet-off:41'"));
  EXPECT_THAT(error_of(tests::replaced(text, "faults = [\"dac-dies@5\"]", "faults = [\"jet-off@5\"]")),
              HasSubstr("unknown fault 'jet-off'"));
  EXPECT_NO_THROW(load_scenario(write("jet.toml", tests::replaced(text, "faults = [\"dac-dies@5\"]",
                                                                  "faults = [\"jet-off:7@5\"]"))));

  const auto file = write("s.toml", tests::replaced(text, "faults = [\"dac-dies@5\"]",
                                                    "initial_position = [1.0, -2]\n"
                                                    "initial_yaw_deg = 90\n"
                                                    "faults = [\"nav-lost@3\", \"dac-dies@1.5\"]"));
  const auto s = load_scenario(file);
  ASSERT_TRUE(s.plant.initial.has_value());
  EXPECT_EQ(s.plant.initial->x, 1.0);
  EXPECT_EQ(s.plant.initial->y, -2.0);
  EXPECT_NEAR(s.plant.initial->yaw, std::numbers::pi / 2, 1e-15);
  ASSERT_EQ(s.plant.faults.size(), 2u);
  EXPECT_EQ(s.plant.faults[0].kind, "dac-dies") << "faults in time order";
  EXPECT_EQ(s.plant.faults[0].time, 1.5);
}

TEST_F(ScenarioErrors, Pass) {
  const auto text = valid();
  EXPECT_THAT(error_of(tests::replaced(text, "settle_position = 0.005", "settle_position = 0")),
              HasSubstr(at(12) + ": pass.settle_position: expected"));
  EXPECT_THAT(error_of(tests::replaced(text, "settle_position = 0.005", "expect = \"crash\"")),
              HasSubstr(at(12) + ": pass.expect: expected one of \"complete\", \"abort\", "
                                 "\"collision\", got \"crash\""));
  EXPECT_THAT(error_of(tests::replaced(text, "settle_position = 0.005", "hold_for = 60")),
              HasSubstr(at(11) + ": [pass]: settle_within and hold_for need a band"));
  EXPECT_THAT(error_of(tests::replaced(text, "settle_position = 0.005", "no_jump = 0.01")),
              HasSubstr(at(11) + ": [pass]: no_jump needs an outage"));
  EXPECT_THAT(error_of(tests::replaced(tests::replaced(text, "faults = [\"dac-dies@5\"]", ""),
                                       "settle_position = 0.005", "thrusters_off_within = 0.1")),
              HasSubstr(at(11) + ": [pass]: thrusters_off_within needs a fault"));
  EXPECT_THAT(error_of(tests::replaced(text, "settle_position = 0.005", "track_from = 10")),
              HasSubstr(at(11) + ": pass.track_from: expected a time before the end"));
  EXPECT_THAT(error_of(tests::replaced(text, "settle_position = 0.005", "settle_yaw = 0.5")),
              HasSubstr(at(12) + ": unknown key 'pass.settle_yaw'"))
      << "angles are typed in degrees and say so";
  EXPECT_THAT(error_of(tests::replaced(tests::replaced(text, "[pass]\nsettle_position = 0.005\n", ""),
                                       "duration = 10.0", "duration = 10.0\npass = 1")),
              HasSubstr(at(3) + ": 'pass' must be a table"));
}

TEST_F(ScenarioErrors, CalibrationFragments) {
  write("vehicle.toml", "[initom]\nsnrc = [1.0, 1.0, 1.0]\nmass = 1132.77\n[executive]\nk = 3\n");
  const auto vehicle = dir_ / "vehicle.toml";
  const auto fragment = write("cal.toml", "[initom]\nsnrc = [1e-5, 2e-5, 3e-5]\n");
  const auto merged = toml::parse(calibrated_vehicle(vehicle, fragment));
  EXPECT_EQ(merged["initom"]["snrc"][1].value<double>(), 2e-5);
  EXPECT_EQ(merged["initom"]["mass"].value<double>(), 1132.77) << "the rest is the vehicle's";
  EXPECT_EQ(merged["executive"]["k"].value<std::int64_t>(), 3);

  const auto error = [&](const std::string& text) {
    write("cal.toml", text);
    try {
      calibrated_vehicle(vehicle, fragment);
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const auto cal = fragment.string();
  EXPECT_THAT(error("[initom]\nsnrd = [1, 2, 3]\n"),
              HasSubstr(cal + ":2: initom.snrd is not a key of " + vehicle.string()));
  EXPECT_THAT(error("[initom]\nsnrc = 1.0\n"),
              HasSubstr(cal + ":2: initom.snrc: expected a array as in"));
  EXPECT_THAT(error("[motors]\nx = 1\n"), HasSubstr(cal + ":1: [motors] is not a table of"));
  EXPECT_THAT(error("snrc = 1\n"), HasSubstr(cal + ":1: 'snrc': expected a table"));
  for (const std::string empty : {"", "# nothing\n", "[initom]\n"})
    EXPECT_THAT(error(empty), HasSubstr(cal + ": sets no key of " + vehicle.string())) << empty;

  // Checked as the scenario loads.
  write("cal.toml", "[initom]\nsnrx = 1\n");
  EXPECT_THAT(error_of(tests::replaced(valid(), "vehicle = \"vehicle.toml\"",
                                       "vehicle = \"vehicle.toml\"\ncalibration = \"cal.toml\"")),
              HasSubstr("initom.snrx is not a key"));
}

TEST(ValidBus, NamesAndUdp) {
  EXPECT_TRUE(valid_bus("udp"));
  EXPECT_TRUE(valid_bus("udp:239.255.0.1:4000"));
  EXPECT_TRUE(valid_bus("vcan0"));
  EXPECT_FALSE(valid_bus(""));
  EXPECT_FALSE(valid_bus("udpx"));
  EXPECT_FALSE(valid_bus("a-name-far-too-long"));
  EXPECT_FALSE(valid_bus("can 0"));
}

}  // namespace
}  // namespace flatfloor::sim
