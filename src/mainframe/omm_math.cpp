#include "flatfloor/mainframe/omm_math.hpp"

#include <cmath>
#include <stdexcept>

namespace flatfloor::mainframe::omm {

namespace {

using Matrix9d = Eigen::Matrix<double, 9, 9>;

// sin(x) / x, 1 at 0.
double sinc(double x) { return x == 0.0 ? 1.0 : std::sin(x) / x; }

// (x - sin x) / x^3, by its series where the difference would cancel.
double one_minus_sinc_over_x2(double x) {
  if (std::abs(x) < 0.1) {
    const double x2 = x * x;
    return 1.0 / 6.0 - x2 / 120.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (1.0 - x2 / 110.0)));
  }
  return (x - std::sin(x)) / (x * x * x);
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& w) {
  Eigen::Matrix3d k;
  k << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return k;
}

// exp(m) - I, without ever forming exp(m): Taylor series on m / 2^s, then s doublings by
// exp(2x) - I = 2 (exp(x) - I) + (exp(x) - I)^2. Every term stays relative to the small result, so
// the entries near zero keep full precision (docs/omm-svx.md, "exact").
Matrix9d expm1(const Matrix9d& m) {
  const double norm = m.cwiseAbs().colwise().sum().maxCoeff();
  // The config bounds keep |m| small; a non-finite norm would never halve below 1/16.
  if (!std::isfinite(norm))
    throw std::invalid_argument("CW discretisation: the system matrix is not finite");
  int s = 0;
  while (std::ldexp(norm, -s) > 1.0 / 16.0) ++s;
  const Matrix9d a = std::ldexp(1.0, -s) * m;
  // ||a|| <= 1/16: the last term left out is below 1e-26 of the first.
  constexpr int terms = 14;
  Matrix9d p = Matrix9d::Identity();
  for (int k = terms; k >= 2; --k) p = Matrix9d::Identity() + a * p / static_cast<double>(k);
  Matrix9d d = a * p;
  for (int i = 0; i < s; ++i) d = 2.0 * d + d * d;
  return d;
}

}  // namespace

Matrix6d cw_system(double omega) {
  Matrix6d a = Matrix6d::Zero();
  a.block<3, 3>(0, 3).setIdentity();
  a(3, 5) = -2.0 * omega;          // Xddot = Ax - 2 w Zdot
  a(4, 1) = -omega * omega;        // Yddot = Ay - w^2 Y
  a(5, 3) = 2.0 * omega;           // Zddot = Az + 2 w Xdot + 3 w^2 Z
  a(5, 2) = 3.0 * omega * omega;
  return a;
}

CwDiscretisation cw_discretisation(double omega, double h) {
  // The input held constant over the step is one more state with zero derivative.
  Matrix9d m = Matrix9d::Zero();
  m.block<6, 6>(0, 0) = cw_system(omega);
  m.block<3, 3>(3, 6).setIdentity();
  const Matrix9d d = expm1(h * m);
  return {d.block<6, 6>(0, 0), d.block<6, 3>(0, 6)};
}

Eigen::Vector4d rotation_quaternion(const Eigen::Vector3d& w, double h) {
  const double half = 0.5 * w.norm() * h;
  const Eigen::Vector3d v = 0.5 * h * sinc(half) * w;
  return {v.x(), v.y(), v.z(), std::cos(half)};
}

Eigen::Matrix3d mean_rotation(const Eigen::Vector3d& w, double h) {
  // (1/h) ∫0^h (I + sin(|w|s)/|w| K + (1 - cos(|w|s))/|w|^2 K^2) ds, K = [w×], theta = |w| h.
  const double theta = w.norm() * h;
  const double s = sinc(0.5 * theta);
  const double c1 = 0.5 * h * s * s;  // (1 - cos theta) / (|w|^2 h)
  const double c2 = h * h * one_minus_sinc_over_x2(theta);
  const Eigen::Matrix3d k = cross_matrix(w);
  return Eigen::Matrix3d::Identity() + c1 * k + c2 * k * k;
}

}  // namespace flatfloor::mainframe::omm
