#pragma once
// The device set flatfloor-onboard drives, chosen on the command line (--devices). There are no
// fakes on this path: the in-process fakes belong to the tests.

#include <memory>
#include <string>

#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/runner.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

class DeviceSet : public CycleStart {
 public:
  virtual ~DeviceSet() = default;
  virtual Devices& devices() = 0;
};

// "can": the CAN drivers (src/drivers, docs/can.md) on `interface`, the nodes present as the
// vehicle data says (motors with DOF > 3, the sampler with the inertial rate source). Throws
// std::runtime_error (std::system_error for the socket) saying why a set cannot be made.
std::unique_ptr<DeviceSet> make_devices(const std::string& kind, const std::string& interface,
                                        const VehicleConfig& vehicle);

}  // namespace flatfloor::onboard
