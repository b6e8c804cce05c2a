#pragma once
// The device set flatfloor-onboard drives, chosen on the command line (--devices). There are no
// fakes on this path: the in-process fakes belong to the tests.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>

#include "flatfloor/onboard/devices.hpp"
#include "flatfloor/onboard/periodic_loop.hpp"
#include "flatfloor/onboard/runner.hpp"
#include "flatfloor/onboard/vehicle_config.hpp"

namespace flatfloor::onboard {

class DeviceSet : public CycleStart {
 public:
  virtual ~DeviceSet() = default;
  virtual Devices& devices() = 0;
  // Frames the drivers have sent on their bus (lockstep reports the total).
  virtual std::uint64_t frames_sent() const = 0;
  // What failed, for the operator when TOM-B stops on a hardware failure; empty if nothing did.
  virtual std::string fault_report() const = 0;
  // Start-up in real time: waits until every node's heartbeat came (a command to a node not yet
  // up is lost), each actuator node made safe as it comes, at most `timeout` and only while
  // `stop` is false; says once on `log` what it waits for. "" once they all came, else which
  // stayed silent.
  virtual std::string wait_for_nodes(std::chrono::milliseconds timeout, const std::atomic<bool>& stop,
                                     std::ostream& log) = 0;
};

// How long the drivers wait for the nodes: a major cycle for their answers after SYNC, the
// watchdog for their heartbeats.
struct CollectBudget {
  // On the cycle's clock: a tenth of the major cycle on the vehicle, which leaves the rest of it
  // to the down counters (they count from the load).
  bool on_wall_clock = false;
  // Lockstep: the cycle's clock stands still while the plant answers, so the wait is bounded on
  // the wall clock instead, generously: a live node always answers, a dead one never does.
  std::chrono::milliseconds wall{1000};
  // A node is lost after this many major cycles without a heartbeat (CANopen's consumer time).
  double heartbeat_periods = 2.5;
};

// "can": the CAN drivers (src/drivers, docs/can.md) on `interface` (a SocketCAN interface; in the
// host build also udp:GROUP:PORT, the simulation's userspace bus), the nodes present as the
// vehicle data says (motors with DOF > 3, the sampler with executive.inertial_node), their
// heartbeats timed on `clock`. Throws std::runtime_error (std::system_error for the socket)
// saying why a set cannot be made.
std::unique_ptr<DeviceSet> make_devices(const std::string& kind, const std::string& interface,
                                        const VehicleConfig& vehicle, CycleClock& clock,
                                        const CollectBudget& budget);

}  // namespace flatfloor::onboard
