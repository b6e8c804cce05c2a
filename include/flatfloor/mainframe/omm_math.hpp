#pragma once
// OMM's building blocks (docs/omm-svx.md): the listing's attitude routines, in the listing's order of
// operations so that Integrator::report repeats its rounding, and the exact discretisation of the
// Clohessy-Wiltshire system used by Integrator::exact. Line numbers are those of the report's .txt.

#include <Eigen/Core>

#include <cmath>

namespace flatfloor::mainframe::omm {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// DETQ (line 3928): the quaternion (q1..q3 vector, q4 scalar) of the angles e = (roll about
// 1, pitch about 2, yaw about 3), "using expression given by Zack".
inline Eigen::Vector4d detq(const Eigen::Vector3d& e) {
  const double s1 = std::sin(e[0] / 2.0), c1 = std::cos(e[0] / 2.0);
  const double s2 = std::sin(e[1] / 2.0), c2 = std::cos(e[1] / 2.0);
  const double s3 = std::sin(e[2] / 2.0), c3 = std::cos(e[2] / 2.0);
  return {s1 * c3 * c2 + c1 * s3 * s2, s1 * s3 * c2 + c1 * c3 * s2, c1 * s3 * c2 - s1 * c3 * s2,
          c1 * c3 * c2 - s1 * s3 * s2};
}

// UPDQ (line 4795): q ⊗ qq, the Hamilton product; qq is a rotation relative to the body.
inline Eigen::Vector4d updq(const Eigen::Vector4d& q, const Eigen::Vector4d& qq) {
  return {q[0] * qq[3] + q[3] * qq[0] - q[2] * qq[1] + q[1] * qq[2],
          q[1] * qq[3] + q[2] * qq[0] + q[3] * qq[1] - q[0] * qq[2],
          q[2] * qq[3] - q[1] * qq[0] + q[0] * qq[1] + q[3] * qq[2],
          q[3] * qq[3] - q[0] * qq[0] - q[1] * qq[1] - q[2] * qq[2]};
}

// DCSINV (line 4876): C^-1, which takes body components to LVF components.
inline Eigen::Matrix3d dcsinv(const Eigen::Vector4d& q) {
  const double q11 = q[0] * q[0], q22 = q[1] * q[1], q33 = q[2] * q[2], q44 = q[3] * q[3];
  const double q12 = 2.0 * q[0] * q[1], q13 = 2.0 * q[0] * q[2], q23 = 2.0 * q[1] * q[2];
  const double q14 = 2.0 * q[0] * q[3], q24 = 2.0 * q[1] * q[3], q34 = 2.0 * q[2] * q[3];
  Eigen::Matrix3d c;
  c << q11 - q22 - q33 + q44, q12 - q34, q13 + q24,  //
      q12 + q34, -q11 + q22 - q33 + q44, q23 - q14,  //
      q13 - q24, q23 + q14, -q11 - q22 + q33 + q44;
  return c;
}

// DMUL (line 4748): c b, each row summed from the first column on as the listing does.
inline Eigen::Vector3d dmul(const Eigen::Matrix3d& c, const Eigen::Vector3d& b) {
  Eigen::Vector3d r;
  for (int i = 0; i < 3; ++i) r[i] = ((0.0 + c(i, 0) * b[0]) + c(i, 1) * b[1]) + c(i, 2) * b[2];
  return r;
}

// The CW system of eq. 8 (§2.4) for the state (X, Y, Z, Xdot, Ydot, Zdot), LVF.
Matrix6d cw_system(double omega);

// Exact discretisation over a step h with the LVF acceleration held constant over the step:
// z(t + h) = z(t) + delta z(t) + gamma A. delta is exp(cw_system h) - I, kept apart from I so
// that its rounding is relative to its own small entries.
struct CwDiscretisation {
  Matrix6d delta;
  Eigen::Matrix<double, 6, 3> gamma;
};
CwDiscretisation cw_discretisation(double omega, double h);

// The rotation by rate w (rad/s, body) over h, as a quaternion: exp(w h / 2).
Eigen::Vector4d rotation_quaternion(const Eigen::Vector3d& w, double h);

// (1/h) ∫0^h exp(s [w×]) ds: the mean over a step of the body-to-start-of-step rotation when the
// body turns at w. Times a body vector, it gives the vector's mean over the step.
Eigen::Matrix3d mean_rotation(const Eigen::Vector3d& w, double h);

}  // namespace flatfloor::mainframe::omm
