#include "device_factory.hpp"

#include <chrono>
#include <stdexcept>

#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/drivers/device_network.hpp"
#include "flatfloor/onboard/periodic_loop.hpp"

namespace flatfloor::onboard {
namespace {

class CanDeviceSet final : public DeviceSet {
 public:
  CanDeviceSet(const std::string& interface, const VehicleConfig& vehicle)
      : bus_(interface),
        network_(bus_, network_config(vehicle), [this] { return clock_.now(); }),
        // The nodes answer SYNC within a few CAN frame times; a tenth of the major cycle leaves
        // the rest of it to the down counters, which count from the load.
        collect_budget_(std::chrono::duration_cast<std::chrono::milliseconds>(
            std::chrono::duration<double>(vehicle.major_cycle / 10.0))) {}

  Devices& devices() override { return network_.devices(); }
  // A reading still missing at the budget's end is the executive's not ready (FLAG 1).
  void begin_cycle() override {
    network_.sync();
    network_.collect(collect_budget_);
  }

 private:
  static drivers::NetworkConfig network_config(const VehicleConfig& vehicle) {
    drivers::NetworkConfig c;
    c.motors = vehicle.dof > 3;
    c.inertial = vehicle.rate_source == RateSource::inertial;
    // The watchdog runs only at collect, once a major cycle: a heartbeat a cycle makes
    // heartbeat_tolerance 2.5 mean "lost at the third collect without one". The nodes must be
    // configured with the same period (flatfloor-can-devices node --heartbeat-ms: 100 by default,
    // as the default major cycle).
    c.heartbeat_period = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(vehicle.major_cycle));
    return c;
  }

  MonotonicClock clock_;
  can::SocketCanBus bus_;
  drivers::DeviceNetwork network_;
  std::chrono::milliseconds collect_budget_;
};

}  // namespace

std::unique_ptr<DeviceSet> make_devices(const std::string& kind, const std::string& interface,
                                        const VehicleConfig& vehicle) {
  if (kind == "can") return std::make_unique<CanDeviceSet>(interface, vehicle);
  throw std::runtime_error("--devices " + kind + ": unknown device set (expected can)");
}

}  // namespace flatfloor::onboard
