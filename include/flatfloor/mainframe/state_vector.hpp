#pragma once
// The 14-element state vector S of report §2.4 / ch. 3.1: what OMM hands to SVX every major cycle.

#include <Eigen/Core>
#include <array>
#include <cstddef>

namespace flatfloor::mainframe {

struct StateVector {
  static constexpr std::size_t size = 14;

  Eigen::Vector3d position = Eigen::Vector3d::Zero();          // S(1..3), m, LVF
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // S(4..6), m/s, LVF
  Eigen::Vector3d angular_momentum = Eigen::Vector3d::Zero();  // S(7..9), kg m^2/s, LVF
  Eigen::Vector4d quaternion{0.0, 0.0, 0.0, 1.0};              // S(10..13): q1..q3 vector, q4 scalar
  double mass = 0.0;                                           // S(14), kg

  // S(1)..S(14) in the report's order.
  std::array<double, size> to_array() const {
    return {position.x(),         position.y(),         position.z(),
            velocity.x(),         velocity.y(),         velocity.z(),
            angular_momentum.x(), angular_momentum.y(), angular_momentum.z(),
            quaternion[0],        quaternion[1],        quaternion[2],
            quaternion[3],        mass};
  }

  static StateVector from_array(const std::array<double, size>& s) {
    StateVector v;
    v.position = {s[0], s[1], s[2]};
    v.velocity = {s[3], s[4], s[5]};
    v.angular_momentum = {s[6], s[7], s[8]};
    v.quaternion = {s[9], s[10], s[11], s[12]};
    v.mass = s[13];
    return v;
  }
};

}  // namespace flatfloor::mainframe
