// config/plant.toml: the shipped file is the built-in defaults, and every kind of bad input is
// named by file, line, key and what was expected.
#include "flatfloor/plant/settings.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "temp_dir.hpp"

namespace flatfloor::plant {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const std::filesystem::path shipped = std::filesystem::path(FLATFLOOR_SOURCE_DIR) / "config/plant.toml";

class PlantSettingsFiles : public tests::TempDirTest {
 protected:
  PlantSettingsFiles() : TempDirTest("flatfloor-test-plant-settings") {}

  std::filesystem::path toml_with(const std::string& from, const std::string& to) {
    return write("plant.toml", tests::replaced(tests::read_text(shipped), from, to));
  }

  std::string error(const std::string& from, const std::string& to) {
    const auto file = toml_with(from, to);
    try {
      load_settings(file);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  }

  // The 1-based line of the shipped file that holds `text`.
  static int line_of(const std::string& text) {
    const auto all = tests::read_text(shipped);
    const auto at = all.find(text);
    return 1 + static_cast<int>(std::count(all.begin(), all.begin() + static_cast<long>(at), '\n'));
  }
};

TEST_F(PlantSettingsFiles, ShippedFileIsTheBuiltInDefaults) {
  EXPECT_TRUE(load_settings(shipped) == default_settings());
  EXPECT_NO_THROW(validate(default_settings(), "defaults"));
}

TEST_F(PlantSettingsFiles, DefaultsAreTheExecutivesVehicleWithTheChapter44EffectsOn) {
  const auto s = default_settings();
  EXPECT_EQ(s.body.mass, 1132.77);
  EXPECT_EQ(s.body.jzz, 452.95);
  EXPECT_EQ(s.body.thrust, 13.345);
  EXPECT_EQ(s.body.thrusters, tom_b().thrusters);
  ASSERT_TRUE(s.body.propellant);
  EXPECT_EQ(s.body.propellant->gas, 136.4);
  EXPECT_GT(s.body.translational_friction, 0.0);
  EXPECT_GT(s.body.rotational_friction, 0.0);
  EXPECT_LT(s.body.thrust_drop_factor, 1.0);
  EXPECT_NE(s.body.cg_offset, Eigen::Vector2d::Zero());
  EXPECT_EQ(s.body.tilt_areas.size(), 1u);
  ASSERT_TRUE(s.body.floor);
  EXPECT_EQ(s.body.floor->size, Eigen::Vector2d(26.2128, 13.4112));
  EXPECT_GT(s.sensors.gyro.noise, 0.0);
  EXPECT_GT(s.sensors.accel_x.vibration, 0.0);
  EXPECT_GT(s.sensors.nav_noise[0], 0.0);
}

TEST_F(PlantSettingsFiles, EachEffectTurnsOff) {
  auto text = tests::read_text(shipped);
  for (const auto& [from, to] :
       {std::pair{"enabled = true ", "enabled = false "},
        std::pair{"translational_friction = 0.005 ", "translational_friction = 0.0 "},
        std::pair{"rotational_friction = 0.0005 ", "rotational_friction = 0.0 "},
        std::pair{"thrust_drop_factor = 0.8 ", "thrust_drop_factor = 1.0 "},
        std::pair{"cg_offset = [0.0, 0.02]", "cg_offset = [0.0, 0.0]"},
        std::pair{"  { x = [6.0, 13.1064], y = [-6.7056, 6.7056], tilt = [0.0, 0.0055] },\n", ""}})
    text = tests::replaced(text, from, to);
  const auto s = load_settings(write("plant.toml", text));
  EXPECT_FALSE(s.body.propellant);
  EXPECT_EQ(s.body.translational_friction, 0.0);
  EXPECT_EQ(s.body.rotational_friction, 0.0);
  EXPECT_EQ(s.body.thrust_drop_factor, 1.0);
  EXPECT_EQ(s.body.cg_offset, Eigen::Vector2d::Zero());
  EXPECT_TRUE(s.body.tilt_areas.empty());
}

TEST_F(PlantSettingsFiles, AnOutOfRangeValueNamesFileLineKeyAndExpectation) {
  const int line = line_of("thrust_drop_factor = 0.8");
  EXPECT_THAT(error("thrust_drop_factor = 0.8 ", "thrust_drop_factor = 1.5 "),
              AllOf(HasSubstr("plant.toml:" + std::to_string(line)),
                    HasSubstr("effects.thrust_drop_factor"), HasSubstr("a fraction from 0 to 1"),
                    HasSubstr("1.5")));
  EXPECT_THAT(error("bits = 12", "bits = 17"),
              AllOf(HasSubstr("resolvers.bits"), HasSubstr("an integer from 1 to 16")));
  EXPECT_THAT(error("counters = 0x10", "counters = 200"),
              AllOf(HasSubstr("nodes.counters"), HasSubstr("node ID")));
  EXPECT_THAT(error("seed = 1 ", "seed = -1 "), HasSubstr("sensors.seed"));
  EXPECT_THAT(error("scale = 1e-5            # rad/s", "scale = 0.0            # rad/s"),
              AllOf(HasSubstr("gyro.scale"), HasSubstr("other than 0")));
}

// The nodes count in whole nanoseconds: a tick the clock cannot hold is refused at the config
// check, naming the file and key, not later by a process that names neither.
TEST_F(PlantSettingsFiles, ACounterTickOfNoWholeNanosecondsIsRefusedNamingFileAndKey) {
  const int line = line_of("counter_tick = 1e-4");
  for (const char* tick : {"1e-12", "1.5e-9", "0.2"}) {
    EXPECT_THAT(error("counter_tick = 1e-4", std::string("counter_tick = ") + tick),
                AllOf(HasSubstr("plant.toml:" + std::to_string(line)), HasSubstr("vehicle.counter_tick"),
                      HasSubstr("a whole number of ns")))
        << tick;
  }
  EXPECT_EQ(error("counter_tick = 1e-4", "counter_tick = 2e-9"), "(no error)");
}

TEST_F(PlantSettingsFiles, WrongTypesUnknownAndMissingKeysAreNamed) {
  EXPECT_THAT(error("enabled = true ", "enabled = 1 "),
              AllOf(HasSubstr("propellant.enabled"), HasSubstr("expected true or false")));
  EXPECT_THAT(error("jzz = 452.95 ", "jzz = \"heavy\" "), HasSubstr("vehicle.jzz"));
  EXPECT_THAT(error("[effects]\n", "[effects]\nstiction = 1.0\n"), HasSubstr("stiction"));
  EXPECT_THAT(error("yaw = 0.0 ", "# yaw = 0.0 "), HasSubstr("yaw"));
  EXPECT_THAT(error("size = [26.2128, 13.4112]", "size = [26.2128]"), HasSubstr("floor.size"));
}

TEST_F(PlantSettingsFiles, ABadTiltAreaIsNamed) {
  const int line = line_of("{ x = [6.0");
  EXPECT_THAT(error("x = [6.0, 13.1064]", "x = [13.1064, 6.0]"),
              AllOf(HasSubstr("plant.toml:" + std::to_string(line)),
                    HasSubstr("floor.tilt_areas[0].x"), HasSubstr("low < high")));
  EXPECT_THAT(error("tilt = [0.0, 0.0055]", "tilt = [0.0, 5.0]"),
              AllOf(HasSubstr("floor.tilt_areas[0].tilt[1]"), HasSubstr("+/-1")));
  EXPECT_THAT(error("tilt = [0.0, 0.0055] }", "tilt = [0.0, 0.0055], slope = 1 }"),
              HasSubstr("slope"));
  EXPECT_THAT(error("tilt_areas = [", "tilt_areas = 3\nunused = ["), HasSubstr("floor.tilt_areas"));
}

TEST_F(PlantSettingsFiles, ChecksAcrossFieldsNameTheFile) {
  // TOM-B must start inside the floor; the gas is part of the mass.
  EXPECT_THAT(error("position = [0.0, 0.0]", "position = [12.9, 0.0]"),
              AllOf(HasSubstr("plant.toml"), HasSubstr("+x edge")));
  EXPECT_THAT(error("gas = 136.4 ", "gas = 2000.0 "),
              AllOf(HasSubstr("plant.toml"), HasSubstr("less than the mass")));
  EXPECT_THAT(error("dacs = 0x11", "dacs = 0x10"), HasSubstr("node ID 16 is given to two nodes"));
}

TEST_F(PlantSettingsFiles, AMissingFileIsNamed) {
  try {
    load_settings(dir_ / "absent.toml");
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("absent.toml"));
  }
}

}  // namespace
}  // namespace flatfloor::plant
