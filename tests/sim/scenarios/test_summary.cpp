// The run summary from logs written here with log::Writer, against figures worked by hand: the
// error is the true state against the command TOM-B executes (the one it took last, from its own
// log), the settling time is the start of the last in-band stretch, and each criterion passes
// or fails on the documented figure.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "flatfloor/log/log.hpp"
#include "log_files.hpp"
#include "flatfloor/sim/summary.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

using ::testing::HasSubstr;
constexpr double degree = std::numbers::pi / 180.0;

std::int64_t ns(double t) { return std::llround(t * 1e9); }

struct StateRow {
  double t, x, y, yaw, pitch = 0.0;
};
struct CounterRow {
  double t, loaded, on;
};

// The hand-worked run. Commands: (x 0.05 m, yaw 0.1 rad) from t = 0, (x 0.10 m) from t = 6,
// arriving 0.5 s later. States every 0.5 s; the comments give |position error|, |yaw error|.
const std::vector<StateRow> states = {
    {0.0, 0.0, 0.0, 0.0},        // 0.05,     0.1
    {0.5, 0.02, 0.0, 0.05},      // 0.03,     0.05
    {1.0, 0.04, 0.0, 0.09},      // 0.01,     0.01
    {1.5, 0.047, 0.003, 0.095},  // 0.004243, 0.005  in band
    {2.0, 0.05, 0.006, 0.1},     // 0.006,    0      out again
    {2.5, 0.05, 0.0, 0.1},       // 0,        0      settled from here
    {3.0, 0.05, 0.0, 0.1},
    {3.5, 0.05, 0.0, 0.1},
    {4.0, 0.05, 0.0, 0.108},     // 0,        0.008 (0.458 deg): the worst yaw after settling
    {4.5, 0.05, 0.0, 0.1},
    {5.0, 0.05, 0.0, 0.1},
    {5.5, 0.05, 0.0, 0.1},
    {6.0, 0.05, 0.0, 0.1},       // the second command is sent, not yet executed: still 0
    {6.5, 0.096, 0.0, 0.1},      // 0.004: the worst position after settling
    {7.0, 0.10, 0.0, 0.1},
    {7.5, 0.10, 0.0, 0.1},
    {8.0, 0.10, 0.0, 0.1},
    {8.5, 0.10, 0.0, 0.1},
    {9.0, 0.10, 0.0, 0.1},
    {9.5, 0.10, 0.0, 0.1},
    {10.0, 0.10, 0.002, 0.1},    // 0.002: the final error
};
// Sums of squares over the 21 samples, from the comments above.
constexpr double sum_position_sq = 0.0025 + 0.0009 + 0.0001 + 0.000018 + 0.000036 + 0.000016 +
                                   0.000004;
constexpr double sum_yaw_sq = 0.01 + 0.0025 + 0.0001 + 0.000025 + 0.000064;

const std::vector<CounterRow> counters = {
    {0.0, 4, 4}, {0.5, 2, 2}, {1.0, 1, 1}, {1.5, 0, 0}, {6.5, 3, 3}, {7.0, 0, 0}};

class Summaries : public tests::TempDirTest {
 protected:
  Summaries() : TempDirTest("flatfloor-summary") {}

  void SetUp() override {
    TempDirTest::SetUp();
    run_.outcome = Outcome::complete;
    run_.plant_log = dir_ / "plant.fflog";
    run_.mainframe_log = dir_ / "mainframe.fflog";
    run_.onboard_log = dir_ / "onboard.fflog";
    run_.plant_summary = dir_ / "plant.json";
    run_.wall_seconds = 2.0;
    scenario_.name = "synthetic";
    scenario_.duration = 10.0;
    scenario_.link.delay = 0.5;
  }

  void write_plant(const std::vector<StateRow>& rows, const std::vector<CounterRow>& fired) {
    log::Writer w(run_.plant_log.string(), "test");
    const auto state = w.declare({"plant.state", {{"x", "m"}, {"y", "m"}, {"yaw", "rad"},
                                                  {"vx", "m/s"}, {"pitch", "rad"}}});
    const auto count = w.declare({"plant.counters", {{"loaded", "count"}, {"on", "count"}}});
    for (const auto& r : rows)
      w.write(state, ns(r.t), std::vector<double>{r.x, r.y, r.yaw, 0.0, r.pitch});
    for (const auto& c : fired) w.write(count, ns(c.t), std::vector<double>{c.loaded, c.on});
  }

  // Commands (t, x, yaw) and telemetry flags (t, flag); every command pitched `pitch`. TOM-B's
  // log takes each at `taken_at_` if given, else as a link would bring it: `delay` after it was
  // sent, unless sent during an outage.
  void write_mainframe(const std::vector<std::array<double, 3>>& commands,
                       const std::vector<std::array<double, 2>>& flags = {}, double pitch = 0.0) {
    {
      log::Writer w(run_.onboard_log.string(), "test");
      const auto taken = w.declare({"onboard.command", {{"mode", ""}, {"yaw", ""}, {"x", ""},
                                                        {"y", ""}, {"z", ""}, {"pitch", ""},
                                                        {"roll", ""}}});
      for (std::size_t i = 0; i < commands.size(); ++i) {
        const auto& [t, x, yaw] = commands[i];
        const auto& cuts = scenario_.link.outages;
        if (std::any_of(cuts.begin(), cuts.end(),
                        [t = t](const Outage& o) { return t >= o.start && t < o.end; }))
          continue;
        const double at = taken_at_.empty() ? t + scenario_.link.delay : taken_at_[i];
        w.write(taken, ns(at), std::vector<double>{1, yaw, x, 0, 0, pitch, 0});
      }
    }
    log::Writer w(run_.mainframe_log.string(), "test");
    const auto command = w.declare({"mainframe.command", {{"yaw", "rad"}, {"x", "m"}, {"y", "m"},
                                                          {"z", "m"}, {"pitch", "rad"},
                                                          {"roll", "rad"}, {"mode", ""}}});
    const auto telemetry = w.declare({"mainframe.telemetry", {{"x", "m"}, {"flag", ""}}});
    for (const auto& [t, x, yaw] : commands)
      w.write(command, ns(t), std::vector<double>{yaw, x, 0, 0, pitch, 0, 1});
    for (const auto& [t, flag] : flags)
      w.write(telemetry, ns(t), std::vector<double>{0.0, flag});
  }

  void write_plant_summary(const std::string& json) { std::ofstream(run_.plant_summary) << json; }

  void write_hand_worked_run() {
    write_plant(states, counters);
    write_mainframe({{0.0, 0.05, 0.1}, {6.0, 0.10, 0.1}});
    write_plant_summary(R"({"propellant_used": 0.0125, "collision": null})");
  }

  const Criterion& criterion(const Summary& s, const std::string& name) {
    for (const auto& c : s.criteria)
      if (c.name == name) return c;
    ADD_FAILURE() << "no criterion " << name;
    static const Criterion none;
    return none;
  }

  Scenario scenario_;
  RunRecord run_;
  std::vector<double> taken_at_;
};

TEST_F(Summaries, HandWorkedFigures) {
  write_hand_worked_run();
  scenario_.pass.settle_position = 0.005;
  scenario_.pass.settle_yaw = 0.5 * degree;
  const auto s = summarize(scenario_, run_);
  EXPECT_TRUE(s.notes.empty()) << s.notes.front();
  EXPECT_EQ(s.state_samples, 21u);
  EXPECT_EQ(s.command_samples, 2u);
  EXPECT_EQ(s.simulated_seconds, 10.0);
  ASSERT_TRUE(s.settling_time.has_value());
  EXPECT_DOUBLE_EQ(*s.settling_time, 2.5);
  EXPECT_NEAR(s.worst_after_settling->position, 0.004, 1e-12);
  EXPECT_NEAR(s.worst_after_settling->yaw, 0.008, 1e-12);
  EXPECT_NEAR(s.final_error->position, 0.002, 1e-12);
  EXPECT_NEAR(s.final_error->yaw, 0.0, 1e-12);
  ASSERT_TRUE(s.tracking.has_value());
  EXPECT_EQ(s.tracking->samples, 21u);
  EXPECT_NEAR(s.tracking->rms_position, std::sqrt(sum_position_sq / 21), 1e-6);
  EXPECT_NEAR(s.tracking->max_position, 0.05, 1e-12);
  EXPECT_NEAR(s.tracking->rms_yaw, std::sqrt(sum_yaw_sq / 21), 1e-6);
  EXPECT_NEAR(s.tracking->max_yaw, 0.1, 1e-12);
  EXPECT_EQ(s.firings, 10u);
  EXPECT_EQ(s.propellant_used, 0.0125);
  EXPECT_FALSE(s.collision.has_value());
  EXPECT_FALSE(s.largest_jump.has_value()) << "no outage";
  EXPECT_FALSE(s.thrusters_off_after_fault.has_value()) << "no fault";
}

TEST_F(Summaries, RealTimeLogsAreTakenFromTheRunsStart) {
  // In real time the logs carry CLOCK_MONOTONIC: the same run, 5000 s into the machine's uptime.
  auto rows = states;
  for (auto& r : rows) r.t += 5000.0;
  write_plant(rows, counters);
  write_mainframe({{5000.0, 0.05, 0.1}, {5006.0, 0.10, 0.1}});
  run_.time_origin_ns = ns(5000.0);
  scenario_.pass.settle_position = 0.005;
  const auto s = summarize(scenario_, run_);
  EXPECT_NEAR(s.simulated_seconds, 10.0, 1e-9);
  EXPECT_NEAR(*s.settling_time, 2.5, 1e-9);
}

// The command counts from when TOM-B took it (its log), not from when the mainframe sent it plus
// the link's delay: the uplink's bit time and the executive's next cycle come on top.
TEST_F(Summaries, ACommandCountsFromWhenTomBTookIt) {
  taken_at_ = {0.0, 6.0};
  write_hand_worked_run();
  scenario_.pass.settle_position = 0.005;
  // Taken at 6.0, where the base is still 5 cm short, although sent + delay is 6.5.
  auto s = summarize(scenario_, run_);
  EXPECT_DOUBLE_EQ(*s.settling_time, 6.5);
}

TEST_F(Summaries, CriteriaPassAndFail) {
  write_hand_worked_run();
  auto& pass = scenario_.pass;
  pass.settle_position = 0.005;
  pass.settle_yaw = 0.5 * degree;
  pass.settle_within = 3.0;
  pass.hold_for = 7.5;  // settled from 2.5 to 10
  pass.max_rms_position = 0.014;
  pass.max_position_error = 0.05;
  pass.max_rms_yaw = 1.5 * degree;  // 0.02458 rad = 1.408 deg
  pass.max_yaw_error = 6.0 * degree;  // 0.1 rad = 5.73 deg
  auto s = summarize(scenario_, run_);
  for (const auto& c : s.criteria) EXPECT_TRUE(c.passed) << c.name << ": " << c.measured;
  EXPECT_EQ(s.criteria.size(), 9u);
  EXPECT_TRUE(s.passed());
  EXPECT_EQ(criterion(s, "settle_within").measured, "2.50 s");
  EXPECT_EQ(criterion(s, "hold_for").measured, "7.50 s");
  EXPECT_EQ(criterion(s, "expect").measured, "complete");

  pass.settle_within = 2.4;
  pass.hold_for = 7.6;
  pass.max_rms_position = 0.013;   // 0.013046
  pass.max_yaw_error = 5.7 * degree;
  pass.settle_yaw = 0.45 * degree;  // 0.458 deg after 2.5 s: settles only at 4.5
  s = summarize(scenario_, run_);
  EXPECT_FALSE(s.passed());
  EXPECT_DOUBLE_EQ(*s.settling_time, 4.5);
  EXPECT_FALSE(criterion(s, "settle_within").passed);
  EXPECT_FALSE(criterion(s, "hold_for").passed);
  EXPECT_FALSE(criterion(s, "max_rms_position").passed);
  EXPECT_FALSE(criterion(s, "max_yaw_error_deg").passed);
  EXPECT_TRUE(criterion(s, "max_position_error").passed);
  EXPECT_TRUE(criterion(s, "settle_position").passed);
}

// Table 2-5's axis: the pitch drive against the commanded pitch, RMS and worst, with criteria.
TEST_F(Summaries, PitchTrackingIsTheDrivesAngleAgainstTheCommand) {
  std::vector<StateRow> rows;
  for (int k = 0; k <= 4; ++k) rows.push_back({1.0 * k, 0.0, 0.0, 0.0, 0.01 * k});  // 0..0.04 rad
  write_plant(rows, counters);
  write_mainframe({{0.0, 0.0, 0.0}}, {}, 0.02);
  auto& pass = scenario_.pass;
  pass.max_rms_pitch = 1.0 * degree;    // RMS of 0.02, 0.01, 0, 0.01, 0.02 = 0.01414 rad = 0.81 deg
  pass.max_pitch_error = 1.1 * degree;  // worst 0.02 rad = 1.146 deg
  const auto s = summarize(scenario_, run_);
  ASSERT_TRUE(s.tracking);
  EXPECT_NEAR(s.tracking->rms_pitch, std::sqrt(0.001 / 5.0), 1e-12);
  EXPECT_NEAR(s.tracking->max_pitch, 0.02, 1e-12);
  EXPECT_TRUE(criterion(s, "max_rms_pitch_deg").passed);
  EXPECT_FALSE(criterion(s, "max_pitch_error_deg").passed);
}

TEST_F(Summaries, NeverSettledWhenTheLastSampleIsOutOfTheBand) {
  auto rows = states;
  rows.back().y = 0.01;
  write_plant(rows, counters);
  write_mainframe({{0.0, 0.05, 0.1}, {6.0, 0.10, 0.1}});
  scenario_.pass.settle_position = 0.005;
  scenario_.pass.hold_for = 1.0;
  const auto s = summarize(scenario_, run_);
  EXPECT_FALSE(s.settling_time.has_value());
  EXPECT_FALSE(s.worst_after_settling.has_value());
  EXPECT_FALSE(criterion(s, "settle_position").passed);
  EXPECT_EQ(criterion(s, "settle_position").measured, "n/a");
  EXPECT_EQ(criterion(s, "hold_for").measured, "never settled");
  EXPECT_THAT(s.notes, ::testing::Contains(HasSubstr("plant.json: not written")));
}

TEST_F(Summaries, TrackingFromALaterTime) {
  write_hand_worked_run();
  scenario_.pass.track_from = 2.0;  // samples 2.0 .. 10.0: 17 of them
  const auto s = summarize(scenario_, run_);
  EXPECT_EQ(s.tracking->samples, 17u);
  EXPECT_NEAR(s.tracking->max_position, 0.006, 1e-12);
  EXPECT_NEAR(s.tracking->rms_position, std::sqrt((0.000036 + 0.000016 + 0.000004) / 17), 1e-9);
}

TEST_F(Summaries, TheOutageHoldsBackCommandsAndMeasuresTheJump) {
  write_plant(states, counters);
  // Sent at 5.5, inside the cut: lost, so TOM-B never took it. The one sent at 6.0 arrives at 6.5
  // as before.
  scenario_.link.outages = {{5.0, 6.0}};
  write_mainframe({{0.0, 0.05, 0.1}, {5.5, 0.2, 0.1}, {6.0, 0.10, 0.1}});
  scenario_.pass.settle_position = 0.005;
  scenario_.pass.no_jump = 0.04;
  const auto s = summarize(scenario_, run_);
  EXPECT_DOUBLE_EQ(*s.settling_time, 2.5);
  // From (0.05, 0) at 5.0 to (0.10, 0.002) at 10.
  EXPECT_NEAR(*s.largest_jump, std::hypot(0.05, 0.002), 1e-12);
  EXPECT_FALSE(criterion(s, "no_jump").passed);
}

TEST_F(Summaries, AbortTelemetryAndThrustersOff) {
  write_plant(states, {{4.9, 2, 2}, {5.0, 1, 2}, {5.05, 0, 1}, {5.1, 0, 0}, {5.2, 0, 0}});
  // -99 telemetry logged at 5.6, one telemetry interval (0.1 s) after it arrived: sent 0.5 s
  // before that, at 5.0.
  write_mainframe({{0.0, 0.05, 0.1}}, {{5.4, 0}, {5.5, 0}, {5.6, -1}, {5.7, -1}});
  scenario_.plant.faults = {{"dac-dies@5", "dac-dies", 5.0}};
  scenario_.pass.expect = Expect::abort;
  scenario_.pass.thrusters_off_within = 0.1;
  run_.outcome = Outcome::abort;
  auto s = summarize(scenario_, run_);
  EXPECT_DOUBLE_EQ(*s.abort_telemetry_time, 5.6);
  // The last sample with a thruster on is 5.05; from the next one, 5.1, every thruster is off.
  EXPECT_NEAR(*s.thrusters_off_at, 5.1, 1e-9);
  EXPECT_NEAR(*s.thrusters_off_after_fault, 0.1, 1e-9);
  EXPECT_NEAR(*s.thrusters_off_after_abort, 0.1, 1e-9);
  EXPECT_EQ(s.firings, 3u);
  EXPECT_TRUE(s.passed());
  EXPECT_EQ(criterion(s, "abort_telemetry").measured, "at 5.60 s");

  scenario_.pass.thrusters_off_within = 0.04;
  run_.outcome = Outcome::complete;  // the vehicle never aborted
  s = summarize(scenario_, run_);
  EXPECT_FALSE(criterion(s, "thrusters_off_within").passed);
  EXPECT_FALSE(criterion(s, "expect").passed);
  EXPECT_EQ(criterion(s, "expect").expected, "abort");
}

TEST_F(Summaries, StillFiringWhenTheLogEndsIsNeverOff) {
  write_plant(states, {{4.9, 2, 2}, {5.0, 1, 2}, {5.1, 1, 1}});
  write_mainframe({{0.0, 0.05, 0.1}}, {{5.0, 0}, {5.1, -1}});
  scenario_.plant.faults = {{"dac-dies@5", "dac-dies", 5.0}};
  scenario_.pass.thrusters_off_within = 0.1;
  const auto s = summarize(scenario_, run_);
  EXPECT_FALSE(s.thrusters_off_at.has_value());
  EXPECT_FALSE(s.thrusters_off_after_abort.has_value());
  EXPECT_EQ(criterion(s, "thrusters_off_within").measured, "still firing when the log ends");
  EXPECT_FALSE(criterion(s, "thrusters_off_within").passed);
}

TEST_F(Summaries, CollisionFromThePlantsSummary) {
  write_hand_worked_run();
  write_plant_summary(
      R"({"propellant_used": 1.5, "collision": {"t": 12.25, "x": 12.32, "y": -0.1}})");
  scenario_.pass.expect = Expect::collision;
  run_.outcome = Outcome::collision;
  const auto s = summarize(scenario_, run_);
  ASSERT_TRUE(s.collision.has_value());
  EXPECT_EQ(s.collision->t, 12.25);
  EXPECT_EQ(s.collision->x, 12.32);
  EXPECT_TRUE(s.passed());
  EXPECT_EQ(criterion(s, "collision").measured, "at 12.25 s, x 12.320 m, y -0.100 m");
}

TEST_F(Summaries, MissingAndDamagedLogsBecomeNotes) {
  scenario_.pass.settle_position = 0.005;
  run_.outcome = Outcome::failed;
  run_.failure = "plant exited with status 2: bad config";
  auto s = summarize(scenario_, run_);
  EXPECT_FALSE(s.passed());
  EXPECT_EQ(s.state_samples, 0u);
  EXPECT_THAT(s.notes, ::testing::Contains(HasSubstr("plant.fflog")));
  EXPECT_EQ(criterion(s, "expect").measured,
            "failed (plant exited with status 2: bad config)");

  // A torn last record: the samples before it count, and the tear is a note.
  write_hand_worked_run();
  const std::string torn("\x10\0\0\0torn", 8);
  std::ofstream(run_.plant_log, std::ios::app | std::ios::binary) << torn;
  run_.outcome = Outcome::complete;
  s = summarize(scenario_, run_);
  EXPECT_EQ(s.state_samples, 21u);
  EXPECT_DOUBLE_EQ(*s.settling_time, 2.5);
  EXPECT_THAT(s.notes, ::testing::Contains(HasSubstr("plant.fflog")));

  // A log without the stream, or without a column the summary needs.
  {
    std::filesystem::remove(run_.plant_log);
    log::Writer w(run_.plant_log.string(), "test");
    const auto id = w.declare({"plant.state", {{"x", "m"}, {"y", "m"}}});
    w.write(id, 0, std::vector<double>{0.0, 0.0});
  }
  s = summarize(scenario_, run_);
  EXPECT_THAT(s.notes, ::testing::Contains(HasSubstr("stream plant.state has no column 'yaw'")));
  EXPECT_THAT(s.notes, ::testing::Contains(HasSubstr("no stream plant.counters")));
}

// A queued writer that dropped samples says so in its stream log.dropped (docs/log.md): the
// summary's figures miss them, and a note says how many, once however many streams are read.
TEST_F(Summaries, DroppedSamplesBecomeANote) {
  write_hand_worked_run();
  namespace bytes = log::testing;
  bytes::Bytes declaration = {0};
  bytes::put_text(declaration, "log.dropped");
  bytes::put16(declaration, 2);
  for (const char* text : {"samples", "count", "record_bytes", "B"}) bytes::put_text(declaration, text);
  bytes::Bytes sample;
  bytes::put64(sample, ns(3.0));
  bytes::put16(sample, 2);
  bytes::put64(sample, std::bit_cast<std::uint64_t>(123.0));
  bytes::put64(sample, std::bit_cast<std::uint64_t>(5658.0));
  auto file = bytes::read_bytes(run_.plant_log);
  for (const auto& record : {bytes::record(1, 2, declaration), bytes::record(2, 2, sample)})
    file.insert(file.end(), record.begin(), record.end());
  bytes::write_bytes(run_.plant_log, file);

  const auto s = summarize(scenario_, run_);
  EXPECT_EQ(s.state_samples, 21u);
  const std::string note = run_.plant_log.string() +
                           ": 123 samples dropped, the disk not keeping up (stream log.dropped): "
                           "the figures miss them";
  EXPECT_EQ(std::count(s.notes.begin(), s.notes.end(), note), 1) << ::testing::PrintToString(s.notes);
}

TEST_F(Summaries, JsonCarriesEveryFigure) {
  write_hand_worked_run();
  scenario_.pass.settle_position = 0.005;
  scenario_.pass.hold_for = 7.5;
  const auto j = nlohmann::json::parse(summary_json(summarize(scenario_, run_)));
  EXPECT_EQ(j["scenario"], "synthetic");
  EXPECT_EQ(j["passed"], true);
  EXPECT_EQ(j["outcome"], "complete");
  EXPECT_DOUBLE_EQ(j["settling_time_s"].get<double>(), 2.5);
  EXPECT_NEAR(j["final_error"]["position_m"].get<double>(), 0.002, 1e-12);
  EXPECT_NEAR(j["worst_after_settling"]["yaw_deg"].get<double>(), 0.008 / degree, 1e-9);
  EXPECT_NEAR(j["tracking"]["max_position_m"].get<double>(), 0.05, 1e-12);
  EXPECT_EQ(j["firings"], 10);
  EXPECT_EQ(j["propellant_used_kg"], 0.0125);
  EXPECT_TRUE(j["collision"].is_null());
  EXPECT_DOUBLE_EQ(j["simulated_s"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(j["wall_s"].get<double>(), 2.0);
  ASSERT_EQ(j["criteria"].size(), 3u);
  EXPECT_EQ(j["criteria"][2]["name"], "hold_for");
  EXPECT_EQ(j["criteria"][2]["passed"], true);

  const auto table = format_summary(summarize(scenario_, run_));
  EXPECT_THAT(table, HasSubstr("scenario synthetic: PASS"));
  EXPECT_THAT(table, HasSubstr("settling time                2.50 s"));
  EXPECT_THAT(table, HasSubstr("propellant used              0.0125 kg"));
}

}  // namespace
}  // namespace flatfloor::sim
