// OMM's unit and property tests: the listing's attitude routines, the exact discretisation, both
// integrators' attitude, state vector and bookkeeping (docs/omm-svx.md). The report's tables are in
// test_omm_tables.cpp.

#include "flatfloor/mainframe/omm.hpp"
#include "flatfloor/mainframe/omm_math.hpp"
#include "test_omm_reference.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include <cfloat>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace flatfloor::mainframe {
namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;
using test::Vec3L;

Vector4d axis_quaternion(int axis, double angle) {
  Vector4d q(0.0, 0.0, 0.0, std::cos(angle / 2));
  q[axis] = std::sin(angle / 2);
  return q;
}

// Eigen's own rotation matrix of (q1, q2, q3 vector, q4 scalar): an independent C^-1.
Eigen::Matrix3d eigen_rotation(const Vector4d& q) {
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix();
}

MainframeConfig config_for(Integrator integrator) {
  MainframeConfig c;
  c.integrator = integrator;
  return c;
}

const Integrator both[] = {Integrator::report, Integrator::exact};

// --- the listing's attitude routines ---------------------------------------------------------

TEST(Attitude, DetqOfOneAngleIsTheRotationAboutThatAxis) {
  for (int axis = 0; axis < 3; ++axis) {
    Vector3d e = Vector3d::Zero();
    e[axis] = 0.7;
    EXPECT_TRUE(omm::detq(e).isApprox(axis_quaternion(axis, 0.7), 1e-15)) << axis;
  }
}

// DETQ turns the body first in pitch (about 2), then in yaw (about the new 3), then in roll (about
// the new 1): the text's [phi]1 [theta]3 [psi]2 (line 333) read as a product of matrices.
TEST(Attitude, DetqIsPitchThenYawThenRoll) {
  const Vector3d e(0.3, -0.5, 1.1);  // roll, pitch, yaw
  const Vector4d q = omm::updq(omm::updq(axis_quaternion(1, e[1]), axis_quaternion(2, e[2])),
                               axis_quaternion(0, e[0]));
  EXPECT_TRUE(omm::detq(e).isApprox(q, 1e-15));
}

TEST(Attitude, DcsinvIsTheRotationMatrixBodyToLvf) {
  const Vector4d q = omm::detq(Vector3d(0.3, -0.5, 1.1));
  EXPECT_TRUE(omm::dcsinv(q).isApprox(eigen_rotation(q), 1e-15));
  // Yaw +90 degrees (CCW about 3) turns body axis 1 onto LVF +Y.
  EXPECT_TRUE((omm::dcsinv(axis_quaternion(2, std::numbers::pi / 2)) * Vector3d::UnitX())
                  .isApprox(Vector3d::UnitY(), 1e-15));
}

TEST(Attitude, UpdqComposesABodyFrameTurn) {
  const Vector4d q = omm::detq(Vector3d(0.3, -0.5, 1.1));
  const Vector4d turn = omm::detq(Vector3d(-0.2, 0.4, 0.1));
  EXPECT_TRUE(omm::dcsinv(omm::updq(q, turn))
                  .isApprox(omm::dcsinv(q) * omm::dcsinv(turn), 1e-14));
}

TEST(Attitude, DmulIsAMatrixProduct) {
  const Eigen::Matrix3d c = eigen_rotation(omm::detq(Vector3d(0.3, -0.5, 1.1)));
  const Vector3d b(1.0, -2.0, 3.0);
  EXPECT_TRUE(omm::dmul(c, b).isApprox(c * b, 1e-15));
}

TEST(Attitude, RotationQuaternionIsTheExponentialMap) {
  const Vector3d w(0.2, -0.1, 0.4);
  const double h = 0.7;
  const Eigen::AngleAxisd aa(w.norm() * h, w.normalized());
  const Eigen::Quaterniond e(aa);
  EXPECT_TRUE(omm::rotation_quaternion(w, h).isApprox(Vector4d(e.x(), e.y(), e.z(), e.w()), 1e-15));
  EXPECT_EQ(omm::rotation_quaternion(Vector3d::Zero(), h), Vector4d(0, 0, 0, 1));
}

// The mean of exp(s [w×]) over [0, h] against a 2000-point Simpson rule on Eigen's AngleAxis.
TEST(Attitude, MeanRotationIsTheMeanOverTheStep) {
  for (const Vector3d& w : {Vector3d(0.5236, 0.0, 0.0), Vector3d(0.3, -2.0, 1.0),
                            Vector3d(1e-9, 0.0, 2e-9)}) {
    const double h = 0.1;
    const int n = 2000;
    Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
    for (int i = 0; i <= n; ++i) {
      const double s = h * i / n;
      const double weight = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      sum += weight * Eigen::AngleAxisd(w.norm() * s, w.normalized()).toRotationMatrix();
    }
    const Eigen::Matrix3d simpson = sum / (3.0 * n);
    EXPECT_LT((omm::mean_rotation(w, h) - simpson).cwiseAbs().maxCoeff(), 1e-14) << w.transpose();
  }
}

// --- the exact discretisation ---------------------------------------------------------------

// Against Eigen's matrix exponential in long double: delta and gamma to 4 ulps of their largest
// entry. Subtracting I from a double exp(A h) would leave errors of an ulp of 1 (2.2e-16), 20 times
// this bound at h = 0.01.
TEST(CwDiscretisation, IsTheMatrixExponentialOfTheAugmentedSystem) {
  using Matrix9l = Eigen::Matrix<long double, 9, 9>;
  for (const double omega : {0.001183776, 0.0011859386, 1.0, 0.0}) {
    for (const double h : {0.01, 0.025, 0.1, 1.0}) {
      Matrix9l m = Matrix9l::Zero();
      m.block<6, 6>(0, 0) = omm::cw_system(omega).cast<long double>();
      m.block<3, 3>(3, 6).setIdentity();
      const Matrix9l reference = (m * static_cast<long double>(h)).exp() - Matrix9l::Identity();
      const auto d = omm::cw_discretisation(omega, h);
      const auto delta = reference.block<6, 6>(0, 0);
      const auto gamma = reference.block<6, 3>(0, 6);
      EXPECT_LE((d.delta.cast<long double>() - delta).cwiseAbs().maxCoeff(),
                4 * DBL_EPSILON * delta.cwiseAbs().maxCoeff())
          << omega << " " << h;
      EXPECT_LE((d.gamma.cast<long double>() - gamma).cwiseAbs().maxCoeff(),
                4 * DBL_EPSILON * gamma.cwiseAbs().maxCoeff())
          << omega << " " << h;
    }
  }
}

struct RandomCase {
  MainframeConfig config;
  Vector3d body_acceleration;
  std::uint64_t cycles;
};

// Seeded: initial conditions, attitude (Euler angles), altitude over the OMV's range, body
// acceleration up to MDLPRM's 0.075 m/s^2 per axis, N from 1 to 20, 10 s to 10 min.
RandomCase random_case(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> altitude(150.0, 2778.0);
  std::uniform_int_distribution<int> steps(1, 20);
  std::uniform_int_distribution<std::uint64_t> cycles(100, 6000);
  RandomCase c;
  c.config.integrator = Integrator::exact;
  c.config.model.altitude = altitude(rng);
  c.config.model.minor_steps = steps(rng);
  c.config.initial.position = 100.0 * Vector3d(unit(rng), unit(rng), unit(rng));
  c.config.initial.velocity = 0.1 * Vector3d(unit(rng), unit(rng), unit(rng));
  c.config.initial.euler = std::numbers::pi * Vector3d(unit(rng), unit(rng), unit(rng));
  c.body_acceleration = 0.075 * Vector3d(unit(rng), unit(rng), unit(rng));
  c.cycles = cycles(rng);
  return c;
}

// Property: with the body not turning the LVF acceleration is constant, so the exact integrator
// must match the closed form (homogeneous plus particular solution) everywhere. Tolerance, for up
// to 120,000 steps: 2e-15 of the largest component plus 1e-13 m (position) or 1e-15 m/s
// (velocity), a few ulps of the state; the errors seen are 1 to 2 ulps.
TEST(ExactIntegrator, MatchesTheClosedFormForRandomConstantAccelerations) {
  std::mt19937_64 rng(20240611);
  for (int trial = 0; trial < 40; ++trial) {
    const RandomCase c = random_case(rng);
    Omm omm(c.config);
    for (std::uint64_t i = 0; i < c.cycles; ++i)
      omm.major_cycle({c.body_acceleration, Vector3d::Zero()});
    const Vector3d lvf = omm::dcsinv(omm::detq(c.config.initial.euler)) * c.body_acceleration;
    const auto e = test::cw_closed_form(
        orbit_rate(c.config), static_cast<long double>(omm.time()),
        c.config.initial.position.cast<long double>(), c.config.initial.velocity.cast<long double>(),
        lvf.cast<long double>());
    const Vector3d p = e.position.cast<double>(), v = e.velocity.cast<double>();
    const auto& s = omm.state();
    EXPECT_LE((s.position - p).cwiseAbs().maxCoeff(), 1e-13 + 2e-15 * p.cwiseAbs().maxCoeff())
        << "trial " << trial;
    EXPECT_LE((s.velocity - v).cwiseAbs().maxCoeff(), 1e-15 + 2e-15 * v.cwiseAbs().maxCoeff())
        << "trial " << trial;
  }
}

// A turning body: the acceleration turns with it, and the exact integrator holds each minor
// step's mean. Against RK4 (1 ms steps, long double) on the continuously turning acceleration:
// holding the mean makes each step's velocity change exact to first order, and leaves a position
// error that sums to h^2/12 times the change of the LVF acceleration, at most h^2/12 * 2|a|
// (1.7e-6 m seen, 2.2e-6 m bound); velocity errors are smaller by a step (4e-9 m/s seen).
TEST(ExactIntegrator, TurningBodyAgainstRk4) {
  MainframeConfig config = config_for(Integrator::exact);
  config.initial.euler = {0.2, -0.3, 0.4};
  config.initial.velocity = {0.01, -0.02, 0.03};
  const BodyDemand demand{{0.075, -0.075, 0.075}, {0.52359878, 0.0, -0.52359878}};
  const int cycles = 200;  // 20 s
  Omm omm(config);
  for (int i = 0; i < cycles; ++i) omm.major_cycle(demand);

  const long double w = orbit_rate(config);
  const Eigen::Matrix3d r0 = omm::dcsinv(omm::detq(config.initial.euler));
  auto acceleration = [&](long double t) -> Vec3L {
    const Vector3d rate = demand.rate;
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(rate.norm() * static_cast<double>(t), rate.normalized())
            .toRotationMatrix();
    return (r0 * turn * demand.acceleration).cast<long double>();
  };
  auto derivative = [&](long double t, const Vec3L& p, const Vec3L& v) {
    const Vec3L a = acceleration(t);
    return Vec3L(a.x() - 2 * w * v.z(), a.y() - w * w * p.y(), a.z() + 2 * w * v.x() + 3 * w * w * p.z());
  };
  Vec3L p = config.initial.position.cast<long double>(), v = config.initial.velocity.cast<long double>();
  const long double h = 1e-3L;
  for (int i = 0; i < cycles * 100; ++i) {
    const long double t = i * h;
    const Vec3L k1v = derivative(t, p, v), k1p = v;
    const Vec3L k2v = derivative(t + h / 2, p + h / 2 * k1p, v + h / 2 * k1v), k2p = v + h / 2 * k1v;
    const Vec3L k3v = derivative(t + h / 2, p + h / 2 * k2p, v + h / 2 * k2v), k3p = v + h / 2 * k2v;
    const Vec3L k4v = derivative(t + h, p + h * k3p, v + h * k3v), k4p = v + h * k3v;
    p += h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
    v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  const double step = omm.minor_step();
  EXPECT_LT((omm.state().position - p.cast<double>()).cwiseAbs().maxCoeff(),
            step * step / 12 * 2 * demand.acceleration.norm());
  EXPECT_LT((omm.state().velocity - v.cast<double>()).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(ExactIntegrator, TurnsByTheExponentialMap) {
  MainframeConfig config = config_for(Integrator::exact);
  config.initial.euler = {0.2, -0.3, 0.4};
  const Vector3d rate(0.3, -0.2, 0.52359878);
  Omm omm(config);
  for (int i = 0; i < 1000; ++i) omm.major_cycle({Vector3d::Zero(), rate});
  const Vector4d expected =
      omm::updq(omm::detq(config.initial.euler), omm::rotation_quaternion(rate, omm.time()));
  EXPECT_LT((omm.state().quaternion - expected).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_NEAR(omm.state().quaternion.norm(), 1.0, 1e-15);
}

// Table 2-4's run without the listing's lags: the closed form from rest.
TEST(ExactIntegrator, ConstantAccelerationFromRest) {
  MainframeConfig config = config_for(Integrator::exact);
  config.model.acceleration = {0.025, 0.075, 0.075};
  Omm omm(config);
  const BodyDemand demand = decode(test::word("100000000000"), config.model);
  for (int i = 0; i < 40; ++i) omm.major_cycle(demand);
  const auto e = test::cw_closed_form(orbit_rate(config), 4.0L, Vec3L::Zero(), Vec3L::Zero(),
                                      Vec3L(0.025L, 0, 0));
  EXPECT_LT((omm.state().position - e.position.cast<double>()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((omm.state().velocity - e.velocity.cast<double>()).cwiseAbs().maxCoeff(), 1e-15);
  // §2.6's Newton estimate "Xdot = 0.1 meter/sec", less 1.5e-6 m/s that the Z coupling takes.
  EXPECT_NEAR(omm.state().velocity.x(), 0.1, 2e-6);
}

// --- both integrators ------------------------------------------------------------------------

TEST(Omm, InitialStateIsInitconWithDetqsQuaternion) {
  for (const Integrator integrator : both) {
    MainframeConfig config = config_for(integrator);
    config.initial.position = {1.0, 2.0, 3.0};
    config.initial.velocity = {0.1, 0.2, 0.3};
    config.initial.euler = {0.3, -0.5, 1.1};
    const Omm omm(config);
    const auto& s = omm.state();
    EXPECT_EQ(s.position, config.initial.position);
    EXPECT_EQ(s.velocity, config.initial.velocity);
    EXPECT_EQ(s.angular_momentum, Vector3d::Zero());
    EXPECT_EQ(s.quaternion, omm::detq(config.initial.euler));
    EXPECT_EQ(s.mass, 3282.75);
    EXPECT_EQ(omm.time(), 0.0);
    EXPECT_EQ(omm.euler(), config.initial.euler);
  }
}

// STATE: L = C^-1 (I w). Yawed 90 degrees and rolling about body 1, L lies along LVF +Y.
TEST(Omm, AngularMomentumIsTheBodyMomentumInTheLvf) {
  for (const Integrator integrator : both) {
    MainframeConfig config = config_for(integrator);
    config.initial.euler = {0.0, 0.0, std::numbers::pi / 2};
    Omm omm(config);
    const BodyDemand demand = decode(test::word("000000100000"), config.model);  // + roll
    omm.major_cycle(demand);
    const double l = 7048.37 * 0.52359878;
    EXPECT_LT((omm.state().angular_momentum - Vector3d(0.0, l, 0.0)).norm(), 1e-9 * l);
    omm.major_cycle(BodyDemand{});
    EXPECT_EQ(omm.state().angular_momentum, Vector3d::Zero());
    EXPECT_EQ(omm.state().to_array()[13], 3282.75);
  }
}

// The acceleration is applied along the body axes: yawed 90 degrees, +1 thrust moves the OMV
// along LVF +Y.
TEST(Omm, AccelerationFollowsTheAttitude) {
  for (const Integrator integrator : both) {
    MainframeConfig config = config_for(integrator);
    config.initial.euler = {0.0, 0.0, std::numbers::pi / 2};
    config.orbit_rate = 0.0;
    Omm omm(config);
    const BodyDemand demand = decode(test::word("100000000000"), config.model);
    for (int i = 0; i < 10; ++i) omm.major_cycle(demand);
    const auto& v = omm.state().velocity;
    EXPECT_NEAR(v.y(), 0.075, 0.075 * 0.02) << static_cast<int>(integrator);  // report lags 1.5 H
    EXPECT_NEAR(v.x(), 0.0, 1e-15);
    EXPECT_NEAR(v.z(), 0.0, 1e-15);
  }
}

// At zero orbit rate (which INNIT cannot start: it divides by W) both coast in a straight line.
TEST(Omm, ZeroOrbitRateIsFreeFlight) {
  for (const Integrator integrator : both) {
    MainframeConfig config = config_for(integrator);
    config.orbit_rate = 0.0;
    config.initial.position = {1.0, -2.0, 3.0};
    config.initial.velocity = {0.05, 0.01, -0.02};
    config.report_emulation.single_precision_minor_step = false;
    Omm omm(config);
    for (int i = 0; i < 1000; ++i) omm.major_cycle(BodyDemand{});
    const Vector3d expected = config.initial.position + 100.0 * config.initial.velocity;
    EXPECT_LT((omm.state().position - expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(omm.state().velocity, config.initial.velocity);
  }
}

// The report integrator turns by DETQ of W H each minor step, H single precision.
TEST(ReportIntegrator, TurnsByDetqOfTheSinglePrecisionStep) {
  MainframeConfig config = config_for(Integrator::report);
  Omm omm(config);
  EXPECT_EQ(omm.minor_step(), static_cast<double>(0.01f));
  const BodyDemand demand = decode(test::word("000000000010"), config.model);  // + yaw
  for (int i = 0; i < 20; ++i) omm.major_cycle(demand);
  const double angle = 0.52359878 * static_cast<double>(0.01f) * 200;
  EXPECT_LT((omm.state().quaternion - axis_quaternion(2, angle)).cwiseAbs().maxCoeff(), 1e-14);
}

// The listing's AA(3,10) stops at N = 10; the three-deep history runs any N, and the method stays
// third order: 10 minutes of Table 2-3's coast (H in double) against the closed form.
TEST(ReportIntegrator, RunsAnyNumberOfMinorSteps) {
  for (const int n : {1, 2, 3, 20, 100}) {
    MainframeConfig config = config_for(Integrator::report);
    config.model.minor_steps = n;
    config.orbit_rate = 0.001183776;
    config.initial.velocity = {0.05, 0.0, 0.0};
    config.report_emulation.single_precision_minor_step = false;
    Omm omm(config);
    for (int i = 0; i < 6000; ++i) omm.major_cycle(BodyDemand{});
    const auto e = test::cw_closed_form(0.001183776L, 600.0L, Vec3L::Zero(), Vec3L(0.05L, 0, 0));
    EXPECT_LT((omm.state().position - e.position.cast<double>()).cwiseAbs().maxCoeff(), 1e-8) << n;
  }
}

// MOTION's E: rate times H summed per minor step, less 2 * (355/113 in REAL*4) past that; the
// exact integrator keeps the same books with rate times the cycle and 2 pi.
TEST(Omm, EulerBookkeeping) {
  const double listing_two_pi = 2.0 * static_cast<double>(355.0f / 113.0f);
  for (const Integrator integrator : both) {
    MainframeConfig config = config_for(integrator);
    Omm omm(config);
    const BodyDemand demand = decode(test::word("000000100101"), config.model);  // +roll -pitch -yaw
    for (int i = 0; i < 130; ++i) omm.major_cycle(demand);
    const double h = omm.minor_step();
    const double two_pi = integrator == Integrator::report ? listing_two_pi : 2 * std::numbers::pi;
    const double turned = 0.52359878 * h * 1300;
    EXPECT_NEAR(omm.euler()[0], turned - two_pi, 1e-12) << static_cast<int>(integrator);
    EXPECT_NEAR(omm.euler()[1], -turned, 1e-12);
    EXPECT_NEAR(omm.euler()[2], -turned, 1e-12);
  }
}

TEST(Omm, TimeCountsMajorCycles) {
  MainframeConfig config = config_for(Integrator::exact);
  config.model.major_cycle = 0.25;
  Omm omm(config);
  for (int i = 0; i < 7; ++i) omm.major_cycle(BodyDemand{});
  EXPECT_EQ(omm.cycles(), 7u);
  EXPECT_EQ(omm.time(), 1.75);
  EXPECT_EQ(omm.minor_step(), 0.025);
  EXPECT_EQ(omm.orbit_rate(), orbit_rate(config));
}

TEST(Omm, MovedFromKeepsRunningInItsNewHome) {
  Omm a(config_for(Integrator::report));
  a.major_cycle(decode(test::word("100000000000"), ModelParameters{}));
  Omm b(std::move(a));
  b.major_cycle(BodyDemand{});
  EXPECT_EQ(b.cycles(), 2u);
  a = std::move(b);
  EXPECT_EQ(a.cycles(), 2u);
}

TEST(Omm, RejectsAModelItCannotRun) {
  for (const Integrator integrator : both) {
    MainframeConfig no_steps = config_for(integrator);
    no_steps.model.minor_steps = 0;
    EXPECT_THROW(Omm{no_steps}, std::invalid_argument);
    MainframeConfig no_cycle = config_for(integrator);
    no_cycle.model.major_cycle = 0.0;
    EXPECT_THROW(Omm{no_cycle}, std::invalid_argument);
    MainframeConfig bad_rate = config_for(integrator);
    bad_rate.orbit_rate = -1e-3;
    EXPECT_THROW(Omm{bad_rate}, std::invalid_argument);
    bad_rate.orbit_rate = std::nan("");
    EXPECT_THROW(Omm{bad_rate}, std::invalid_argument);
  }
}

}  // namespace
}  // namespace flatfloor::mainframe
