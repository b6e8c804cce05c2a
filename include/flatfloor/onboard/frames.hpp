#pragma once
// Floor and body frames of TOM-B (FTB/BTF, listing lines 7211-7238) and the continuous axes.

#include <Eigen/Core>

namespace flatfloor::onboard {

// FTB: a floor-frame vector in TOM-B's body frame, the body turned `theta` rad from the floor.
Eigen::Vector2d floor_to_body(const Eigen::Vector2d& floor, double theta);

// BTF: the inverse rotation.
Eigen::Vector2d body_to_floor(const Eigen::Vector2d& body, double theta);

// An angle in (-pi, pi]: yaw and roll are continuous (ch. 1, line 237), so the controller takes
// the short way round.
double wrap_angle(double angle);

}  // namespace flatfloor::onboard
