#include "flatfloor/onboard/frames.hpp"

#include <cmath>
#include <numbers>

namespace flatfloor::onboard {

Eigen::Vector2d floor_to_body(const Eigen::Vector2d& floor, double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  return {floor.x() * c + floor.y() * s, -floor.x() * s + floor.y() * c};
}

Eigen::Vector2d body_to_floor(const Eigen::Vector2d& body, double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  return {body.x() * c - body.y() * s, body.x() * s + body.y() * c};
}

double wrap_angle(double angle) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  const double wrapped = std::remainder(angle, two_pi);  // [-pi, pi]
  return wrapped <= -std::numbers::pi ? wrapped + two_pi : wrapped;
}

}  // namespace flatfloor::onboard
