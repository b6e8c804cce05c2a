#pragma once
// The executive's device interfaces (include/flatfloor/onboard/devices.hpp) over the plant, in
// the same process: the ros2_control-style boundary, so the executive cannot tell this from the
// CAN nodes or the hardware. Without a sensor model each reading is the plant's true value in the
// raw units that the vehicle config's calibrations (NAVCAL/NAVOFF, MTRPCL/MTRPOF, SNRC/SNRB) turn
// back into SI; with one, the gyro, accelerometers and navigation read what it says (raw counts,
// as the CAN nodes carry them), the resolvers stay ideal.

#include <cstddef>
#include <cstdint>

#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"
#include "flatfloor/plant/dynamics.hpp"
#include "flatfloor/plant/sensors.hpp"

namespace flatfloor::plant {

class InProcessDevices {
 public:
  // `calibration` is the vehicle config the executive runs with; its major cycle must be a whole
  // number of the plant's counter ticks. Throws std::invalid_argument otherwise, or if a
  // calibration scale is zero. `inertial_samples`: per channel per major cycle (1..16).
  // `sensors`, if given, must outlive this.
  InProcessDevices(Dynamics& plant, const onboard::VehicleConfig& calibration,
                   std::size_t inertial_samples = 6, Sensors* sensors = nullptr);
  InProcessDevices(const InProcessDevices&) = delete;
  InProcessDevices& operator=(const InProcessDevices&) = delete;

  onboard::Devices& devices() { return devices_; }

  // Lockstep: the plant runs one major cycle, the inertial sampler collecting as it goes.
  void run_major_cycle();

 private:
  class Counters : public onboard::DownCounters {
   public:
    explicit Counters(Dynamics& plant) : plant_(plant) {}
    onboard::DeviceStatus load(const onboard::JetBuffer& counts) override;
    onboard::DeviceStatus all_off() override;
    onboard::DeviceStatus read_back(onboard::JetBuffer& remaining) override;

   private:
    Dynamics& plant_;
  };
  class Dacs : public onboard::Dacs {
   public:
    explicit Dacs(Dynamics& plant) : plant_(plant) {}
    onboard::DeviceStatus set(const onboard::DacCounts& counts) override;
    onboard::DeviceStatus read_back(onboard::DacCounts& counts) override;

   private:
    Dynamics& plant_;
  };
  class Resolvers : public onboard::Resolvers {
   public:
    Resolvers(const Dynamics& plant, const onboard::VehicleConfig& c) : plant_(plant), c_(c) {}
    onboard::DeviceStatus read(onboard::ResolverCounts& counts) override;

   private:
    const Dynamics& plant_;
    const onboard::VehicleConfig& c_;
  };
  class Inertial : public onboard::InertialSampler {
   public:
    onboard::DeviceStatus read(onboard::InertialSamples& samples) override;
    onboard::InertialSamples last;
  };
  class Navigation : public onboard::Navigation {
   public:
    onboard::DeviceStatus read(onboard::NavigationFix& fix) override;
    onboard::NavigationFix last;
  };

  // One sample of each inertial channel, raw, of what the sensors felt over `span`.
  void record_sample(std::size_t k, const SensedSpan& span);
  // The navigation fix of the base as it stands.
  void record_fix();

  Dynamics& plant_;
  onboard::VehicleConfig calibration_;
  std::size_t samples_;
  Sensors* sensors_;
  std::int64_t ticks_per_cycle_;
  Counters counters_{plant_};
  Dacs dacs_{plant_};
  Resolvers resolvers_{plant_, calibration_};
  Inertial inertial_;
  Navigation navigation_;
  onboard::Devices devices_{counters_, dacs_, resolvers_, inertial_, navigation_};
};

}  // namespace flatfloor::plant
