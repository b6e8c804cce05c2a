// Issue 7's path end to end: `flatfloor ace` flies the shipped plan through the executive on the
// plant (ACE firings over the link, the down counters, the noisy sensors), and `flatfloor-calib`
// fits the ACE log. The plant's true sensor values (config/plant.toml) must lie within 3 of the
// reported sigmas, and every run must have been usable.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "run_flatfloor.hpp"
#include "temp_dir.hpp"

namespace flatfloor::sim {
namespace {

class AceRun : public tests::TempDirTest {
 protected:
  AceRun() : TempDirTest("flatfloor-ace-run") {}
};

TEST_F(AceRun, ThePlanFliesThroughTheExecutiveAndTheFitFindsThePlantsSensors) {
  const auto out = dir_ / "ace";
  ASSERT_EQ(testing::run_program({testing::launcher, "ace", FLATFLOOR_SOURCE_DIR "/config/ace/plan.toml",
                                  "--scenario", FLATFLOOR_SOURCE_DIR "/config/ace/base.toml",
                                  "--out", out.string(), "--no-plots"},
                                 dir_ / "ace.txt"),
            0)
      << std::ifstream(dir_ / "ace.txt").rdbuf();
  const auto result = dir_ / "calibration.json";
  ASSERT_EQ(testing::run_program({FLATFLOOR_BINARY_DIR "/bin/flatfloor-calib", (out / "ace.fflog").string(),
                                  "--vehicle", (out / "vehicle.toml").string(), "-o", result.string()},
                                 dir_ / "calib.txt"),
            0)
      << std::ifstream(dir_ / "calib.txt").rdbuf();
  const auto fit = nlohmann::json::parse(std::ifstream(result));
  // config/plant.toml's sensors and ch. 4.4 effects.
  const std::map<std::string, double> truth = {
      {"gyro_scale", 1e-5},      {"gyro_offset", 2e-4},          {"accel_x_scale", 1e-5},
      {"accel_y_scale", 1e-5},   {"friction_rotation", 5e-4},    {"friction_translation", 0.005},
      {"drop_factor", 0.8}};
  int checked = 0;
  for (const auto& p : fit["parameters"]) {
    const auto it = truth.find(p["name"].get<std::string>());
    if (it == truth.end()) continue;
    ++checked;
    ASSERT_TRUE(p["fitted"].get<bool>()) << it->first;
    EXPECT_NEAR(p["value"].get<double>(), it->second, 3.0 * p["sigma"].get<double>()) << it->first;
  }
  EXPECT_EQ(checked, static_cast<int>(truth.size()));
  int used = 0;
  for (const auto& r : fit["runs"]) used += r.value("used", false);
  EXPECT_EQ(used, 8) << "every run of the plan is usable";
}

}  // namespace
}  // namespace flatfloor::sim
