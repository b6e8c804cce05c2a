#include "flatfloor/mainframe/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>

#include "temp_dir.hpp"

namespace mf = flatfloor::mainframe;
using ::testing::AllOf;
using ::testing::HasSubstr;

namespace {

const std::filesystem::path source_dir = FLATFLOOR_SOURCE_DIR;

using flatfloor::tests::read_text;
using flatfloor::tests::replaced;

class ConfigFiles : public flatfloor::tests::TempDirTest {
 protected:
  ConfigFiles() : TempDirTest("flatfloor-test-config") {}

  // The shipped TOML with one line's text replaced (the line must exist).
  std::filesystem::path toml_with(const std::string& from, const std::string& to) {
    return write("mainframe.toml",
                 replaced(read_text(source_dir / "config/mainframe.toml"), from, to));
  }

  // The report's .DAT folder with one file replaced.
  std::filesystem::path dat_with(const std::string& name, const std::string& text) {
    for (const char* f : {"INITCON.DAT", "MDLPRM.DAT", "SVXINT.DAT"})
      std::filesystem::copy_file(source_dir / "config/report" / f, dir_ / f,
                                 std::filesystem::copy_options::overwrite_existing);
    write(name, text);
    return dir_;
  }

  std::string error_of(const std::function<void()>& load) {
    try {
      load();
    } catch (const mf::ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected a ConfigError";
    return {};
  }
};

void expect_report_defaults(const mf::MainframeConfig& c) {
  const mf::MainframeConfig defaults;
  EXPECT_EQ(c.initial.position, defaults.initial.position);
  EXPECT_EQ(c.initial.velocity, defaults.initial.velocity);
  EXPECT_EQ(c.initial.euler, defaults.initial.euler);
  EXPECT_EQ(c.model.acceleration, Eigen::Vector3d(0.075, 0.075, 0.075));
  EXPECT_EQ(c.model.body_rate, Eigen::Vector3d::Constant(0.52359878));
  EXPECT_EQ(c.model.inertia, Eigen::Vector3d(7048.37, 3713.95, 3713.95));
  EXPECT_EQ(c.model.mass, 3282.75);
  EXPECT_EQ(c.model.major_cycle, 0.1);
  EXPECT_EQ(c.model.mode, 1);
  EXPECT_EQ(c.model.minor_steps, 10);
  EXPECT_EQ(c.model.altitude, 200.0);
  EXPECT_EQ(c.svx.c, 0.5588);
  EXPECT_EQ(c.svx.l, 0.762);
  EXPECT_EQ(c.svx.a, 11.668);
  EXPECT_EQ(c.svx.h, 2.4384);
  EXPECT_EQ(c.svx.inertia, Eigen::Vector3d(7048.37, 3713.95, 3713.95));
  EXPECT_EQ(c.orbit.gm, 398.86e3);
  EXPECT_EQ(c.orbit.earth_radius, 6370.0);
}

}  // namespace

TEST(OrbitRate, AngfreFormulaAtTheReportsAltitude) {
  // ANGFRE (listing lines 187-189): W = sqrt(398.86 / (6.370 + 0.200)^3) * 0.001.
  const double expected = std::sqrt(398.86 / std::pow(6.370 + 0.200, 3)) * 0.001;
  EXPECT_NEAR(mf::orbit_rate_from_altitude(200.0, mf::OrbitConstants{}), expected, 1e-15);
  // With R = 6378 km, the formula gives the rate that fits Tables 2-3 and 2-9.
  EXPECT_NEAR(mf::orbit_rate_from_altitude(200.0, {398.86e3, 6378.0}), 0.001183776, 5e-10);
}

// ANGFRE's constants are REAL*4 literals (docs/omm-svx.md): the report integrator takes the rate
// the 1984 code computed, bit for bit, the exact one the double formula's.
TEST(OrbitRate, TheReportIntegratorTakesTheListingsSinglePrecisionConstants) {
  mf::MainframeConfig c;
  c.integrator = mf::Integrator::report;
  EXPECT_EQ(mf::orbit_rate(c), 0.0011859386175920282);
  EXPECT_EQ(mf::orbit_rate_as_listed(200.0, c.orbit), 0.0011859386175920282);
  c.integrator = mf::Integrator::exact;
  EXPECT_EQ(mf::orbit_rate(c), mf::orbit_rate_from_altitude(200.0, c.orbit));
  EXPECT_NE(mf::orbit_rate(c), 0.0011859386175920282);
}

TEST(OrbitRate, OverrideReplacesTheComputedRate) {
  mf::MainframeConfig c;
  EXPECT_DOUBLE_EQ(mf::orbit_rate(c), mf::orbit_rate_from_altitude(200.0, c.orbit));
  c.orbit_rate = 1.0;
  EXPECT_EQ(mf::orbit_rate(c), 1.0);
}

TEST_F(ConfigFiles, ShippedTomlIsTheReportDefaults) {
  const auto c = mf::load_config(source_dir / "config/mainframe.toml");
  expect_report_defaults(c);
  EXPECT_EQ(c.integrator, mf::Integrator::exact);
  EXPECT_FALSE(c.orbit_rate.has_value());
  EXPECT_TRUE(c.report_emulation.single_precision_minor_step);
  EXPECT_TRUE(c.report_emulation.innit_zeroes_first_acceleration);
}

TEST_F(ConfigFiles, ReportDatFilesAreTheDefaults) {
  expect_report_defaults(mf::load_dat_dir(source_dir / "config/report"));
}

TEST_F(ConfigFiles, BuiltInDefaultsPassValidation) {
  EXPECT_NO_THROW(mf::validate(mf::MainframeConfig{}, "defaults"));
}

TEST_F(ConfigFiles, TomlOptionalKeysAndChoices) {
  auto file = toml_with("# orbit_rate = 0.001183776", "orbit_rate = 0.001183776");
  EXPECT_EQ(mf::load_config(file).orbit_rate, 0.001183776);
  file = toml_with("integrator = \"exact\"", "integrator = \"report\"");
  EXPECT_EQ(mf::load_config(file).integrator, mf::Integrator::report);
  file = toml_with("mode = 1 ", "mode = 0 ");
  EXPECT_EQ(mf::load_config(file).model.mode, 0);
}

TEST_F(ConfigFiles, TomlMissingKeyNamesTheTableAndKey) {
  const auto file = toml_with("mass = 3282.75", "");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              AllOf(HasSubstr(file.string()), HasSubstr("missing key 'mass' in [mdlprm]")));
}

TEST_F(ConfigFiles, TomlMissingTable) {
  auto text = read_text(source_dir / "config/mainframe.toml");
  text = text.substr(0, text.find("[orbit]"));
  text += "[report_emulation]\nsingle_precision_minor_step = true\n"
          "innit_zeroes_first_acceleration = true\n";
  const auto file = write("mainframe.toml", text);
  EXPECT_THAT(error_of([&] { mf::load_config(file); }), HasSubstr("missing table [orbit]"));
}

TEST_F(ConfigFiles, TomlUnknownKeyNamesItsLine) {
  const auto file = toml_with("mass = 3282.75", "mass = 3282.75\nmas = 1.0");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              HasSubstr(file.string() + ":24: unknown key 'mdlprm.mas'"));
  const auto top = toml_with("integrator = \"exact\"", "integrator = \"exact\"\nspeed = 3");
  EXPECT_THAT(error_of([&] { mf::load_config(top); }), HasSubstr("unknown key 'speed'"));
}

TEST_F(ConfigFiles, TomlWrongTypes) {
  auto file = toml_with("mass = 3282.75", "mass = \"heavy\"");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              AllOf(HasSubstr(":23: mdlprm.mass: expected a number, got a string")));
  file = toml_with("minor_steps = 10", "minor_steps = 10.5");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              HasSubstr("mdlprm.minor_steps: expected an integer"));
  file = toml_with("position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0]");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              HasSubstr("initcon.position: expected an array of 3 numbers"));
  file = toml_with("integrator = \"exact\"", "integrator = \"rk4\"");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              HasSubstr("integrator: expected \"report\" or \"exact\", got \"rk4\""));
  file = toml_with("single_precision_minor_step = true", "single_precision_minor_step = 1");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }),
              HasSubstr("report_emulation.single_precision_minor_step: expected true or false"));
}

TEST_F(ConfigFiles, TomlNanInfAndOutOfRangeValues) {
  struct Case {
    std::string from, to, message;
  };
  const Case cases[] = {
      {"mass = 3282.75", "mass = nan", "mdlprm.mass: expected a number > 0 and <= 1e9, got nan"},
      {"mass = 3282.75", "mass = -1.0", "mdlprm.mass: expected a number > 0 and <= 1e9, got -1"},
      {"velocity = [0.0, 0.0, 0.0]", "velocity = [0.0, inf, 0.0]",
       "initcon.velocity[1]: expected a velocity in m/s within +/-1e4, got inf"},
      {"minor_steps = 10", "minor_steps = 0",
       "mdlprm.minor_steps: expected an integer from 1 to 10000, got 0"},
      {"altitude = 200.0", "altitude = 100.0", "mdlprm.altitude: expected an altitude in km"},
      {"altitude = 200.0", "altitude = 3000.0", "mdlprm.altitude: expected an altitude in km"},
      {"major_cycle = 0.1", "major_cycle = 0.0", "mdlprm.major_cycle: expected a period"},
      {"gm = 398860.0", "gm = 0.0", "orbit.gm: expected a GM in km^3/s^2, > 0"},
      {"gm = 398860.0", "gm = 1e300", "orbit.gm: expected a GM in km^3/s^2, > 0 and <= 1e9"},
      {"acceleration = [0.075, 0.075, 0.075]", "acceleration = [1e300, 0.075, 0.075]",
       "mdlprm.acceleration[0]: expected an acceleration in m/s^2 from 0 to 100"},
      {"position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0, 2e6]",
       "initcon.position[2]: expected a position in m within +/-1e6"},
      {"# orbit_rate = 0.001183776", "orbit_rate = 11.0", "orbit_rate: expected a rate in rad/s >= 0 and <= 10"},
      {"mode = 1 ", "mode = 100000000000000000 ", "mdlprm.mode: expected an integer from -32768"},
      {"# orbit_rate = 0.001183776", "orbit_rate = -0.1", "orbit_rate: expected a rate"},
  };
  for (const auto& c : cases) {
    const auto file = toml_with(c.from, c.to);
    EXPECT_THAT(error_of([&] { mf::load_config(file); }),
                AllOf(HasSubstr(file.string() + ":"), HasSubstr(c.message)))
        << c.to;
  }
}

TEST_F(ConfigFiles, TomlSyntaxErrorNamesTheLine) {
  const auto file = toml_with("mass = 3282.75", "mass = = 3");
  EXPECT_THAT(error_of([&] { mf::load_config(file); }), HasSubstr(file.string() + ":23:"));
}

TEST_F(ConfigFiles, UnreadableFileOrFolder) {
  EXPECT_THAT(error_of([&] { mf::load_config(dir_ / "absent.toml"); }),
              HasSubstr("absent.toml: cannot open the file for reading"));
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir_ / "absent"); }),
              HasSubstr("absent: not a directory"));
  std::filesystem::remove(dat_with("MDLPRM.DAT", "") / "MDLPRM.DAT");
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir_); }),
              HasSubstr("MDLPRM.DAT: cannot open the file for reading"));
}

TEST_F(ConfigFiles, DatRecordsTakeTheLeadingNumberAndIgnoreTheRest) {
  const auto dir = dat_with("SVXINT.DAT",
                            "  0.5588\tCC\n0.762 LL\n1.1668D1 AA (FORTRAN exponent)\n2.4384\n"
                            "7048.37\n3713.95\n3713.95\n\n");
  const auto c = mf::load_dat_dir(dir);
  EXPECT_EQ(c.svx.a, 11.668);
  EXPECT_EQ(c.svx.c, 0.5588);
}

TEST_F(ConfigFiles, DatTextWhereANumberBelongsNamesTheLine) {
  const auto dir = dat_with(
      "MDLPRM.DAT",
      replaced(read_text(source_dir / "config/report/MDLPRM.DAT"), "3282.75", "heavy"));
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir); }),
              AllOf(HasSubstr("MDLPRM.DAT:10: mdlprm.mass: expected a number first on the line")));
}

TEST_F(ConfigFiles, DatOutOfRangeNamesTheLine) {
  const auto dir = dat_with(
      "MDLPRM.DAT", replaced(read_text(source_dir / "config/report/MDLPRM.DAT"),
                             "\n10\tNo. of steps", "\n0\tNo. of steps"));
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir); }),
              HasSubstr("MDLPRM.DAT:13: mdlprm.minor_steps: expected an integer from 1 to 10000"));
}

TEST_F(ConfigFiles, DatTooFewOrTooManyRecords) {
  auto dir = dat_with("INITCON.DAT", "0\n0\n0\n0\n0\n0\n0\n0\n");
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir); }),
              HasSubstr("INITCON.DAT: ends after 8 values; expected 9 (initcon.euler is next)"));
  dir = dat_with("INITCON.DAT", "0\n0\n0\n0\n0\n0\n0\n0\n0\n5\n");
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir); }),
              HasSubstr("INITCON.DAT:10: unexpected record; INITCON.DAT holds 9 values"));
}

TEST_F(ConfigFiles, ValidateNamesTheSource) {
  mf::MainframeConfig c;
  c.model.mass = -2.0;
  EXPECT_THAT(error_of([&] { mf::validate(c, "command line"); }),
              HasSubstr("command line: mdlprm.mass: expected a number > 0 and <= 1e9"));
  c = {};
  c.orbit_rate = std::nan("");
  EXPECT_THAT(error_of([&] { mf::validate(c, "command line"); }),
              HasSubstr("command line: orbit_rate: expected a rate in rad/s >= 0 and <= 10, got nan"));
}

TEST_F(ConfigFiles, IntegratorNames) {
  EXPECT_EQ(mf::integrator_from_name("report", "x"), mf::Integrator::report);
  EXPECT_EQ(mf::integrator_from_name("exact", "x"), mf::Integrator::exact);
  EXPECT_THAT(error_of([&] { mf::integrator_from_name("euler", "--integrator"); }),
              HasSubstr("--integrator: integrator: expected \"report\" or \"exact\""));
}

TEST_F(ConfigFiles, DatRecordsTakeALeadingPlusAsFortranDoes) {
  const auto dir = dat_with("SVXINT.DAT", "+0.5588\n0.762\n11.668\n2.4384\n7048.37\n3713.95\n3713.95\n");
  EXPECT_EQ(mf::load_dat_dir(dir).svx.c, 0.5588);
}

TEST_F(ConfigFiles, AFolderWhereAFileBelongsIsNamed) {
  EXPECT_THAT(error_of([&] { mf::load_config(dir_); }), HasSubstr("is a folder; expected a file"));
  const auto dir = dat_with("SVXINT.DAT", "");
  std::filesystem::remove(dir / "MDLPRM.DAT");
  std::filesystem::create_directory(dir / "MDLPRM.DAT");
  EXPECT_THAT(error_of([&] { mf::load_dat_dir(dir); }),
              HasSubstr("MDLPRM.DAT: is a folder; expected a file"));
}
