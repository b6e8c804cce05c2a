#pragma once
// A vehicle with round numbers, so that the tests' expectations can be worked out by hand:
// 100 kg, 10 N thrusters, 2 per side, a 1 s major cycle, 100 counts per cycle.

#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard::testing {

inline VehicleConfig simple_vehicle() {
  VehicleConfig c;
  c.mass = 100.0;
  c.major_cycle = 1.0;
  c.jzz = 50.0;
  c.thrust = 10.0;
  c.lx = 0.5;
  c.ly = 1.0;
  c.nthrx = 2;
  c.nthry = 2;
  c.sclx = 100.0;
  c.scly = 100.0;
  c.frtblx = {1, 2, 3, 4, 5, 6, 7, 8};
  c.frtbly = {9, 10, 11, 12, 13, 14, 15, 16};
  c.mtrpcl = {1e-3, 1e-3, 1e-3};
  c.daccal = {100.0, 200.0, 200.0};
  c.z_limit = 0.5;
  c.control_law = ControlLaw::report;  // the hand-worked cases are ch. 4.1's G
  c.epsl = 0.005;                      // the hand-worked deadband cases use 5 mm
  return c;
}

}  // namespace flatfloor::onboard::testing
