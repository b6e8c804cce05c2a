#pragma once
// OMM, the OMV mathematical model (report ch. 2, Appendix 4): Clohessy-Wiltshire relative motion in
// the LVF and quaternion attitude, advanced one major cycle at a time (docs/omm-svx.md).

#include "flatfloor/mainframe/config.hpp"
#include "flatfloor/mainframe/hand_controller.hpp"
#include "flatfloor/mainframe/state_vector.hpp"

#include <cstdint>
#include <memory>

namespace flatfloor::mainframe {

class Omm {
 public:
  // The initial state from config.initial (INITCON: position, velocity, and the quaternion of the
  // Euler angles by DETQ); the integrator from config.integrator; the orbit rate from
  // orbit_rate(config). Throws std::invalid_argument for a model it cannot run (minor_steps < 1,
  // a major cycle that is not > 0, an orbit rate that is negative or not finite).
  explicit Omm(const MainframeConfig& config);
  ~Omm();
  Omm(Omm&&) noexcept;
  Omm& operator=(Omm&&) noexcept;

  // One major cycle with the demand held constant over its N minor steps. Does not allocate.
  void major_cycle(const BodyDemand& demand);

  // STATE (lost in the OCR, rebuilt from §2.4): position and velocity (LVF), angular momentum
  // C^-1 I w (LVF) for the rate w of the last major cycle (zero before the first), quaternion,
  // mass.
  const StateVector& state() const;
  double time() const;  // s since the start: major cycles run times the major cycle
  std::uint64_t cycles() const;

  // MOTION's bookkeeping E (listing line 4141): each body rate times the time it was applied,
  // about axes 1, 2, 3, less 2 pi when it passes 2 pi. It is what OUTPUT prints as "E" and MATCH
  // copies into EUL; it is not an Euler-angle decomposition of the quaternion.
  const Eigen::Vector3d& euler() const;

  double orbit_rate() const;  // rad/s, as used
  double minor_step() const;  // s, as used: H, REAL*4-rounded under the report emulation

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flatfloor::mainframe
