// The report's OMM tables (ch. 2.6): Table 2-3 (line 534), Table 2-4 (line 574), Table 2-9 (line
// 673), reproduced by Integrator::report to the printed digits; the cells the report got wrong are
// checked against their corrected values (docs/omm-svx.md, "Typo cells"). Each run is set up as its
// text says. Line numbers are those of the report's .txt file.

#include "flatfloor/mainframe/hand_controller.hpp"
#include "flatfloor/mainframe/omm.hpp"
#include "test_omm_reference.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <vector>

namespace flatfloor::mainframe {
namespace {

using test::micro;
using test::Vec3L;

// ADAM was given the orbit rate at the terminal (READ (*,32) W, line 5144); the tables fit exactly
// 0.001183776 rad/s, ANGFRE's formula with GM 398.86 and a 6378 km radius, rounded to 7 figures.
constexpr double adam_orbit_rate = 0.001183776;
constexpr int cycles_per_minute = 600;

struct Row23 {
  int minute;
  std::optional<double> x_numerical, x_analytical, z_numerical, z_analytical;  // nullopt: typo
};

// Table 2-3, lines 536-548. The four cells left out are typos (docs/omm-svx.md, TypoCells below).
const std::vector<Row23> table_2_3 = {
    {0, 0.000000, 0.000000, 0.000000, 0.000000},
    {5, 13.746736, 13.746736, 5.271240, 5.271240},
    {10, 20.161917, 20.161917, 20.427114, 20.427114},
    {15, 12.828963, 12.828962, std::nullopt, 43.576178},
    {20, -12.952950, std::nullopt, 71.829442, 71.829444},
    {25, -59.582227, -59.582233, 101.660919, 101.660923},
    {30, -126.855533, -126.855544, 129.347660, 129.347664},
    {35, -211.993176, -211.993191, 151.434377, 151.434380},
    {40, -309.986003, -309.986022, 165.164663, 165.164664},
    {45, -414.220544, -414.220565, std::nullopt, 168.824985},
    {50, -517.304365, -517.304388, 161.958539, 161.958536},
    {55, -611.988644, -611.988666, 145.422253, 145.422248},
    {60, -692.072815, -692.072834, 121.279843, std::nullopt},
};

struct Row29 {
  int minute;
  double analytic, n10, n4;
};

// Table 2-9, lines 676-688: X only, every cell as printed.
const std::vector<Row29> table_2_9 = {
    {0, 0.000000, 0.000000, 0.000000},
    {5, 13.746736, 13.746736, 13.746736},
    {10, 20.161917, 20.161917, 20.161917},
    {15, 12.828962, 12.828963, 12.828961},
    {20, -12.952953, -12.952950, -12.952956},
    {25, -59.582233, -59.582227, -59.582237},
    {30, -126.855544, -126.855533, -126.855551},
    {35, -211.993191, -211.993176, -211.993200},
    {40, -309.986022, -309.986003, -309.986034},
    {45, -414.220565, -414.220544, -414.220579},
    {50, -517.304388, -517.304365, -517.304403},
    {55, -611.988666, -611.988644, -611.988681},
    {60, -692.072834, -692.072815, -692.072847},
};

struct Row24 {
  double t, x, x_dot, z, z_dot;
};

// Table 2-4, lines 575-583.
const std::vector<Row24> table_2_4 = {
    {0.0, 0.000000, 0.000000, 0.000000, 0.000000}, {0.5, 0.002940, 0.012125, 0.000001, 0.000007},
    {1.0, 0.012128, 0.024625, 0.000009, 0.000029}, {1.5, 0.027565, 0.037125, 0.000032, 0.000065},
    {2.0, 0.049253, 0.049625, 0.000077, 0.000117}, {2.5, 0.077190, 0.062125, 0.000152, 0.000183},
    {3.0, 0.111377, 0.074624, 0.000263, 0.000264}, {3.5, 0.151814, 0.087124, 0.000418, 0.000360},
    {4.0, 0.198501, 0.099624, 0.000625, 0.000471},
};

// ADAM's run (lines 5138-5169): X1 = 0, V1 = 0.05, no acceleration, 60 minutes of major cycles.
MainframeConfig adam_run(Integrator integrator, int minor_steps) {
  MainframeConfig c;
  c.integrator = integrator;
  c.orbit_rate = adam_orbit_rate;
  c.model.minor_steps = minor_steps;
  c.initial.velocity = {0.05, 0.0, 0.0};
  return c;
}

// X and Z every 5 minutes (row 0 first) over 60 minutes.
std::vector<Eigen::Vector3d> positions_every_5_minutes(const MainframeConfig& config) {
  Omm omm(config);
  std::vector<Eigen::Vector3d> out{omm.state().position};
  for (int minute = 5; minute <= 60; minute += 5) {
    while (omm.cycles() < static_cast<std::uint64_t>(minute * cycles_per_minute))
      omm.major_cycle(BodyDemand{});
    out.push_back(omm.state().position);
  }
  return out;
}

test::CwPoint adam_analytic(long double t) {
  return test::cw_closed_form(adam_orbit_rate, t, Vec3L::Zero(), Vec3L(0.05L, 0, 0));
}

void expect_printed(double ours, std::optional<double> printed, const char* what, int row) {
  if (!printed) return;
  EXPECT_EQ(micro(ours), micro(*printed))
      << what << " at row " << row << ": ours " << std::fixed << std::setprecision(9) << ours
      << ", printed " << std::setprecision(6) << *printed;
}

class ReportTables : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    n10_ = positions_every_5_minutes(adam_run(Integrator::report, 10));
    n4_ = positions_every_5_minutes(adam_run(Integrator::report, 4));
  }
  static std::vector<Eigen::Vector3d> n10_, n4_;
};
std::vector<Eigen::Vector3d> ReportTables::n10_, ReportTables::n4_;

TEST_F(ReportTables, Table2_3NumericalColumns) {
  for (std::size_t i = 0; i < table_2_3.size(); ++i) {
    expect_printed(n10_[i].x(), table_2_3[i].x_numerical, "X numerical", table_2_3[i].minute);
    expect_printed(n10_[i].z(), table_2_3[i].z_numerical, "Z numerical", table_2_3[i].minute);
  }
}

// The analytic columns pin the orbit rate ADAM was given: a rate off by 2e-13 rad/s already
// changes printed digits.
TEST(ReportTablesAnalytic, Table2_3And2_9AnalyticColumnsAreTheClosedFormAtAdamsRate) {
  for (const auto& row : table_2_3) {
    const auto e = adam_analytic(row.minute * 60.0L);
    expect_printed(static_cast<double>(e.position.x()), row.x_analytical, "X analytical",
                   row.minute);
    expect_printed(static_cast<double>(e.position.z()), row.z_analytical, "Z analytical",
                   row.minute);
  }
  for (const auto& row : table_2_9)
    expect_printed(static_cast<double>(adam_analytic(row.minute * 60.0L).position.x()),
                   row.analytic, "X analytic (2-9)", row.minute);
}

TEST_F(ReportTables, Table2_9NumericalColumns) {
  for (std::size_t i = 0; i < table_2_9.size(); ++i) {
    expect_printed(n10_[i].x(), table_2_9[i].n10, "X N = 10", table_2_9[i].minute);
    expect_printed(n4_[i].x(), table_2_9[i].n4, "X N = 4", table_2_9[i].minute);
  }
}

// The cells left out above, with the value the report should have printed (docs/omm-svx.md).
TEST_F(ReportTables, TypoCells) {
  // Line 539, Z numerical at 15 min, printed 43.576117: a digit slip; every other row's numerical
  // and analytical Z differ by at most 7e-6, this one by 6.1e-5.
  EXPECT_EQ(micro(n10_[3].z()), 43576177);
  // Line 540, X analytical at 20 min, printed -12.952952: Table 2-9 (line 680) prints the same
  // closed form as -12.952953.
  EXPECT_EQ(micro(static_cast<double>(adam_analytic(20 * 60.0L).position.x())), -12952953);
  // Line 545, Z numerical at 45 min, printed 168.824984: the single-precision H makes the
  // numerical solution the analytic one 6.0e-5 s late, +0.33e-6 here (Zdot = -5.5e-3 m/s); the
  // printed cell is below the analytic one (168.824985) instead.
  EXPECT_EQ(micro(n10_[9].z()), 168824985);
  // Line 548, Z analytical at 60 min, printed 121.279843: the numerical cell beside it copied;
  // the closed form is 121.279836 and the lag puts the numerical +7.3e-6 above it.
  EXPECT_EQ(micro(static_cast<double>(adam_analytic(60 * 60.0L).position.z())), 121279836);
}

// The single-precision H = 0.01f (0.00999999977648 s) is why the numerical columns differ from
// the analytic ones: after k steps the solution is the closed form at k H, not at k h.
TEST_F(ReportTables, SinglePrecisionMinorStepIsATimeLag) {
  for (const auto& [run, n] : {std::pair{&n10_, 10}, std::pair{&n4_, 4}}) {
    const double h = 0.1 / n;
    const double h_single = static_cast<float>(h);
    for (int row = 1; row <= 12; ++row) {
      const long double lagged = row * 5 * 60.0L * h_single / h;
      const auto e = adam_analytic(lagged);
      EXPECT_NEAR((*run)[row].x(), static_cast<double>(e.position.x()), 1e-9) << n << " " << row;
      EXPECT_NEAR((*run)[row].z(), static_cast<double>(e.position.z()), 1e-9) << n << " " << row;
    }
  }
}

// With H in double the report's method reproduces the analytic columns instead.
TEST(ReportEmulationSwitches, DoublePrecisionMinorStepGivesTheAnalyticColumns) {
  auto config = adam_run(Integrator::report, 10);
  config.report_emulation.single_precision_minor_step = false;
  const auto run = positions_every_5_minutes(config);
  for (std::size_t i = 0; i < table_2_3.size(); ++i) {
    const auto e = adam_analytic(table_2_3[i].minute * 60.0L);
    EXPECT_NEAR(run[i].x(), static_cast<double>(e.position.x()), 5e-10) << table_2_3[i].minute;
    EXPECT_NEAR(run[i].z(), static_cast<double>(e.position.z()), 5e-10) << table_2_3[i].minute;
    expect_printed(run[i].x(), table_2_9[i].analytic, "X, double H", table_2_3[i].minute);
  }
  EXPECT_NE(micro(run[12].x()), micro(table_2_3[12].x_numerical.value()));
}

// Table 2-4's run: OMM itself (its orbit rate from ANGFRE at 200 km, MDLPRM's default), the body
// aligned with the LVF, the hand controller on +1 every major cycle with ACC(1) = 0.025 m/s^2,
// read through HNDSGL.DAT.
class Table2_4 : public ::testing::Test {
 protected:
  void SetUp() override {
    config_.integrator = Integrator::report;
    config_.model.acceleration = {0.025, 0.075, 0.075};
    // One file per test: ctest may run this program's tests in parallel.
    hand_file_ = std::filesystem::path(FLATFLOOR_BINARY_DIR) /
                 (std::string("HNDSGL_table_2_4_") +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".dat");
    std::ofstream out(hand_file_);
    for (int i = 0; i < 40; ++i) out << "1 0 0 0 0 0 0 0 0 0 0 0\n";
  }
  void TearDown() override { std::filesystem::remove(hand_file_); }

  // X, Xdot, Z, Zdot every 0.5 s (row 0 first).
  std::vector<Eigen::Vector4d> run() const {
    Omm omm(config_);
    const auto words = read_hand_file(hand_file_);
    std::vector<Eigen::Vector4d> out;
    auto sample = [&] {
      const auto& s = omm.state();
      out.emplace_back(s.position.x(), s.velocity.x(), s.position.z(), s.velocity.z());
    };
    sample();
    for (std::size_t i = 0; i < words.size(); ++i) {
      omm.major_cycle(decode(words[i], config_.model));
      if ((i + 1) % 5 == 0) sample();
    }
    return out;
  }

  MainframeConfig config_;
  std::filesystem::path hand_file_;
};

TEST_F(Table2_4, EveryCell) {
  ASSERT_NEAR(orbit_rate(config_), 0.0011859386, 1e-10);
  const auto ours = run();
  ASSERT_EQ(ours.size(), table_2_4.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    const auto& p = table_2_4[i];
    const int row = static_cast<int>(i);
    expect_printed(ours[i][0], p.x, "X", row);
    expect_printed(ours[i][1], p.x_dot, "Xdot", row);
    expect_printed(ours[i][2], p.z, "Z", row);
    expect_printed(ours[i][3], p.z_dot, "Zdot", row);
  }
}

// Without INNIT's overwrite the first minor step's acceleration counts: Xdot gains a H (one step
// of 0.025 m/s^2) from the first cycle on, and X gains a H (t - H); the printed columns no longer
// fit (Xdot at 0.5 s would read 0.012375).
TEST_F(Table2_4, InnitOverwriteIsOneLostMinorStep) {
  const auto with = run();
  config_.report_emulation.innit_zeroes_first_acceleration = false;
  const auto without = run();
  const double a_h = 0.025 * static_cast<double>(0.01f);
  for (std::size_t i = 1; i < with.size(); ++i) {
    const double t = 0.5 * static_cast<double>(i);
    EXPECT_NEAR(without[i][1] - with[i][1], a_h, 2e-8) << t;
    EXPECT_NEAR(without[i][0] - with[i][0], a_h * (t - 0.01), 3e-8) << t;
  }
  EXPECT_EQ(micro(without[1][1]), 12375);
}

// The overwrite only ever removes an acceleration: a coasting run is bit for bit the same.
TEST(ReportEmulationSwitches, InnitOverwriteLeavesACoastUnchanged) {
  auto config = adam_run(Integrator::report, 10);
  Omm with(config);
  config.report_emulation.innit_zeroes_first_acceleration = false;
  Omm without(config);
  for (int i = 0; i < 600; ++i) {
    with.major_cycle(BodyDemand{});
    without.major_cycle(BodyDemand{});
  }
  EXPECT_EQ(with.state().position, without.state().position);
  EXPECT_EQ(with.state().velocity, without.state().velocity);
}

// The exact integrator on Table 2-3's run: the closed form of §2.6 after 60 minutes to 1e-9 m.
TEST(ExactIntegrator, Table2_3RunMatchesTheClosedFormAfter60Minutes) {
  for (int n : {10, 4}) {
    const auto run = positions_every_5_minutes(adam_run(Integrator::exact, n));
    for (std::size_t i = 0; i < table_2_3.size(); ++i) {
      const auto e = adam_analytic(table_2_3[i].minute * 60.0L);
      EXPECT_NEAR(run[i].x(), static_cast<double>(e.position.x()), 1e-9) << n << " " << i;
      EXPECT_NEAR(run[i].z(), static_cast<double>(e.position.z()), 1e-9) << n << " " << i;
    }
  }
}

}  // namespace
// The two switches emulate the listing's integrator; the exact one must not see them.
TEST(ReportEmulationSwitches, ExactIntegratorIgnoresThem) {
  auto config = adam_run(Integrator::exact, 10);
  Omm with(config);
  config.report_emulation = {false, false};
  Omm without(config);
  const BodyDemand thrust{Eigen::Vector3d(0.025, 0.0, 0.0), Eigen::Vector3d(0.0, 0.01, 0.0)};
  for (int i = 0; i < 50; ++i) {
    with.major_cycle(thrust);
    without.major_cycle(thrust);
  }
  EXPECT_EQ(with.state().to_array(), without.state().to_array());
}

}  // namespace flatfloor::mainframe

