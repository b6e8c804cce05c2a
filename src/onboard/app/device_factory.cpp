#include "device_factory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <vector>

#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/drivers/device_network.hpp"
#ifdef FLATFLOOR_SIM_BUS
#include "flatfloor/can/open_bus.hpp"
#endif

namespace flatfloor::onboard {
namespace {

std::unique_ptr<can::Bus> open_device_bus(const std::string& interface) {
#ifdef FLATFLOOR_SIM_BUS
  return can::open_bus(interface);
#else
  // The vehicle's build knows SocketCAN only: the simulation's bus is not on its path.
  return std::make_unique<can::SocketCanBus>(interface);
#endif
}

class CanDeviceSet final : public DeviceSet {
 public:
  CanDeviceSet(const std::string& interface, const VehicleConfig& vehicle, CycleClock& clock,
               const CollectBudget& budget)
      : bus_(open_device_bus(interface)),
        network_(*bus_, network_config(vehicle, budget), [&clock] { return clock.now(); }),
        budget_(budget),
        collect_budget_(std::chrono::duration_cast<std::chrono::milliseconds>(
            std::chrono::duration<double>(vehicle.major_cycle / 10.0))) {}

  Devices& devices() override { return network_.devices(); }
  std::uint64_t frames_sent() const override { return bus_->counters().sent; }
  std::string fault_report() const override { return network_.fault_report(); }
  std::string wait_for_nodes(std::chrono::milliseconds timeout, const std::atomic<bool>& stop,
                             std::ostream& log) override {
    // In slices, so that a stop is seen within one; a node's periodic heartbeat fits in one.
    constexpr std::chrono::milliseconds slice{100};
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    const auto names = [this](const std::vector<std::uint8_t>& ids) {
      std::string s;
      for (const auto id : ids) s += (s.empty() ? "" : ", ") + network_.node_name(id);
      return s;
    };
    for (bool said = false;; said = true) {
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(give_up - std::chrono::steady_clock::now());
      const auto silent = network_.wait_for_nodes(std::clamp(left, std::chrono::milliseconds(0), slice));
      if (silent.empty() || stop) return {};
      if (left <= slice)
        return fmt::format("no heartbeat from {} within {:g} s of start-up", names(silent),
                           std::chrono::duration<double>(timeout).count());
      if (!said) log << "flatfloor-onboard: waiting for " << names(silent) << " (their heartbeats)" << std::endl;
    }
  }

  // A reading still missing at the budget's end is the executive's not ready (FLAG 1).
  void begin_cycle() override {
    network_.sync();
    if (!budget_.on_wall_clock) {
      network_.collect(collect_budget_);
      return;
    }
    const auto give_up = std::chrono::steady_clock::now() + budget_.wall;
    for (;;) {
      network_.poll();
      if (network_.cycle_complete()) return;
      if (std::chrono::steady_clock::now() >= give_up) {
        network_.collect(std::chrono::milliseconds(0));  // counts the incomplete cycle
        return;
      }
      bus_->wait_readable(std::chrono::milliseconds(10));
    }
  }

 private:
  static drivers::NetworkConfig network_config(const VehicleConfig& vehicle,
                                              const CollectBudget& budget) {
    drivers::NetworkConfig c;
    c.motors = vehicle.dof > 3;
    c.inertial = vehicle.inertial_node;
    // The watchdog runs only at collect, once a major cycle: a heartbeat a cycle makes
    // heartbeat_tolerance 2.5 (the default) mean "lost at the third collect without one".
    c.heartbeat_tolerance = budget.heartbeat_periods;
    // The nodes must be configured with the same period (flatfloor-can-devices node --heartbeat-ms: 100 by default,
    // as the default major cycle).
    c.heartbeat_period = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(vehicle.major_cycle));
    return c;
  }

  std::unique_ptr<can::Bus> bus_;
  drivers::DeviceNetwork network_;
  CollectBudget budget_;
  std::chrono::milliseconds collect_budget_;
};

}  // namespace

std::unique_ptr<DeviceSet> make_devices(const std::string& kind, const std::string& interface,
                                        const VehicleConfig& vehicle, CycleClock& clock,
                                        const CollectBudget& budget) {
  if (kind == "can") return std::make_unique<CanDeviceSet>(interface, vehicle, clock, budget);
  throw std::runtime_error("--devices " + kind + ": unknown device set (expected can)");
}

}  // namespace flatfloor::onboard
