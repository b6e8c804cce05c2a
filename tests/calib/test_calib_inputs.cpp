// The calibration's inputs: the CSV layout, the run checks (each error naming the run and the
// sample), the ACE plan files and what they fire.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "flatfloor/calib/ace_plan.hpp"
#include "flatfloor/calib/fit.hpp"
#include "flatfloor/calib/readers.hpp"
#include "flatfloor/calib/segments.hpp"
#include "flatfloor/config/error.hpp"
#include "temp_dir.hpp"

namespace flatfloor::calib {
namespace {

using ::testing::HasSubstr;

constexpr const char* header =
    "run,t,gyro,accel_x,accel_y,nav_x,nav_y,nav_heading,fire_x,fire_y,fire_turn\n";

// A rotation run in the CSV layout: 100 Hz inertial rows, a fix every 10th row, 2 s at rest, a
// 1 s firing of two thrusters turning the base at 0.02 rad/s^2 less 0.01 of friction, a coast,
// and rest. Raw gyro counts are the rate over 1e-5 rad/s per count.
std::string rotation_csv(const std::string& name, double duration = 8.0) {
  std::ostringstream out;
  const double alpha = 0.02, mu = 0.01, on = 2.0, off = 3.0;
  double heading = 0.1, rate = 0.0;
  const double dt = 0.01;
  for (int k = 0; k * dt < duration; ++k) {
    const double t = k * dt;
    const bool firing = t >= on && t < off;
    const double a = firing ? alpha - mu : (rate > 0.0 ? -mu : 0.0);
    const double next = std::max(0.0, rate + a * dt);
    heading += 0.5 * (rate + next) * dt;
    rate = next;
    out << name << ',' << t << ',' << rate / 1e-5 << ",0,0,";
    if (k % 10 == 0) {
      out << "1.0,2.0," << heading;
    } else {
      out << ",,";
    }
    out << ",0,0," << (firing ? 2 : 0) << '\n';
  }
  return out.str();
}

std::vector<Run> parse(const std::string& text) {
  std::istringstream in(text);
  return read_csv(in, "runs.csv");
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::vector<Finding> findings_of(const Run& run) {
  std::vector<Finding> findings;
  check_run(run, {}, findings);
  return findings;
}

std::string all(const std::vector<Finding>& findings, Severity severity) {
  std::string out;
  for (const auto& f : findings)
    if (f.severity == severity) out += f.message + "\n";
  return out;
}

TEST(CalibCsv, ReadsRunsSamplesFixesAndTheDrive) {
  const auto runs = parse(std::string(header) + rotation_csv("a") + rotation_csv("b"));
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].name, "a");
  EXPECT_EQ(runs[0].where, "line");
  EXPECT_EQ(runs[0].inertial.size(), 800u);
  EXPECT_EQ(runs[0].navigation.size(), 80u);
  ASSERT_EQ(runs[0].drive.size(), 2u);  // on at 2 s, off at 3 s
  EXPECT_NEAR(runs[0].drive[0].t, 2.0, 1e-9);
  EXPECT_EQ(runs[0].drive[0].turn, 2.0);
  EXPECT_EQ(runs[0].drive[1].turn, 0.0);
  EXPECT_EQ(runs[0].inertial[0].where, 2u);  // the line after the header
  EXPECT_EQ(runs[1].inertial[0].where, 802u);
  EXPECT_EQ(classify(runs[0]), RunKind::rotation);
}

TEST(CalibCsv, ColumnsMayComeInAnyOrderAndExtraOnesAreIgnored) {
  const auto runs = parse(
      "truth,fire_turn,fire_y,fire_x,nav_heading,nav_y,nav_x,accel_y,accel_x,gyro,t,run\n"
      "9,0,0,1,0.5,2,1,30,20,10,0.0,r\n");
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].inertial[0].raw[0], 10.0);
  EXPECT_EQ(runs[0].inertial[0].raw[2], 30.0);
  EXPECT_EQ(runs[0].navigation[0].heading, 0.5);
  EXPECT_EQ(runs[0].drive[0].x, 1.0);
}

TEST(CalibCsv, AMissingColumnIsNamed) {
  EXPECT_THAT(error_of("run,t,gyro,accel_x,nav_x,nav_y,nav_heading,fire_x,fire_y,fire_turn\n"),
              HasSubstr("runs.csv:1: missing column 'accel_y'"));
}

TEST(CalibCsv, ABadNumberNamesTheLineAndColumn) {
  EXPECT_THAT(error_of(std::string(header) + "r,0.0,1,2,3,,,,0,0,0\nr,0.01,1,x2,3,,,,0,0,0\n"),
              HasSubstr("runs.csv:3: accel_x is 'x2'; expected a number"));
}

TEST(CalibCsv, APartialTripleIsAnError) {
  EXPECT_THAT(error_of(std::string(header) + "r,0.0,1,,3,,,,0,0,0\n"),
              HasSubstr("runs.csv:2: accel_x is empty"));
}

TEST(CalibCsv, ARunsRowsMustBeTogether) {
  EXPECT_THAT(error_of(std::string(header) + "a,0,1,2,3,,,,0,0,0\nb,0,1,2,3,,,,0,0,0\n"
                                             "a,1,1,2,3,,,,0,0,0\n"),
              HasSubstr("runs.csv:4: run 'a' continues here after other runs (it began at "
                        "line 2)"));
}

TEST(CalibCsv, AWrongFieldCountIsAnError) {
  EXPECT_THAT(error_of(std::string(header) + "a,0,1,2,3\n"),
              HasSubstr("runs.csv:2: 5 fields; the header has 11"));
}

TEST(CalibChecks, AGoodRunIsUsableWithItsSegments) {
  const auto runs = parse(std::string(header) + rotation_csv("a"));
  std::vector<Finding> findings;
  const auto checked = check_run(runs[0], {}, findings);
  EXPECT_TRUE(checked.usable) << all(findings, Severity::warning);
  EXPECT_TRUE(findings.empty()) << all(findings, Severity::warning);
  ASSERT_EQ(checked.segments.size(), 4u);
  EXPECT_EQ(checked.segments[0].kind, SegmentKind::still);
  EXPECT_EQ(checked.segments[1].kind, SegmentKind::firing);
  EXPECT_NEAR(checked.segments[1].begin, 2.0, 1e-9);
  EXPECT_NEAR(checked.segments[1].end, 3.0, 1e-9);
  EXPECT_EQ(checked.segments[2].kind, SegmentKind::coasting);
  // 0.01 rad/s at the firing's end, decelerating at 0.01: at rest 1 s later, which the end of
  // the first quiet 1 s window of fixes confirms.
  EXPECT_NEAR(checked.segments[2].end, 5.0, 0.15);
  EXPECT_EQ(checked.segments[3].kind, SegmentKind::still);
}

TEST(CalibChecks, NaNNamesTheRunAndLine) {
  auto text = rotation_csv("a");
  text = tests::replaced(text, "a,0.5,0,0,0,", "a,0.5,0,nan,0,");
  const auto findings = findings_of(parse(std::string(header) + text)[0]);
  EXPECT_THAT(all(findings, Severity::error),
              HasSubstr("run 'a' (runs.csv), line 52 (t = 0.5000 s): inertial accel_x is nan"));
}

TEST(CalibChecks, RepeatedAndOutOfOrderTimestampsNameTheSample) {
  auto runs = parse(std::string(header) + rotation_csv("a"));
  auto repeated = runs[0];
  repeated.inertial[10].t = repeated.inertial[9].t;
  EXPECT_THAT(all(findings_of(repeated), Severity::error),
              HasSubstr("line 12 (t = 0.0900 s): inertial timestamp repeats the previous "
                        "sample's"));
  auto backwards = runs[0];
  backwards.navigation[5].t = 0.3;
  EXPECT_THAT(all(findings_of(backwards), Severity::error),
              HasSubstr("navigation timestamps out of order: 0.300000 s after 0.400000 s"));
}

TEST(CalibChecks, AMissingChannelIsAnError) {
  auto run = parse(std::string(header) + rotation_csv("a"))[0];
  run.navigation.clear();
  EXPECT_THAT(all(findings_of(run), Severity::error),
              HasSubstr("run 'a' (runs.csv): no navigation fixes; expected nav x, y and heading"));
}

TEST(CalibChecks, AMixedDriveIsAnError) {
  auto run = parse(std::string(header) + rotation_csv("a"))[0];
  run.drive[0].x = 6.0;
  EXPECT_THAT(all(findings_of(run), Severity::error),
              HasSubstr("fires x 6, y 0, turn 2 at once; an ACE run is a pure rotation"));
}

TEST(CalibChecks, ARunThatNeverFiresIsAnError) {
  auto run = parse(std::string(header) + rotation_csv("a"))[0];
  run.drive.clear();
  EXPECT_THAT(all(findings_of(run), Severity::error),
              HasSubstr("run 'a' (runs.csv): no thruster fires"));
}

TEST(CalibChecks, ARunTooShortBeforeTheFiringIsLeftOut) {
  auto run = parse(std::string(header) + rotation_csv("a"))[0];
  run.inertial.erase(run.inertial.begin(), run.inertial.begin() + 180);  // 0.2 s before the firing
  std::vector<Finding> findings;
  const auto checked = check_run(run, {}, findings);
  EXPECT_FALSE(checked.usable);
  EXPECT_THAT(all(findings, Severity::warning),
              HasSubstr("run 'a' (runs.csv): too short: 0.200 s of still before the firing at "
                        "t = 2.0000 s (inertial sample 182); expected at least 0.500 s; the run is "
                        "left out"));
}

TEST(CalibChecks, ARunThatEndsMovingIsLeftOut) {
  const auto run = parse(std::string(header) + rotation_csv("a", 3.5))[0];
  std::vector<Finding> findings;
  EXPECT_FALSE(check_run(run, {}, findings).usable);
  EXPECT_THAT(all(findings, Severity::warning),
              HasSubstr("the base is still moving before the run's last sample at t = 3.4900 s "
                        "(line 351)"));
}

TEST(CalibChecks, TheFitThrowsWithEveryError) {
  auto runs = parse(std::string(header) + rotation_csv("a") + rotation_csv("b"));
  runs[0].inertial[3].raw[0] = std::numeric_limits<double>::quiet_NaN();
  runs[1].inertial[4].t = runs[1].inertial[3].t;
  try {
    fit(runs);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("2 errors in the input"));
    EXPECT_THAT(e.what(), HasSubstr("run 'a' (runs.csv), line 5"));
    EXPECT_THAT(e.what(), HasSubstr("run 'b' (runs.csv), line 806"));
  }
}

TEST(CalibChecks, NoRunsIsAnError) {
  EXPECT_THROW(fit({}), InputError);
}

class CalibPlan : public tests::TempDirTest {
 protected:
  CalibPlan() : TempDirTest("calib") {}
  std::filesystem::path write(const std::string& text) {
    const auto file = dir_ / "plan.toml";
    std::ofstream(file) << text;
    return file;
  }
  std::string error_of(const std::string& text) {
    try {
      load_ace_plan(write(text));
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  }
};

TEST_F(CalibPlan, LoadsRunsWithDefaultsAndOverrides) {
  const auto plan = load_ace_plan(write(R"(
[defaults]
still_before = 3.0
thrusters = 2

[[run]]
type = "rotation"
direction = "cw"
firing_time = 0.8
heading = 1.5

[[run]]
type = "translation_y"
direction = "forward"
firing_time = 2.0
heading = 0.0
thrusters = 3
still_after = 4.0
)"));
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_EQ(plan.runs[0].type, RunKind::rotation);
  EXPECT_EQ(plan.runs[0].direction, -1);
  EXPECT_EQ(plan.runs[0].firing_time, 0.8);
  EXPECT_EQ(plan.runs[0].heading, 1.5);
  EXPECT_EQ(plan.runs[0].still_before, 3.0);
  EXPECT_EQ(plan.runs[0].thrusters, 2);
  EXPECT_EQ(plan.runs[1].type, RunKind::translation_y);
  EXPECT_EQ(plan.runs[1].direction, 1);
  EXPECT_EQ(plan.runs[1].thrusters, 3);
  EXPECT_EQ(plan.runs[1].still_after, 4.0);
  EXPECT_EQ(plan.runs[1].still_before, 3.0);
}

// A [[run]] of `type` and `direction`, firing `firing` (TOML text), then `more` lines.
std::string run_table(const std::string& type, const std::string& direction,
                      const std::string& firing, const std::string& more = "heading = 0.0\n") {
  return "[[run]]\ntype = \"" + type + "\"\ndirection = \"" + direction +
         "\"\nfiring_time = " + firing + "\n" + more;
}

TEST_F(CalibPlan, ErrorsNameTheLine) {
  EXPECT_THAT(error_of(run_table("spin", "cw", "1.0")),
              HasSubstr("plan.toml:2: run[0].type is \"spin\"; expected \"rotation\""));
  EXPECT_THAT(error_of(run_table("rotation", "forward", "1.0")),
              HasSubstr("plan.toml:3: run[0].direction is \"forward\"; a rotation goes \"ccw\" "
                        "or \"cw\""));
  EXPECT_THAT(error_of(run_table("rotation", "cw", "0.0")),
              HasSubstr("plan.toml:4: run[0].firing_time is 0; expected seconds in (0, 60]"));
  EXPECT_THAT(error_of(run_table("rotation", "cw", "1.0", "")),
              HasSubstr("missing key 'heading' in [run[0]]"));
  EXPECT_THAT(error_of(run_table("rotation", "cw", "1.0", "heading = 0.0\nspeed = 2\n")),
              HasSubstr("plan.toml:6: unknown key 'run[0].speed'"));
  EXPECT_THAT(error_of("[defaults]\nthrusters = 9\n[[run]]\ntype = \"rotation\"\n"),
              HasSubstr("plan.toml:2: defaults.thrusters is 9; expected 1..5 per side"));
  EXPECT_THAT(error_of("title = \"x\"\n"), HasSubstr("unknown key 'title'"));
}

TEST(CalibAce, ChannelsComeFromTheFiringTables) {
  const onboard::VehicleConfig vehicle;  // X 1-12, Y 13-24 in groups of three
  AceRun run;
  run.thrusters = 2;
  run.type = RunKind::rotation;
  run.direction = 1;  // side 1 forward with side 2 reverse
  EXPECT_EQ(ace_channels(run, vehicle), (std::vector<int>{1, 2, 10, 11}));
  run.direction = -1;  // side 1 reverse with side 2 forward
  EXPECT_EQ(ace_channels(run, vehicle), (std::vector<int>{7, 8, 4, 5}));
  run.type = RunKind::translation_x;
  run.direction = 1;
  EXPECT_EQ(ace_channels(run, vehicle), (std::vector<int>{1, 2, 4, 5}));
  run.type = RunKind::translation_y;
  run.direction = -1;
  EXPECT_EQ(ace_channels(run, vehicle), (std::vector<int>{19, 20, 22, 23}));
  run.thrusters = 4;
  EXPECT_THROW(ace_channels(run, vehicle), std::invalid_argument);
}

TEST(CalibAce, LoadsAreWholeCyclesThenTheRest) {
  const onboard::VehicleConfig vehicle;  // 1000 counts a 0.1 s cycle
  AceRun run;
  run.type = RunKind::translation_x;
  run.firing_time = 0.25;
  run.thrusters = 1;
  const auto loads = ace_counter_loads(run, vehicle);
  ASSERT_EQ(loads.size(), 3u);
  EXPECT_EQ(loads[0][0], 1000);
  EXPECT_EQ(loads[1][3], 1000);
  EXPECT_EQ(loads[2][0], 500);
  EXPECT_EQ(loads[2][1], 0);
}

TEST(CalibAce, TheLayoutMapsChannelsToThrusters) {
  onboard::VehicleConfig vehicle;
  const auto layout = LogLayout::from_vehicle(vehicle);
  EXPECT_EQ(layout.channels[0].x, 1.0);      // X side 1 forward: counter-clockwise
  EXPECT_EQ(layout.channels[0].turn, 1.0);
  EXPECT_EQ(layout.channels[3].turn, -1.0);  // X side 2 forward
  EXPECT_EQ(layout.channels[6].x, -1.0);     // X side 1 reverse
  EXPECT_EQ(layout.channels[12].y, 1.0);     // Y side 1 forward
  EXPECT_NEAR(layout.channels[12].turn, vehicle.ly / vehicle.lx, 1e-15);
  EXPECT_EQ(layout.channels[30].tick, 0.0);  // in neither table
  EXPECT_NEAR(layout.channels[0].tick, 1e-4, 1e-15);
}

}  // namespace
}  // namespace flatfloor::calib
