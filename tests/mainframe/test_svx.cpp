// SVX against hand-computed commands (report ch. 3, Appendix 6). Expected values are worked out
// from the geometry of Figures 3-5 to 3-8 with SVXINT.DAT's c, l, a, h; docs/omm-svx.md has the
// derivations.

#include "flatfloor/mainframe/svx.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <climits>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace flatfloor::mainframe {
namespace {

using std::numbers::pi;
constexpr double kTol = 1e-12;
constexpr double kDeg = pi / 180.0;

// SVXINT.DAT (Appendix 3).
constexpr double kC = 0.5588;
constexpr double kL = 0.762;
constexpr double kA = 11.668;
constexpr double kH = 2.4384;
constexpr double kI1 = 7048.37;
constexpr double kI2 = 3713.95;
constexpr double kI3 = 3713.95;

// Rotation by `angle` about the unit `axis`, in the report's order (q1, q2, q3 vector, q4 scalar).
Eigen::Vector4d axis_angle(const Eigen::Vector3d& axis, double angle) {
  const Eigen::Vector3d v = axis.normalized() * std::sin(angle / 2.0);
  return {v.x(), v.y(), v.z(), std::cos(angle / 2.0)};
}

StateVector state_at(const Eigen::Vector3d& position, const Eigen::Vector4d& q) {
  StateVector s;
  s.position = position;
  s.quaternion = q;
  s.mass = 3282.75;
  return s;
}

void expect_command(const Command& actual, const Command& expected, double tol = kTol) {
  EXPECT_EQ(actual.mode, expected.mode);
  EXPECT_NEAR(actual.yaw, expected.yaw, tol);
  EXPECT_NEAR(actual.x, expected.x, tol);
  EXPECT_NEAR(actual.y, expected.y, tol);
  EXPECT_NEAR(actual.z, expected.z, tol);
  EXPECT_NEAR(actual.pitch, expected.pitch, tol);
  EXPECT_NEAR(actual.roll, expected.roll, tol);
}

// ---- QTRPY ----------------------------------------------------------------------------------

TEST(Qtrpy, HomeAttitudeIsZero) {
  const RollPitchYaw rpy = qtrpy({0.0, 0.0, 0.0, 1.0});
  EXPECT_EQ(rpy.roll, 0.0);
  EXPECT_EQ(rpy.pitch, 0.0);
  EXPECT_EQ(rpy.yaw, 0.0);
}

TEST(Qtrpy, SingleAxisRotationsGiveTheirAngle) {
  EXPECT_NEAR(qtrpy(axis_angle({0, 0, 1}, 15 * kDeg)).yaw, 15 * kDeg, kTol);
  EXPECT_NEAR(qtrpy(axis_angle({0, 1, 0}, 4 * kDeg)).pitch, 4 * kDeg, kTol);
  EXPECT_NEAR(qtrpy(axis_angle({1, 0, 0}, -30 * kDeg)).roll, -30 * kDeg, kTol);
  EXPECT_NEAR(qtrpy(axis_angle({0, 0, -1}, 15 * kDeg)).yaw, -15 * kDeg, kTol);
}

TEST(Qtrpy, GivesTheRotationVectorNotEulerAngles) {
  // 90 degrees about (1, 1, 0)/sqrt(2): roll = pitch = (pi/2)/sqrt(2).
  const RollPitchYaw rpy = qtrpy(axis_angle({1, 1, 0}, pi / 2));
  EXPECT_NEAR(rpy.roll, pi / 2 / std::sqrt(2.0), kTol);
  EXPECT_NEAR(rpy.pitch, pi / 2 / std::sqrt(2.0), kTol);
  EXPECT_NEAR(rpy.yaw, 0.0, kTol);
}

TEST(Qtrpy, AnglesPastPiAreNotWrapped) {
  // 2 acos(q4) runs over [0, 2 pi]: a yaw of 200 degrees stays 200 degrees.
  EXPECT_NEAR(qtrpy(axis_angle({0, 0, 1}, 200 * kDeg)).yaw, 200 * kDeg, kTol);
}

TEST(Qtrpy, AxisIsTheNormNotTheSumOfTheVectorPart) {
  // The text's (q1 + q2 + q3)^0.5 (report line 827) would give sqrt(0.6) here; the listing's
  // norm (line 481) makes the axis a unit vector whatever the magnitude of q's vector part.
  const RollPitchYaw rpy = qtrpy({0.3, 0.4, 0.0, 0.0});
  EXPECT_NEAR(rpy.roll, 0.6 * pi, kTol);
  EXPECT_NEAR(rpy.pitch, 0.8 * pi, kTol);
  EXPECT_EQ(rpy.yaw, 0.0);
}

TEST(Qtrpy, TinyVectorPartMeansNoAxis) {
  // Line 485: |q_vec| <= 1e-20 gives a zero axis, whatever q4 says.
  const RollPitchYaw rpy = qtrpy({1e-21, 0.0, 0.0, 0.5});
  EXPECT_EQ(rpy.roll, 0.0);
  EXPECT_EQ(rpy.pitch, 0.0);
  EXPECT_EQ(rpy.yaw, 0.0);
}

TEST(Qtrpy, ScalarPartJustPastOneIsClampedNotNaN) {
  const RollPitchYaw rpy = qtrpy({0.0, 0.0, 1e-9, 1.0 + 1e-12});
  EXPECT_EQ(rpy.yaw, 0.0);
  EXPECT_NEAR(qtrpy({0.0, 0.0, 1e-9, -1.0 - 1e-12}).yaw, 2 * pi, kTol);
}

// ---- DIRCOS ---------------------------------------------------------------------------------

TEST(Dircos, RollRotationHandComputed) {
  // LVF -> body for a roll of theta about axis 1: rows (1,0,0), (0,c,s), (0,-s,c). Element
  // (2,3) = sin(theta) = 2 q1 q4 as in the listing; the text's 2(q2 q3 + q3 q4) would be 0.
  const double theta = 30 * kDeg;
  const Eigen::Matrix3d a = dircos(axis_angle({1, 0, 0}, theta));
  Eigen::Matrix3d expected;
  expected << 1, 0, 0, 0, std::cos(theta), std::sin(theta), 0, -std::sin(theta), std::cos(theta);
  EXPECT_TRUE(a.isApprox(expected, kTol)) << a;
}

TEST(Dircos, YawRotationHandComputed) {
  const double psi = 15 * kDeg;
  const Eigen::Matrix3d a = dircos(axis_angle({0, 0, 1}, psi));
  Eigen::Matrix3d expected;
  expected << std::cos(psi), std::sin(psi), 0, -std::sin(psi), std::cos(psi), 0, 0, 0, 1;
  EXPECT_TRUE(a.isApprox(expected, kTol)) << a;
}

TEST(Dircos, IsTheTransposeOfEigensRotationAndOrthogonal) {
  const std::vector<std::pair<Eigen::Vector3d, double>> cases = {
      {{1, 2, 3}, 0.7}, {{-0.3, 0.5, 0.1}, 2.9}, {{0, 1, 1}, -1.2}, {{5, -1, 2}, 4.0}};
  for (const auto& [axis, angle] : cases) {
    const Eigen::Vector4d q = axis_angle(axis, angle);
    const Eigen::Matrix3d a = dircos(q);
    const Eigen::Quaterniond eigen_q(q[3], q[0], q[1], q[2]);
    EXPECT_TRUE(a.isApprox(eigen_q.toRotationMatrix().transpose(), kTol)) << a;
    EXPECT_TRUE((a * a.transpose()).isIdentity(kTol)) << a;
    EXPECT_NEAR(a.determinant(), 1.0, kTol);
  }
}

// ---- Construction ---------------------------------------------------------------------------

TEST(Svx, RejectsUnusableParameters) {
  SvxParameters p;
  p.inertia[1] = 0.0;
  try {
    Svx svx(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("IINV(2)"), std::string::npos) << e.what();
  }
  SvxParameters q;
  q.l = std::nan("");
  EXPECT_THROW(Svx{q}, std::invalid_argument);
}

TEST(Svx, RejectsANonFiniteStateNamingTheElement) {
  const Svx svx{SvxParameters{}};
  StateVector s = state_at({0, 0, 0}, {0, 0, 0, 1});
  s.quaternion[2] = INFINITY;
  try {
    (void)svx(s, 1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("S(12)"), std::string::npos) << e.what();
  }
}

TEST(Svx, RejectsAStateWhoseCommandWouldNotBeFinite) {
  // Finite, but the rate-mode rates overflow: q is far from unit length (SVX never normalises it).
  const Svx svx{SvxParameters{}};
  StateVector s = state_at({0, 0, 0}, {0, 0, 0, 1e200});
  s.angular_momentum = {1e200, 1e200, 1e200};
  try {
    (void)svx(s, 0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("command"), std::string::npos) << e.what();
  }
}

// ---- Position mode --------------------------------------------------------------------------

TEST(SvxPosition, HomeStatePutsTomBBehindTheMockUp) {
  // E = (c + l, a, h); with no rotation TOM-B's centre is c + l behind the mock-up: X = 0.
  const Svx svx{SvxParameters{}};
  EXPECT_TRUE(svx.e().isApprox(Eigen::Vector3d(kC + kL, kA, kH)));
  expect_command(svx(state_at({0, 0, 0}, {0, 0, 0, 1}), 1),
                 {0.0, 0.0, kA, kH, 0.0, 0.0, CommandMode::position});
}

TEST(SvxPosition, PitchMovesTomBForwardAndLowersThePivot) {
  const Svx svx{SvxParameters{}};
  const double p = 30 * kDeg;
  // X = 1 + (c + l) - (c + l cos p), Y = 2 + a, Z = 3 + h - l sin p.
  expect_command(svx(state_at({1, 2, 3}, axis_angle({0, 1, 0}, p)), 1),
                 {0.0, 1.0 + kL * (1.0 - std::cos(p)), 2.0 + kA, 3.0 + kH - kL * 0.5, p, 0.0,
                  CommandMode::position});
}

TEST(SvxPosition, YawSwingsTomBAroundTheMockUp) {
  const Svx svx{SvxParameters{}};
  // Yaw 90 degrees: TOM-B is c + l to the -Y side of the mock-up at (c + l, a).
  expect_command(svx(state_at({0, 0, 0}, axis_angle({0, 0, 1}, pi / 2)), 1),
                 {pi / 2, kC + kL, kA - (kC + kL), kH, 0.0, 0.0, CommandMode::position});
}

TEST(SvxPosition, RollLeavesPositionAlone) {
  const Svx svx{SvxParameters{}};
  expect_command(svx(state_at({0.5, -0.25, 0.125}, axis_angle({1, 0, 0}, 0.3)), 1),
                 {0.0, 0.5, kA - 0.25, kH + 0.125, 0.0, 0.3, CommandMode::position});
}

TEST(SvxPosition, FirstCallUsesEFromSvxintNotTheFirstPosition) {
  // The listing zeroes X0 (Appendix 6 line 92), so E does not depend on where the OMV is on the
  // first call, and that call already yields a command (it falls through to label 300).
  const Svx svx{SvxParameters{}};
  expect_command(svx(state_at({4, 5, 6}, {0, 0, 0, 1}), 1),
                 {0.0, 4.0, kA + 5.0, kH + 6.0, 0.0, 0.0, CommandMode::position});
  expect_command(svx(state_at({0, 0, 0}, {0, 0, 0, 1}), 1),
                 {0.0, 0.0, kA, kH, 0.0, 0.0, CommandMode::position});
}

TEST(SvxPosition, UpdposDoesNotAccumulatePosition) {
  // XHOLD = X (line 330): the same state gives the same command however often it comes.
  const Svx svx{SvxParameters{}};
  const StateVector s = state_at({0.5, 0, 0}, axis_angle({0, 0, 1}, 15 * kDeg));
  const Command first = svx(s, 1);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(svx(s, 1), first);
}

TEST(SvxPosition, OtherModesFallBackToPosition) {
  const Svx svx{SvxParameters{}};
  StateVector s = state_at({0.3, -0.2, 0.1}, axis_angle({1, 2, 3}, 0.8));
  s.velocity = {0.1, 0.2, 0.3};
  s.angular_momentum = {10, 20, 30};
  const Command position = svx(s, 1);
  EXPECT_EQ(position.mode, CommandMode::position);
  for (int mode : {7, -1, 2, INT_MIN, INT_MAX}) EXPECT_EQ(svx(s, mode), position) << mode;
}

// Ch. 3.5 (report lines 901-907): the OMV stays put and yaws 15 degrees per major cycle.
TEST(SvxPosition, Chapter35YawSequenceCirclesTheMockUp) {
  const Svx svx{SvxParameters{}};
  const Eigen::Vector2d mock_up(kC + kL, kA);
  for (int k = 1; k <= 60; ++k) {
    // The k-th state holds the attitude after k cycles, q = (0, 0, sin 7.5k deg, cos 7.5k deg).
    const double half = 7.5 * k * kDeg;
    StateVector s = state_at({0, 0, 0}, {0, 0, std::sin(half), std::cos(half)});
    s.mass = 1500.0;
    const Command cmd = svx(s, 1);
    const double yaw = 15.0 * k * kDeg;
    EXPECT_NEAR(std::cos(cmd.yaw), std::cos(yaw), 1e-12) << k;
    EXPECT_NEAR(std::sin(cmd.yaw), std::sin(yaw), 1e-12) << k;
    const Eigen::Vector2d tom_b(cmd.x, cmd.y);
    EXPECT_NEAR((mock_up - tom_b).norm(), kC + kL, 1e-12) << k;
    // TOM-B sits behind the mock-up along the yawed X axis.
    EXPECT_TRUE((mock_up - tom_b).normalized().isApprox(
        Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), 1e-12))
        << k;
    EXPECT_NEAR(cmd.z, kH, kTol);
  }
}

TEST(SvxPosition, Chapter35LiteralRepeatedStateHoldsStill) {
  // Taken literally (line 903), all 60 states are the same 15 degree yaw; since SVX treats the
  // state as absolute (UPDPOS), TOM-B then holds one point of the circle.
  const Svx svx{SvxParameters{}};
  StateVector s = state_at({0, 0, 0}, {0, 0, std::sin(7.5 * kDeg), std::cos(7.5 * kDeg)});
  s.mass = 1500.0;
  const double r = kC + kL;
  const Command expected{15 * kDeg, r - r * std::cos(15 * kDeg), kA - r * std::sin(15 * kDeg), kH,
                         0.0, 0.0, CommandMode::position};
  for (int k = 0; k < 60; ++k) expect_command(svx(s, 1), expected);
}

TEST(SvxPosition, PitchedYawCircleHasRadiusCPlusLCosP) {
  const Svx svx{SvxParameters{}};
  const double p = 10 * kDeg;
  for (int k = 1; k <= 20; ++k) {
    const double y = 15.0 * k * kDeg;
    // Rotation vector (0, p, y), which QTRPY hands back as pitch p and yaw y.
    const Eigen::Vector3d rv(0.0, p, y);
    const Command cmd = svx(state_at({0, 0, 0}, axis_angle(rv, rv.norm())), 1);
    ASSERT_NEAR(cmd.pitch, p, kTol);
    ASSERT_NEAR(cmd.yaw, y, kTol);
    EXPECT_NEAR(Eigen::Vector2d(kC + kL - cmd.x, kA - cmd.y).norm(), kC + kL * std::cos(p), kTol);
    EXPECT_NEAR(cmd.z, kH - kL * std::sin(p), kTol);
  }
}

// ---- Rate mode ------------------------------------------------------------------------------

StateVector rate_state(const Eigen::Vector4d& q, const Eigen::Vector3d& l_lvf,
                       const Eigen::Vector3d& v) {
  StateVector s = state_at({7, 8, 9}, q);
  s.velocity = v;
  s.angular_momentum = l_lvf;
  return s;
}

TEST(SvxRate, PureYawAtHome) {
  // w3 = L3 / I33; [IV] with p = y = 0: dX = 0, dY = -(c + l) w3, dZ = 0.
  const Svx svx{SvxParameters{}};
  const double w = 0.08675;
  expect_command(svx(rate_state({0, 0, 0, 1}, {0, 0, kI3 * w}, {0, 0, 0}), 0),
                 {w, 0.0, -(kC + kL) * w, 0.0, 0.0, 0.0, CommandMode::rate});
}

TEST(SvxRate, PurePitchAtThirtyDegrees) {
  // Pitch about axis 2 leaves L along LVF Y; dX = V1 + l sin p w2, dZ = V3 - l cos p w2.
  const Svx svx{SvxParameters{}};
  const double p = 30 * kDeg;
  const double w = 0.1;
  expect_command(
      svx(rate_state(axis_angle({0, 1, 0}, p), {0, kI2 * w, 0}, {0.1, 0.2, 0.3}), 0),
      {0.0, 0.1 + kL * 0.5 * w, 0.2, 0.3 - kL * std::cos(p) * w, w, 0.0, CommandMode::rate});
}

TEST(SvxRate, AngularMomentumIsTakenIntoTheBodyFrameWithA) {
  // Yawed 90 degrees, a roll rate w1 about body 1 has L along LVF +Y: A L = (I11 w1, 0, 0).
  const Svx svx{SvxParameters{}};
  const double w1 = 0.2;
  expect_command(svx(rate_state(axis_angle({0, 0, 1}, pi / 2), {0, kI1 * w1, 0}, {0, 0, 0}), 0),
                 {0.0, 0.0, 0.0, 0.0, 0.0, w1, CommandMode::rate});
}

TEST(SvxRate, YawedVelocityTermsHandComputed) {
  // y = 90 degrees, rate w3: dX = (c + l) w3 sin y = (c + l) w3, dY = -(c + l) w3 cos y = 0.
  const Svx svx{SvxParameters{}};
  const double w = -0.05;
  expect_command(
      svx(rate_state(axis_angle({0, 0, 1}, pi / 2), {0, 0, kI3 * w}, {0.01, 0.02, 0.03}), 0),
      {w, 0.01 + (kC + kL) * w, 0.02, 0.03, 0.0, 0.0, CommandMode::rate});
}

// Equation [IV] is the time derivative of the position command: check it against a central
// difference of position commands along a single-axis rotation with a constant velocity.
void expect_rate_is_derivative_of_position(const Eigen::Vector3d& axis, double angle,
                                           double rate, const Eigen::Vector3d& inertia_axis) {
  const Svx svx{SvxParameters{}};
  const Eigen::Vector3d v(0.03, -0.02, 0.01);
  const Eigen::Vector3d x0(1.0, 2.0, 0.5);
  const double dt = 1e-5;
  auto position_at = [&](double t) {
    return svx(state_at(x0 + v * t, axis_angle(axis, angle + rate * t)), 1);
  };
  const Command ahead = position_at(dt);
  const Command behind = position_at(-dt);
  // The body rate about `axis` is `rate`; L_B = I w_B, L = A^T L_B.
  const Eigen::Vector4d q = axis_angle(axis, angle);
  const Eigen::Vector3d l_lvf =
      dircos(q).transpose() * inertia_axis.cwiseProduct(axis.normalized() * rate);
  StateVector s = state_at(x0, q);
  s.velocity = v;
  s.angular_momentum = l_lvf;
  const Command r = svx(s, 0);
  EXPECT_EQ(r.mode, CommandMode::rate);
  EXPECT_NEAR(r.x, (ahead.x - behind.x) / (2 * dt), 1e-8);
  EXPECT_NEAR(r.y, (ahead.y - behind.y) / (2 * dt), 1e-8);
  EXPECT_NEAR(r.z, (ahead.z - behind.z) / (2 * dt), 1e-8);
  EXPECT_NEAR(r.yaw, (ahead.yaw - behind.yaw) / (2 * dt), 1e-8);
  EXPECT_NEAR(r.pitch, (ahead.pitch - behind.pitch) / (2 * dt), 1e-8);
  EXPECT_NEAR(r.roll, (ahead.roll - behind.roll) / (2 * dt), 1e-8);
}

TEST(SvxRate, IsTheDerivativeOfThePositionCommandForPitch) {
  expect_rate_is_derivative_of_position({0, 1, 0}, 0.3, 0.017453, {kI1, kI2, kI3});
}

TEST(SvxRate, IsTheDerivativeOfThePositionCommandForYaw) {
  expect_rate_is_derivative_of_position({0, 0, 1}, 2.0, 0.08675, {kI1, kI2, kI3});
}

}  // namespace
}  // namespace flatfloor::mainframe
