// Issue 7's path end to end: `flatfloor ace` flies the shipped plan through the executive on the
// plant (ACE firings over the link, the down counters, the noisy sensors), and `flatfloor-calib`
// fits the ACE log and the executive's own log. The plant's true sensor values (config/plant.toml)
// must lie within 3 of the reported sigmas, and every run must have been usable.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <map>

#include "flatfloor/log/log.hpp"

#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

class AceRun : public tests::TempDirTest {
 protected:
  AceRun() : TempDirTest("flatfloor-ace-run") {}
};

// `flatfloor ace` flies the shipped plan on the base scenario into `out`; its exit status.
int fly_shipped_plan(const std::filesystem::path& out, const std::filesystem::path& output) {
  return testing::run_program({testing::launcher, "ace", FLATFLOOR_SOURCE_DIR "/config/ace/plan.toml",
                               "--scenario", FLATFLOOR_SOURCE_DIR "/config/ace/base.toml", "--out",
                               out.string(), "--no-plots"},
                              output);
}

// Fits `log` and checks that config/plant.toml's sensors and ch. 4.4 effects lie within 3 of the
// reported sigmas, every run of the plan used.
void expect_plant_found(const std::filesystem::path& log, const std::filesystem::path& vehicle,
                        const std::filesystem::path& dir) {
  const auto result = dir / (log.stem().string() + ".json");
  const auto output = dir / (log.stem().string() + ".txt");
  ASSERT_EQ(testing::run_program({FLATFLOOR_BINARY_DIR "/bin/flatfloor-calib", log.string(),
                                  "--vehicle", vehicle.string(), "-o", result.string()},
                                 output),
            0)
      << std::ifstream(output).rdbuf();
  const auto fit = nlohmann::json::parse(std::ifstream(result));
  const std::map<std::string, double> truth = {
      {"gyro_scale", 1e-5},      {"gyro_offset", 2e-4},          {"accel_x_scale", 1e-5},
      {"accel_y_scale", 1e-5},   {"friction_rotation", 5e-4},    {"friction_translation", 0.005},
      {"drop_factor", 0.8}};
  int checked = 0;
  for (const auto& p : fit["parameters"]) {
    const auto it = truth.find(p["name"].get<std::string>());
    if (it == truth.end()) continue;
    ++checked;
    ASSERT_TRUE(p["fitted"].get<bool>()) << log << ": " << it->first;
    EXPECT_NEAR(p["value"].get<double>(), it->second, 3.0 * p["sigma"].get<double>())
        << log << ": " << it->first;
  }
  EXPECT_EQ(checked, static_cast<int>(truth.size()));
  int used = 0;
  for (const auto& r : fit["runs"]) used += r.value("used", false);
  EXPECT_EQ(used, 8) << log << ": every run of the plan is usable\n" << std::ifstream(output).rdbuf();
}

// The ACE log (the plant's streams, the schedule's markers) and the executive's own log (the
// vehicle's record, its commands marking the runs) both find the plant's sensors.
TEST_F(AceRun, ThePlanFliesThroughTheExecutiveAndTheFitFindsThePlantsSensors) {
  const auto out = dir_ / "ace";
  ASSERT_EQ(fly_shipped_plan(out, dir_ / "ace.txt"), 0) << std::ifstream(dir_ / "ace.txt").rdbuf();
  expect_plant_found(out / "ace.fflog", out / "vehicle.toml", dir_);
  expect_plant_found(out / "onboard.fflog", out / "vehicle.toml", dir_);
}

// The executive's gyro rate estimate against the plant's true rate, over the samples both logs
// took at the same instant: the mean error (the uncalibrated offset shows here).
double gyro_bias(const std::filesystem::path& run, double snrc, double snrb) {
  std::map<std::int64_t, double> truth;
  for (const auto& s : log::read_stream((run / "plant.fflog").string(), "plant.inertial"))
    truth[s.t_ns] = s.values[3];  // gyro, accel_x, accel_y raw, then gyro_true
  double sum = 0.0;
  int n = 0;
  for (const auto& s : log::read_stream((run / "onboard.fflog").string(), "onboard.inertial")) {
    const auto it = truth.find(s.t_ns);
    if (it == truth.end()) continue;
    sum += s.values[0] * snrc + snrb - it->second;
    ++n;
  }
  EXPECT_GT(n, 1000);
  return sum / n;
}

// The first element of `key = [a, b, c]` in the fragment.
double first_number(const std::string& text, const std::string& key) {
  const auto at = text.find("\n" + key + " = [");
  EXPECT_NE(at, std::string::npos) << key;
  return at == std::string::npos ? 0.0 : std::stod(text.substr(text.find('[', at) + 1));
}

// Closing the loop (issue 7): the hold with inertial rates, before and after the fit's fragment.
TEST_F(AceRun, TheFittedSensorsImproveTheRateEstimatesAndTheHold) {
  const auto out = dir_ / "ace";
  ASSERT_EQ(fly_shipped_plan(out, dir_ / "ace.txt"), 0);
  const auto fragment = dir_ / "fragment.toml";
  ASSERT_EQ(testing::run_program({FLATFLOOR_BINARY_DIR "/bin/flatfloor-calib", (out / "ace.fflog").string(),
                                  "--vehicle", (out / "vehicle.toml").string(), "-o",
                                  (dir_ / "fit.json").string(), "--fragment", fragment.string()},
                                 dir_ / "calib.txt"),
            0);
  const auto before = testing::run_flatfloor("hold-inertial", dir_ / "before");
  const auto after = testing::run_flatfloor("hold-inertial", dir_ / "after", {"--sensors", fragment.string()});
  ASSERT_EQ(before.status, 0);
  ASSERT_EQ(after.status, 0);
  const double error_before = before.summary["final_error"]["position_m"].get<double>();
  const double error_after = after.summary["final_error"]["position_m"].get<double>();
  EXPECT_LT(error_after, error_before / 5.0) << before.summary["final_error"] << " -> "
                                             << after.summary["final_error"];
  // The nominal calibration: 1e-5 rad/s per count and no offset; the fragment's own numbers.
  const auto text = tests::read_text(fragment);
  const double bias_before = gyro_bias(before.out, 1e-5, 0.0);
  const double bias_after = gyro_bias(after.out, first_number(text, "snrc"), first_number(text, "snrb"));
  EXPECT_NEAR(bias_before, -2e-4, 2e-5) << "the plant's gyro offset, unseen";
  EXPECT_LT(std::abs(bias_after), std::abs(bias_before) / 20.0);
}

}  // namespace
}  // namespace flatfloor::sim
