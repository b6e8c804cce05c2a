#include "flatfloor/mainframe/svx.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace flatfloor::mainframe {
namespace {

// QTRPY's test for a zero Euler axis (Appendix 6, line 485).
constexpr double kZeroAxis = 1.0e-20;

void require_finite(double value, const std::string& what) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument("SVX: " + what + " is " + std::to_string(value) +
                                "; expected a finite number");
  }
}

void require_finite_state(const StateVector& state) {
  const auto s = state.to_array();
  for (std::size_t k = 0; k < s.size(); ++k) {
    require_finite(s[k], "state vector element S(" + std::to_string(k + 1) + ")");
  }
}

}  // namespace

RollPitchYaw qtrpy(const Eigen::Vector4d& q) {
  const Eigen::Vector3d q_vec = q.head<3>();
  const double m = q_vec.norm();
  const Eigen::Vector3d axis = m <= kZeroAxis ? Eigen::Vector3d::Zero() : Eigen::Vector3d(q_vec / m);
  // q is never normalised (ch. 3.5), so drift can push q4 just past +/-1, where the listing's
  // DACOS would fail; the clamp keeps such a q at the nearest valid angle instead.
  const double theta = 2.0 * std::acos(std::clamp(q[3], -1.0, 1.0));
  return {axis.x() * theta, axis.y() * theta, axis.z() * theta};
}

Eigen::Matrix3d dircos(const Eigen::Vector4d& q) {
  const double q1 = q[0];
  const double q2 = q[1];
  const double q3 = q[2];
  const double q4 = q[3];
  Eigen::Matrix3d a;
  // Element (2,3) is 2(q2 q3 + q1 q4) as DIRCOS computes it (lines 425-433), not the text's
  // 2(q2 q3 + q3 q4) (report line 837), which would make A non-orthogonal.
  a << q4 * q4 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 + q3 * q4), 2.0 * (q1 * q3 - q2 * q4),
      2.0 * (q1 * q2 - q3 * q4), q4 * q4 - q1 * q1 + q2 * q2 - q3 * q3, 2.0 * (q2 * q3 + q1 * q4),
      2.0 * (q1 * q3 + q2 * q4), 2.0 * (q2 * q3 - q1 * q4), q4 * q4 - q1 * q1 - q2 * q2 + q3 * q3;
  return a;
}

Svx::Svx(const SvxParameters& params) : params_(params) {
  require_finite(params.c, "SVXINT CC (c)");
  require_finite(params.l, "SVXINT LL (l)");
  require_finite(params.a, "SVXINT AA (a)");
  require_finite(params.h, "SVXINT HH (h)");
  for (int k = 0; k < 3; ++k) {
    const double moment = params.inertia[k];
    if (!std::isfinite(moment) || moment <= 0.0) {
      throw std::invalid_argument("SVX: SVXINT IINV(" + std::to_string(k + 1) + ") is " +
                                  std::to_string(moment) +
                                  "; expected a positive principal moment of inertia in kg m^2");
    }
  }
  // The listing does this on its first call (lines 88-122); with X0 zeroed (line 92) none of it
  // depends on the state, so doing it here gives the same commands from the first call on.
  e_ = {params.c + params.l, params.a, params.h};
  inertia_inverse_ = params.inertia.cwiseInverse();
}

Command Svx::operator()(const StateVector& state, int mode) const {
  require_finite_state(state);
  const Command cmd = mode == static_cast<int>(CommandMode::rate) ? rate_command(state)
                                                                  : position_command(state);
  // A finite state can still give a non-finite command (a far from unit quaternion in rate
  // mode); no such value may reach the link.
  const std::pair<const char*, double> words[] = {{"yaw", cmd.yaw},     {"X", cmd.x},
                                                  {"Y", cmd.y},         {"Z", cmd.z},
                                                  {"pitch", cmd.pitch}, {"roll", cmd.roll}};
  for (const auto& [name, value] : words) require_finite(value, std::string("command ") + name);
  return cmd;
}

Command Svx::position_command(const StateVector& state) const {
  const RollPitchYaw rpy = qtrpy(state.quaternion);
  // UPDPOS: XHOLD is a copy of X, not a running sum, so X is the OMV's position since the start.
  const Eigen::Vector3d xm = state.position + e_;
  const double reach = params_.c + params_.l * std::cos(rpy.pitch);  // QQ: pivot to TOM-B centre
  Command cmd;
  cmd.mode = CommandMode::position;
  cmd.roll = rpy.roll;
  cmd.pitch = rpy.pitch;
  cmd.yaw = rpy.yaw;
  cmd.x = xm.x() - reach * std::cos(rpy.yaw);
  cmd.y = xm.y() - reach * std::sin(rpy.yaw);
  cmd.z = xm.z() - params_.l * std::sin(rpy.pitch);
  return cmd;
}

Command Svx::rate_command(const StateVector& state) const {
  const RollPitchYaw rpy = qtrpy(state.quaternion);
  const Eigen::Vector3d w_b =
      inertia_inverse_.cwiseProduct(dircos(state.quaternion) * state.angular_momentum);
  const double roll_rate = w_b.x();
  const double pitch_rate = w_b.y();
  const double yaw_rate = w_b.z();
  // Equation [IV]: the time derivative of the position command, with the body rates standing in
  // for the rates of pitch and yaw (exact for a rotation about one body axis).
  const double q1 = params_.l * std::sin(rpy.pitch) * pitch_rate;
  const double q2 = (params_.c + params_.l * std::cos(rpy.pitch)) * yaw_rate;
  const double sy = std::sin(rpy.yaw);
  const double cy = std::cos(rpy.yaw);
  Command cmd;
  cmd.mode = CommandMode::rate;
  cmd.roll = roll_rate;
  cmd.pitch = pitch_rate;
  cmd.yaw = yaw_rate;
  cmd.x = state.velocity.x() + q1 * cy + q2 * sy;
  cmd.y = state.velocity.y() + q1 * sy - q2 * cy;
  cmd.z = state.velocity.z() - params_.l * std::cos(rpy.pitch) * pitch_rate;
  return cmd;
}

}  // namespace flatfloor::mainframe
