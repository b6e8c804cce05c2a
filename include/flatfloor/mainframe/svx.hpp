#pragma once
// SVX, the state vector transformation (report ch. 3, Appendix 6): state vector -> command string.
// The command is in engineering units; scaling to 16-bit words (the listing's JFIX and UL = UA =
// 10^4) is the link codec's job, not SVX's. Equations, frames and choices: docs/omm-svx.md.

#include <Eigen/Core>

#include "flatfloor/command.hpp"
#include "flatfloor/mainframe/config.hpp"
#include "flatfloor/mainframe/state_vector.hpp"

namespace flatfloor::mainframe {

// Roll, pitch and yaw as QTRPY (Appendix 6, lines 472-505) takes them from q = (q1, q2, q3, q4):
// the Euler axis q_vec / |q_vec| times the angle 2 acos(q4). Components of the rotation vector,
// not Euler angles; each lies in [-2 pi, 2 pi]. q is not normalised (ch. 3.5).
struct RollPitchYaw {
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
};
RollPitchYaw qtrpy(const Eigen::Vector4d& q);

// DIRCOS (Appendix 6, lines 396-437): the direction cosine matrix A taking LVF vectors into the
// OMV body frame, L_B = A L.
Eigen::Matrix3d dircos(const Eigen::Vector4d& q);

class Svx {
 public:
  // Throws std::invalid_argument if a length is not finite or a principal moment is not a finite
  // positive number (SVX divides by it).
  explicit Svx(const SvxParameters& params);

  // mode 1: position control (rad, m); 0: rate control (rad/s, m/s); anything else is taken as
  // position control, as the listing does (lines 164 and 212-218). Throws std::invalid_argument if
  // an element of the state is NaN or infinite.
  Command operator()(const StateVector& state, int mode) const;

  // E of ch. 3.5: the mock-up's position in floor coordinates when the OMV is at the LVF origin.
  const Eigen::Vector3d& e() const { return e_; }

 private:
  Command position_command(const StateVector& state) const;
  Command rate_command(const StateVector& state) const;

  SvxParameters params_;
  Eigen::Vector3d e_;               // (c + l, a, h): the listing zeroes X0 (line 92)
  Eigen::Vector3d inertia_inverse_;  // IINV after lines 102-104
};

}  // namespace flatfloor::mainframe
