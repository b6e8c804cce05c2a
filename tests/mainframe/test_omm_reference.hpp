#pragma once
// Independent references for OMM's tests: the closed-form solution of the CW equations (eq. 8,
// §2.4) in long double, written from the standard Hill solution rather than from OMM's code, and
// the report-order hand word.

#include "flatfloor/mainframe/hand_controller.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace flatfloor::mainframe::test {

using Vec3L = Eigen::Matrix<long double, 3, 1>;

struct CwPoint {
  Vec3L position;  // X, Y, Z
  Vec3L velocity;
};

// The state at t of Xdd = Ax - 2w Zd, Ydd = Ay - w^2 Y, Zdd = Az + 2w Xd + 3w^2 Z from x0, v0 at
// 0, with the LVF acceleration a constant: the homogeneous solution of §2.6 (lines 598-608, with
// the factor 2 on V3 in X(t) that INNIT has and the OCR lost) plus the particular solution from
// rest. w > 0.
inline CwPoint cw_closed_form(long double w, long double t, const Vec3L& x0, const Vec3L& v0,
                              const Vec3L& a = Vec3L::Zero()) {
  const long double wt = w * t, s = std::sin(wt), c = std::cos(wt);
  const long double half = std::sin(wt / 2), one_minus_c = 2 * half * half;
  const long double w2 = w * w;
  CwPoint r;
  r.position.x() = x0.x() + (4 * s - 3 * wt) / w * v0.x() + 6 * (s - wt) * x0.z() -
                   2 * one_minus_c / w * v0.z() + 2 * a.z() / w2 * (s - wt) +
                   a.x() / w2 * (4 * one_minus_c - 1.5L * wt * wt);
  r.position.y() = c * x0.y() + s / w * v0.y() + a.y() / w2 * one_minus_c;
  r.position.z() = 2 * one_minus_c / w * v0.x() + (4 - 3 * c) * x0.z() + s / w * v0.z() +
                   a.z() / w2 * one_minus_c + 2 * a.x() / w2 * (wt - s);
  r.velocity.x() = (4 * c - 3) * v0.x() - 6 * w * one_minus_c * x0.z() - 2 * s * v0.z() -
                   2 * a.z() / w * one_minus_c + a.x() / w * (4 * s - 3 * wt);
  r.velocity.y() = -w * s * x0.y() + c * v0.y() + a.y() / w * s;
  r.velocity.z() = 2 * s * v0.x() + 3 * w * s * x0.z() + c * v0.z() + a.z() / w * s +
                   2 * a.x() / w * one_minus_c;
  return r;
}

// A hand word written as in HNDSGL.DAT: character k (0-based) is Table 2-2's bit k + 1.
inline HandWord word(std::string_view bits) {
  HandWord w;
  for (std::size_t k = 0; k < bits.size(); ++k) w[k] = bits[k] == '1';
  return w;
}

// The printed value's last digit: our value rounded to 6 decimals, in units of 1e-6.
inline std::int64_t micro(double v) { return std::llround(v * 1e6); }

}  // namespace flatfloor::mainframe::test
