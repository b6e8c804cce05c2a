#pragma once
// The executive's narrow boundary to TOM-B's hardware (ros2_control style: read states, write
// commands, nothing else). The same executive runs against the CAN drivers, emulated nodes or the
// in-process fake of the unit tests. Readings are raw device units; the executive applies
// INITOM's calibrations (SNRC/SNRB, NAVCAL/NAVOFF, MTRPCL/MTRPOF, DACCAL/DACCOF).

#include <array>
#include <cstddef>
#include <cstdint>

#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

// The interrupt service's FLAG (WAIT, lines 6956-6965) as each device reports it.
enum class DeviceStatus { ok, not_ready, failure };

// JETBUF: one down-counter count per thruster channel (index = channel - 1).
using JetBuffer = std::array<std::uint16_t, jet_channel_count>;

// Thruster down counters: a loaded thruster fires until its counter reaches zero, on its own,
// while the processor carries on (ch. 4.3, line 1077).
class DownCounters {
 public:
  virtual ~DownCounters() = default;
  // LDCTR: loads the channels whose count is non-zero; zero entries are not sent (line 7692).
  virtual DeviceStatus load(const JetBuffer& counts) = 0;
  // Every counter to zero: every thruster off.
  virtual DeviceStatus all_off() = 0;
  // The counts still to run.
  virtual DeviceStatus read_back(JetBuffer& remaining) = 0;
};

// DACBUF: the motor-rate DACs of Z, pitch and roll, 12-bit bipolar.
using DacCounts = std::array<std::int16_t, motor_count>;
constexpr int dac_limit = 2047;

class Dacs {
 public:
  virtual ~Dacs() = default;
  virtual DeviceStatus set(const DacCounts& counts) = 0;  // MTRDRV
  virtual DeviceStatus read_back(DacCounts& counts) = 0;
};

// MTRBUF: resolver counts of Z, pitch and roll.
using ResolverCounts = std::array<std::int32_t, motor_count>;

class Resolvers {
 public:
  virtual ~Resolvers() = default;
  virtual DeviceStatus read(ResolverCounts& counts) = 0;
};

// GYRBUF: the samples of the last major cycle, evenly spaced, of the gyro (yaw rate) and the two
// accelerometers along body X and Y. The listing takes 6 per channel (GYRBUF(18)).
constexpr std::size_t max_inertial_samples = 16;
// GYRBUF(18)'s six per channel: what the sampler takes between two SYNCs at its nominal rate.
constexpr std::size_t gyrbuf_samples = 6;
struct InertialSamples {
  std::array<std::array<double, max_inertial_samples>, 3> channel{};  // gyro, accel x, accel y
  std::size_t count = 0;                                              // samples per channel
};

class InertialSampler {
 public:
  virtual ~InertialSampler() = default;
  virtual DeviceStatus read(InertialSamples& samples) = 0;
};

// NAVBUF: the navigation system's floor position and heading, raw units. The node reports a
// position, not ranges: solving for it belongs next to the reflectors.
struct NavigationFix {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
};

class Navigation {
 public:
  virtual ~Navigation() = default;
  virtual DeviceStatus read(NavigationFix& fix) = 0;
};

// Everything one major cycle talks to.
struct Devices {
  DownCounters& counters;
  Dacs& dacs;
  Resolvers& resolvers;
  InertialSampler& inertial;
  Navigation& navigation;
};

}  // namespace flatfloor::onboard
