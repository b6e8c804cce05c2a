// Golden tests: the flat-floor commands of report Tables 2-5 and 2-6 (report lines 604-632),
// printed to 4 decimals. Each run is set up as the report's text describes it, not from
// MDLPRM.DAT. The typo cells are listed in docs/omm-svx.md with their evidence.

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include "flatfloor/mainframe/omm.hpp"
#include "flatfloor/mainframe/svx.hpp"
#include "report_tables_2_5_2_6.hpp"

namespace flatfloor::mainframe {
namespace {

using namespace test;

constexpr double kDegree = std::numbers::pi / 180.0;

// The OMV of Table 2-5 in closed form: at rest at POS(1) = 5 m (which the CW equations keep
// still), pitching from the home attitude at 1 degree per second about body axis 2.
StateVector pure_pitch_state(double t, double rate) {
  const double half = rate * t / 2.0;
  StateVector s;
  s.position = {5.0, 0.0, 0.0};
  s.quaternion = {0.0, std::sin(half), 0.0, std::cos(half)};
  // A rotation about axis 2 leaves axis 2 fixed, so L in the LVF is I22 w2 along Y.
  s.angular_momentum = {0.0, SvxParameters{}.inertia[1] * rate, 0.0};
  s.mass = 3282.75;
  return s;
}

void expect_table25(const std::vector<Command>& commands_every_4s) {
  ASSERT_EQ(commands_every_4s.size(), std::size(kTable25));
  for (std::size_t k = 0; k < commands_every_4s.size(); ++k) {
    const PitchRow& row = kTable25[k];
    const Command& cmd = commands_every_4s[k];
    SCOPED_TRACE("Table 2-5, t = " + std::to_string(row.time_s) + " s");
    EXPECT_EQ(cmd.mode, CommandMode::position);
    EXPECT_EQ(four_decimals(cmd.pitch), row.pitch);
    if (!is_table25_typo(row.time_s, "X")) {
      EXPECT_EQ(four_decimals(cmd.x), row.x);
    }
    EXPECT_EQ(four_decimals(cmd.z), row.z);
    // Not printed, but implied: no yaw, no roll, Y stays at a.
    EXPECT_EQ(four_decimals(cmd.yaw), "0.0000");
    EXPECT_EQ(four_decimals(cmd.roll), "0.0000");
    EXPECT_EQ(four_decimals(cmd.y), "11.6680");
  }
}

TEST(Table25, ClosedFormPurePitchThroughSvx) {
  const Svx svx{SvxParameters{}};
  std::vector<Command> commands;
  for (const PitchRow& row : kTable25) {
    commands.push_back(svx(pure_pitch_state(row.time_s, kDegree), 1));
  }
  expect_table25(commands);
}

TEST(Table25, TheFourSecondXCellIsAMisprintOf50019) {
  // X = 5 + l (1 - cos p): with the table's own pitch 0.0698 that is 5.0019, as SVX gives; the
  // same formula reproduces every other X cell of the column.
  const double l = SvxParameters{}.l;
  EXPECT_EQ(four_decimals(5.0 + l * (1.0 - std::cos(0.0698))), "5.0019");
  const Svx svx{SvxParameters{}};
  EXPECT_EQ(four_decimals(svx(pure_pitch_state(4.0, kDegree), 1).x), "5.0019");
}

TEST(Table25, TheTitlesRoundedRateWouldMissThePitchColumn) {
  // The title's 0.017453 rad/s gives 0.2792 at 16 s; the printed 0.2793 needs 1 deg/s in full.
  const Svx svx{SvxParameters{}};
  EXPECT_EQ(four_decimals(svx(pure_pitch_state(16.0, 0.017453), 1).pitch), "0.2792");
  EXPECT_EQ(four_decimals(svx(pure_pitch_state(16.0, kDegree), 1).pitch), "0.2793");
}

// OMM from the run's initial state, one command every 4 s from t = 0 to 24 s, the demand held.
std::vector<Command> run_omm_svx(const MainframeConfig& config, const BodyDemand& demand,
                                 std::size_t rows) {
  Omm omm(config);
  const Svx svx(config.svx);
  std::vector<Command> commands{svx(omm.state(), config.model.mode)};
  while (commands.size() < rows) {
    for (int k = 0; k < kCyclesPerRow; ++k) omm.major_cycle(demand);
    commands.push_back(svx(omm.state(), config.model.mode));
  }
  EXPECT_NEAR(omm.time(), kCyclesPerRow * 0.1 * static_cast<double>(rows - 1), 1e-9);
  return commands;
}

// Table 2-5's run (lines 596-600): at rest at POS(1) = 5 m, the +pitch demand at 1 deg/s.
MainframeConfig table25_config(Integrator integrator) {
  MainframeConfig config;
  config.initial.position = {5.0, 0.0, 0.0};
  config.model.mode = 1;
  config.integrator = integrator;
  return config;
}
const BodyDemand kPurePitch{Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, kDegree, 0.0)};

TEST(Table25, OmmReportIntegratorThroughSvx) {
  expect_table25(run_omm_svx(table25_config(Integrator::report), kPurePitch, std::size(kTable25)));
}

TEST(Table25, OmmExactIntegratorThroughSvx) {
  expect_table25(run_omm_svx(table25_config(Integrator::exact), kPurePitch, std::size(kTable25)));
}

// Table 2-6's run (lines 602, 632): from rest at the LVF origin, home attitude, 200 km orbit, a
// constant body acceleration (0.025, 0, 0) and a constant yaw rate of 0.08675 rad/s.
MainframeConfig table26_config(Integrator integrator) {
  MainframeConfig config;
  config.model.mode = 1;
  config.integrator = integrator;
  return config;
}
constexpr double kTable26Acceleration = 0.025;
constexpr double kTable26YawRate = 0.08675;
const BodyDemand kTranslateYaw{Eigen::Vector3d(kTable26Acceleration, 0.0, 0.0),
                               Eigen::Vector3d(0.0, 0.0, kTable26YawRate)};

TEST(Table26, OmmReportIntegratorThroughSvx) {
  const auto commands =
      run_omm_svx(table26_config(Integrator::report), kTranslateYaw, std::size(kTable26));
  for (std::size_t k = 0; k < commands.size(); ++k) {
    const TranslateYawRow& row = kTable26[k];
    const Command& cmd = commands[k];
    SCOPED_TRACE("Table 2-6, t = " + std::to_string(row.time_s) + " s");
    EXPECT_EQ(cmd.mode, CommandMode::position);
    EXPECT_EQ(four_decimals(cmd.x), row.x);
    EXPECT_EQ(four_decimals(cmd.y), row.y);
    EXPECT_EQ(four_decimals(cmd.z), row.z);
    EXPECT_EQ(four_decimals(cmd.yaw), row.yaw);
    EXPECT_EQ(four_decimals(cmd.pitch), "0.0000");
    EXPECT_EQ(four_decimals(cmd.roll), "0.0000");
  }
}

// Why the table needs the report integrator: it loses 1.5 minor steps of acceleration at the
// start (docs/omm-svx.md). Without that loss X at 4 s is the closed form of the motion without
// orbital coupling, x_L = (a / w^2)(1 - cos wt), plus SVX's (c + l)(1 - cos wt): 0.2767.
TEST(Table26, ExactIntegratorIsOnePointFiveMillimetresAhead) {
  const auto commands = run_omm_svx(table26_config(Integrator::exact), kTranslateYaw, 2);
  const double t = 4.0;
  const double w = kTable26YawRate;
  const SvxParameters svxint;
  const double closed_form = kTable26Acceleration / (w * w) * (1.0 - std::cos(w * t)) +
                             (svxint.c + svxint.l) * (1.0 - std::cos(w * t));
  EXPECT_EQ(four_decimals(closed_form), "0.2767");
  EXPECT_NEAR(commands[1].x, closed_form, 1e-4);
  EXPECT_NEAR(commands[1].x - 0.2752, 1.5e-3, 2e-4);
}

}  // namespace
}  // namespace flatfloor::mainframe
