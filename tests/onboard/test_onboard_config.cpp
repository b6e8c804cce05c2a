// The vehicle config: config/vehicle.toml, the report's INITOM.DAT layout, and every kind of bad
// input named by file, line, key and what was expected.
#include "flatfloor/onboard/vehicle_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "temp_dir.hpp"

namespace flatfloor::onboard {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const std::filesystem::path source_dir = FLATFLOOR_SOURCE_DIR;

using tests::read_text;

class VehicleConfigFiles : public tests::TempDirTest {
 protected:
  VehicleConfigFiles() : TempDirTest("flatfloor-test-onboard-config") {}

  // The shipped TOML with one piece of text replaced (it must exist).
  std::filesystem::path toml_with(const std::string& from, const std::string& to) {
    return write("vehicle.toml",
                 tests::replaced(read_text(source_dir / "config/vehicle.toml"), from, to));
  }

  static std::string error_of(const std::function<void()>& load) {
    try {
      load();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  }

  std::string toml_error(const std::string& from, const std::string& to) {
    const auto file = toml_with(from, to);
    return error_of([&] { load_vehicle_config(file); });
  }
};

// INITOM.DAT for the defaults, one record per line as INITOM's READs take them.
std::string default_initom_dat(int nthrx = 3) {
  std::ostringstream out;
  for (double v : {1132.77, 0.1, 452.95, 13.345, 0.8128, 0.7874, 0.0025, 0.005, 1000.0, 10000.0})
    out << v << "\n";
  out << nthrx << "\n3\n6\n1000.0\n1000.0\n";
  const auto pairs = [&](double a, double b) {
    for (int k = 0; k < 3; ++k) out << a << "\n" << b << "\n";
  };
  pairs(1.0, 0.0);   // SNRC, SNRB
  pairs(1.0, 0.0);   // NAVCAL, NAVOFF
  for (int k = 0; k < 3; ++k) out << "1.0E-5\n0.0\n";  // MTRPCL, MTRPOF
  pairs(1.0, 0.0);   // MTRVCL, MTRVOF
  for (double cal : {40940.0, 20470.0, 20470.0}) out << cal << "\n0.0\n";  // DACCAL, DACCOF
  for (int k = 0; k < 6; ++k) out << "0.0\n";  // POSTN
  for (int k = 1; k <= 4 * nthrx; ++k) out << k << "\n";
  for (int k = 13; k <= 24; ++k) out << k << "\n";
  return out.str();
}

TEST_F(VehicleConfigFiles, ShippedTomlIsTheBuiltInDefaults) {
  EXPECT_EQ(load_vehicle_config(source_dir / "config/vehicle.toml"), VehicleConfig{});
  EXPECT_NO_THROW(validate(VehicleConfig{}, "defaults"));
}

TEST_F(VehicleConfigFiles, TableOneOneFiguresLoadToo) {
  auto text = read_text(source_dir / "config/vehicle.toml");
  for (const auto& [from, to] : {std::pair{"mass = 1132.77 ", "mass = 1360.5 "},
                                 std::pair{"jzz = 452.95 ", "jzz = 100.0 "},
                                 std::pair{"thrust = 13.345 ", "thrust = 13.2 "}})
    text.replace(text.find(from), std::string(from).size(), to);
  const auto c = load_vehicle_config(write("table-1-1.toml", text));
  EXPECT_DOUBLE_EQ(c.mass, 1360.5);
  EXPECT_DOUBLE_EQ(c.jzz, 100.0);
  EXPECT_DOUBLE_EQ(c.thrust, 13.2);
}

TEST(VehicleConfig, AccelerationUsesTheThrustersOfEachAxis) {
  // ACC(1) = 2 * NTHRX * A (the listing's NTHR is undefined, line 6931); ACC(2) = 2 * NTHRY * A.
  VehicleConfig c;
  c.nthrx = 3;
  c.nthry = 2;
  EXPECT_DOUBLE_EQ(acceleration_x(c), 6.0 * 13.345 / 1132.77);
  EXPECT_DOUBLE_EQ(acceleration_y(c), 4.0 * 13.345 / 1132.77);
  // INITOM's note: one pair gives 0.02356 m/s^2 (line 6848).
  c.nthrx = 1;
  EXPECT_NEAR(acceleration_x(c), 0.02356, 5e-6);
  // WZ = 2 * THRUST * LX / JZZ = 0.04788 (line 6849) to its four digits with LX = 32 in; the
  // MKS column's 0.787 m would give 0.04637.
  EXPECT_NEAR(angular_acceleration(c), 0.04788, 2e-5);
}

// flatfloor-calib's fragment: SNRC and SNRB replace the vehicle's, nothing else may come with it.
TEST_F(VehicleConfigFiles, ACalibrationFragmentReplacesTheSensorScalesAndOffsets) {
  VehicleConfig c;
  c.navcal = {0.5, 0.5, 0.5};
  apply_calibration(c, write("fit.toml", "[initom]\nsnrc = [1.01e-5, 0.99e-5, 1e-5]\n"
                                         "snrb = [2e-4, 3e-3, -2e-3]\n"));
  EXPECT_EQ(c.snrc, (std::array<double, 3>{1.01e-5, 0.99e-5, 1e-5}));
  EXPECT_EQ(c.snrb, (std::array<double, 3>{2e-4, 3e-3, -2e-3}));
  EXPECT_EQ(c.navcal, (std::array<double, 3>{0.5, 0.5, 0.5})) << "the rest untouched";
  const auto fragment = [&](const std::string& text) {
    const auto file = write("bad.toml", text);
    return error_of([&] { apply_calibration(c, file); });
  };
  EXPECT_THAT(fragment("[initom]\nsnrc = [1, 1, 1]\nsnrb = [0, 0, 0]\nnavcal = [1, 1, 1]\n"),
              HasSubstr("bad.toml:4"));
  EXPECT_THAT(fragment("[initom]\nsnrc = [1, 1, 1]\n"), HasSubstr("snrb"));
  EXPECT_THAT(fragment("[executive]\nepsl = 1\n"), HasSubstr("bad.toml"));
}

TEST_F(VehicleConfigFiles, MissingKeyIsNamedWithItsTable) {
  EXPECT_THAT(toml_error("jzz = 452.95", ""),
              AllOf(HasSubstr("vehicle.toml:"), HasSubstr("missing key 'jzz' in [initom]")));
}

TEST_F(VehicleConfigFiles, MissingTableIsNamed) {
  EXPECT_THAT(toml_error("[executive]", "[elsewhere]"), HasSubstr("unknown key 'elsewhere'"));
  const auto text = read_text(source_dir / "config/vehicle.toml");
  const auto file = write("vehicle.toml", text.substr(0, text.find("[executive]")));
  EXPECT_THAT(error_of([&] { load_vehicle_config(file); }), HasSubstr("missing table [executive]"));
}

TEST_F(VehicleConfigFiles, UnknownKeyIsNamedWithItsLine) {
  EXPECT_THAT(toml_error("jzz = 452.95", "jzz = 452.95\njyy = 1.0"),
              AllOf(HasSubstr("vehicle.toml:21:"), HasSubstr("unknown key 'initom.jyy'")));
}

TEST_F(VehicleConfigFiles, WrongTypeSaysWhatWasExpected) {
  EXPECT_THAT(toml_error("mass = 1132.77", "mass = \"heavy\""),
              AllOf(HasSubstr("vehicle.toml:18:"), HasSubstr("initom.mass"),
                    HasSubstr("expected a number, got a string")));
  EXPECT_THAT(toml_error("nthrx = 3 ", "nthrx = 3.0 "),
              AllOf(HasSubstr("initom.nthrx"), HasSubstr("expected an integer")));
  EXPECT_THAT(toml_error("rate_source = \"navigation\"", "rate_source = 1"),
              AllOf(HasSubstr("executive.rate_source"),
                    HasSubstr("expected \"navigation\" or \"inertial\", got a integer")));
}

TEST_F(VehicleConfigFiles, NanAndInfinityAreRejected) {
  EXPECT_THAT(toml_error("thrust = 13.345", "thrust = nan"),
              AllOf(HasSubstr("vehicle.toml:21:"), HasSubstr("initom.thrust"),
                    HasSubstr("expected a finite number > 0, got nan")));
  EXPECT_THAT(toml_error("snrb = [0.0, 0.0, 0.0]", "snrb = [0.0, inf, 0.0]"),
              AllOf(HasSubstr("initom.snrb[1]"), HasSubstr("expected a finite number, got inf")));
}

TEST_F(VehicleConfigFiles, OutOfRangeSaysTheRange) {
  EXPECT_THAT(toml_error("major_cycle = 0.1", "major_cycle = 0.0"),
              AllOf(HasSubstr("initom.major_cycle"), HasSubstr("> 0 and <= 60")));
  EXPECT_THAT(toml_error("nthrx = 3 ", "nthrx = 6 "),
              AllOf(HasSubstr("initom.nthrx"), HasSubstr("an integer from 1 to 5")));
  EXPECT_THAT(toml_error("dof = 6 ", "dof = 2 "), HasSubstr("an integer from 3 (x, y, yaw) to 6"));
  EXPECT_THAT(toml_error("frtbly = [13,", "frtbly = [41,"),
              AllOf(HasSubstr("initom.frtbly[0]"), HasSubstr("from 1 to 40, got 41")));
  EXPECT_THAT(toml_error("link_watchdog_cycles = 3", "link_watchdog_cycles = 0"),
              AllOf(HasSubstr("executive.link_watchdog_cycles"), HasSubstr("from 1 to 1000")));
  EXPECT_THAT(toml_error("epsl = 0.0025", "epsl = -0.005"),
              HasSubstr("expected a finite number >= 0"));
}

TEST_F(VehicleConfigFiles, ArrayLengthsFollowDofAndThrustersPerSide) {
  EXPECT_THAT(toml_error("postn = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "postn = [0.0, 0.0, 0.0]"),
              AllOf(HasSubstr("initom.postn"), HasSubstr("expected an array of 6 numbers")));
  EXPECT_THAT(toml_error("nthrx = 3 ", "nthrx = 2 "),
              AllOf(HasSubstr("initom.frtblx"), HasSubstr("expected an array of 8 integers")));
  const auto file = toml_with("dof = 6 ", "dof = 4 ");
  const auto text = read_text(file);
  const auto fixed = write("dof4.toml", text.substr(0, text.find("postn = ")) +
                                            "postn = [0.1, 0.2, 0.3, 0.4]" +
                                            text.substr(text.find("\n", text.find("postn = "))));
  const auto c = load_vehicle_config(fixed);
  EXPECT_EQ(c.dof, 4);
  EXPECT_DOUBLE_EQ(c.postn[3], 0.4);
}

TEST_F(VehicleConfigFiles, AChannelUsedTwiceIsRejected) {
  EXPECT_THAT(toml_error("frtbly = [13,", "frtbly = [12,"),
              AllOf(HasSubstr("initom.frtbly[0]"), HasSubstr("JETBUF channel 12 is already used")));
}

TEST_F(VehicleConfigFiles, RateSourceIsOneOfTwoNames) {
  const auto file = toml_with("rate_source = \"navigation\"", "rate_source = \"inertial\"");
  EXPECT_EQ(load_vehicle_config(file).rate_source, RateSource::inertial);
  EXPECT_THAT(toml_error("rate_source = \"navigation\"", "rate_source = \"gps\""),
              HasSubstr("expected \"navigation\" or \"inertial\", got \"gps\""));
}

TEST_F(VehicleConfigFiles, TheInertialNodeIsABooleanAndInertialRatesNeedIt) {
  const auto file = toml_with("inertial_node = true", "inertial_node = false");
  EXPECT_FALSE(load_vehicle_config(file).inertial_node);
  EXPECT_THAT(toml_error("inertial_node = true", "inertial_node = 1"),
              AllOf(HasSubstr("executive.inertial_node"), HasSubstr("expected true or false, got a")));
  const auto both = write(
      "vehicle.toml",
      tests::replaced(tests::replaced(read_text(source_dir / "config/vehicle.toml"),
                                      "inertial_node = true", "inertial_node = false"),
                      "rate_source = \"navigation\"", "rate_source = \"inertial\""));
  EXPECT_THAT(error_of([&] { load_vehicle_config(both); }),
              HasSubstr("executive.rate_source is \"inertial\" but executive.inertial_node is false"));
}

TEST_F(VehicleConfigFiles, UnreadableAndMalformedFilesAreNamed) {
  EXPECT_THAT(error_of([&] { load_vehicle_config(dir_ / "absent.toml"); }),
              AllOf(HasSubstr("absent.toml"), HasSubstr("cannot open")));
  const auto file = write("broken.toml", "[initom]\nmass = = 3\n");
  EXPECT_THAT(error_of([&] { load_vehicle_config(file); }), HasSubstr("broken.toml:2:"));
}

TEST(VehicleConfig, ValidateNamesTheSourceAndTheKey) {
  VehicleConfig c;
  c.lx = std::nan("");
  try {
    validate(c, "built in");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("built in"), HasSubstr("initom.lx"),
                                HasSubstr("expected a finite number > 0, got nan")));
  }
  c = VehicleConfig{};
  c.frtbly[3] = 2;
  EXPECT_THROW(validate(c, "built in"), ConfigError);
}

TEST_F(VehicleConfigFiles, InitomDatInTheReportsLayoutGivesTheDefaults) {
  EXPECT_EQ(load_initom_dat(write("INITOM.DAT", default_initom_dat())), VehicleConfig{});
}

TEST_F(VehicleConfigFiles, InitomDatTableLengthFollowsNthrx) {
  const auto c = load_initom_dat(write("INITOM.DAT", default_initom_dat(1)));
  EXPECT_EQ(c.nthrx, 1);
  EXPECT_EQ(c.frtblx[3], 4);
  EXPECT_EQ(c.frtbly[0], 13);
}

TEST_F(VehicleConfigFiles, InitomDatRecordsMayCarryCommentsAndDExponents) {
  auto text = default_initom_dat();
  text.replace(0, text.find('\n'), "  0.113277D+04   MASS, KG");
  EXPECT_DOUBLE_EQ(load_initom_dat(write("INITOM.DAT", text)).mass, 1132.77);
}

TEST_F(VehicleConfigFiles, InitomDatErrorsNameTheLine) {
  auto text = default_initom_dat();
  const auto third = text.find('\n', text.find('\n') + 1) + 1;
  text.replace(third, text.find('\n', third) - third, "heavy");
  EXPECT_THAT(error_of([&] { load_initom_dat(write("INITOM.DAT", text)); }),
              AllOf(HasSubstr("INITOM.DAT:3:"), HasSubstr("initom.jzz"),
                    HasSubstr("expected a number first on the line")));
  const auto full = default_initom_dat();
  const auto truncated = full.substr(0, full.rfind('\n', full.size() - 2) + 1);
  EXPECT_THAT(error_of([&] { load_initom_dat(write("SHORT.DAT", truncated)); }),
              AllOf(HasSubstr("SHORT.DAT: ends after"), HasSubstr("initom.frtbly[11]")));
  EXPECT_THAT(error_of([&] { load_initom_dat(write("LONG.DAT", full + "25\n")); }),
              HasSubstr("unexpected record"));
}

}  // namespace
}  // namespace flatfloor::onboard
