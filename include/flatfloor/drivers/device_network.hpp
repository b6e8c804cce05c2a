#pragma once
// The host side of TOM-B's device protocol (docs/can.md): one DeviceNetwork owns the executive's
// CAN bus, sends the SYNC that opens each major cycle, collects the nodes' answers, watches their
// heartbeats, emergencies and the controller's error frames, and serves the executive's device
// interfaces (include/flatfloor/onboard/devices.hpp) from what it collected. Runs on any can::Bus.
//
// A major cycle: sync(); collect(deadline); executive.major_cycle(command, network.devices()).
// Reads never touch the bus: they return this cycle's readings (not_ready if one is missing at
// the deadline). Writes are sent at once and checked against the nodes' read-back at the next
// collect. Any fault (heartbeat lost, emergency, bus-off, read-back disagreeing) latches: from
// then on every device call returns failure, the executive's FLAG = -1 path, while the safe
// commands (all off, DACs to zero) are still sent.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flatfloor/can/bus.hpp"
#include "flatfloor/can/error_frame.hpp"
#include "flatfloor/drivers/protocol.hpp"
#include "flatfloor/onboard/devices.hpp"

namespace flatfloor::drivers {

struct NetworkConfig {
  NodeIds nodes;
  bool motors = true;    // DAC and resolver nodes present (DOF > 3)
  bool inertial = true;  // sampler present (VehicleConfig::inertial_node)
  std::chrono::nanoseconds heartbeat_period{std::chrono::milliseconds(100)};
  // A node is lost when no heartbeat came for this many periods (CANopen's consumer time). A
  // heartbeat is stamped when the host handles it (in collect), so with the period equal to the
  // major cycle (onboard's device factory) a stopped node is detected at the collect 3 major
  // cycles after the one that took its last heartbeat (docs/can.md).
  double heartbeat_tolerance = 2.5;
  std::chrono::milliseconds read_back_timeout{20};
};

enum class Fault : std::uint8_t {
  none,
  heartbeat_lost,      // a node's heartbeat stopped
  node_stopped,        // a node's heartbeat says it stopped
  emergency,           // a node sent an emergency with a non-zero error code
  bus_off,             // the host's controller went bus-off
  read_back_mismatch,  // a node's read-back disagrees with what was written
  send_failed,         // a command could not be sent (queue full, interface down)
};
const char* to_string(Fault f);

struct NetworkCounters {
  std::uint64_t cycles = 0;
  std::uint64_t frames = 0;          // device frames received
  std::uint64_t bad_length = 0;      // dropped: wrong DLC, remote or extended frame
  std::uint64_t unknown_id = 0;      // dropped: an identifier in a node's range that it never sends
  std::uint64_t out_of_range = 0;    // dropped: a field outside its range
  std::uint64_t stale = 0;           // dropped: an answer to an earlier SYNC
  std::uint64_t heartbeats = 0;
  std::uint64_t heartbeat_losses = 0;
  std::uint64_t emergencies = 0;     // every emergency frame, error resets included
  std::uint64_t read_back_mismatches = 0;
  std::uint64_t incomplete_cycles = 0;  // a reading missing at collect's deadline
  std::uint64_t error_frames = 0;
  std::uint64_t error_warning = 0;   // error frames reporting warning or error-passive: degraded
  std::uint64_t error_passive = 0;
  std::uint64_t bus_off = 0;
  std::uint64_t restarts = 0;        // controller left bus-off
  std::uint64_t send_failures = 0;
};

class DeviceNetwork;

class CanDownCounters final : public onboard::DownCounters {
 public:
  explicit CanDownCounters(DeviceNetwork& n) : net_(n) {}
  onboard::DeviceStatus load(const onboard::JetBuffer& counts) override;
  onboard::DeviceStatus all_off() override;
  // Asks the node for its remaining counts and waits (read_back_timeout) for all 14 frames. A
  // channel counting that was not loaded since the last all-off is a read-back mismatch.
  onboard::DeviceStatus read_back(onboard::JetBuffer& remaining) override;
 private:
  DeviceNetwork& net_;
};

class CanDacs final : public onboard::Dacs {
 public:
  explicit CanDacs(DeviceNetwork& n) : net_(n) {}
  onboard::DeviceStatus set(const onboard::DacCounts& counts) override;
  // The node's echo of the last set (waits read_back_timeout for it).
  onboard::DeviceStatus read_back(onboard::DacCounts& counts) override;
 private:
  DeviceNetwork& net_;
};

// Unwraps the resolvers' single-turn angles into continuous counts (65536 a turn): the motor must
// turn less than half a turn between two major cycles.
class CanResolvers final : public onboard::Resolvers {
 public:
  explicit CanResolvers(DeviceNetwork& n) : net_(n) {}
  onboard::DeviceStatus read(onboard::ResolverCounts& counts) override;
 private:
  DeviceNetwork& net_;
};

class CanInertialSampler final : public onboard::InertialSampler {
 public:
  explicit CanInertialSampler(DeviceNetwork& n) : net_(n) {}
  onboard::DeviceStatus read(onboard::InertialSamples& samples) override;
 private:
  DeviceNetwork& net_;
};

class CanNavigation final : public onboard::Navigation {
 public:
  explicit CanNavigation(DeviceNetwork& n) : net_(n) {}
  onboard::DeviceStatus read(onboard::NavigationFix& fix) override;
 private:
  DeviceNetwork& net_;
};

class DeviceNetwork {
 public:
  using Clock = std::function<std::chrono::nanoseconds()>;
  // Waits up to the given time for a frame; true if one may be ready. Default: the bus's
  // wait_readable. Lockstep tests pass one that runs the node emulators and advances their clock.
  using Waiter = std::function<bool(std::chrono::milliseconds)>;

  // Sets the bus's filters (the nodes' identifiers) and error mask (every class). Throws
  // std::invalid_argument for a non-positive heartbeat period, or a node ID outside 1..127 or
  // given to two nodes.
  DeviceNetwork(can::Bus& bus, const NetworkConfig& config, Clock clock, Waiter waiter = {});
  DeviceNetwork(const DeviceNetwork&) = delete;
  DeviceNetwork& operator=(const DeviceNetwork&) = delete;

  // Start-up, before anything is sent (CANopen's boot-up): handles what the nodes send, the
  // heartbeat watchdog held off, until every present node's heartbeat came or `timeout` passed
  // (on the network's clock). Returns the IDs of the nodes still silent: a command sent to a node
  // not yet up is lost, and its read-back would then disagree.
  std::vector<std::uint8_t> wait_for_nodes(std::chrono::milliseconds timeout);
  // Opens a major cycle: forgets the last cycle's readings and sends SYNC.
  void sync();
  // Waits until every reading of this cycle came or the timeout passed; true if all came.
  bool collect(std::chrono::milliseconds timeout);
  // Handles every frame waiting on the bus, then runs the heartbeat watchdog. Never blocks.
  void poll();
  // poll()s until pred() holds or the timeout (on the network's clock) passed.
  bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout);

  bool cycle_complete() const;
  Fault fault() const { return fault_; }
  std::uint8_t fault_node() const { return fault_node_; }          // 0: the bus itself
  std::uint16_t fault_code() const { return fault_code_; }         // the emergency's error code
  std::chrono::nanoseconds fault_time() const { return fault_time_; }  // on the network's clock
  // The latched fault for the operator: what, which node, when; empty if none. E.g.
  // "heartbeat lost: the resolver node (0x12), at t = 1.300 s".
  std::string fault_report() const;
  // A node by its job and ID, e.g. "the DAC node (0x11)"; "the bus" for 0.
  std::string node_name(std::uint8_t id) const;
  can::BusState bus_state() const { return bus_state_; }
  const NetworkCounters& counters() const { return counters_; }
  const NetworkConfig& config() const { return config_; }
  onboard::Devices& devices() { return devices_; }

 private:
  friend class CanDownCounters;
  friend class CanDacs;
  friend class CanResolvers;
  friend class CanInertialSampler;
  friend class CanNavigation;

  struct Node {
    std::uint8_t id = 0;
    bool present = false;
    bool heard = false;  // a heartbeat came
    std::chrono::nanoseconds last_heartbeat{0};
  };

  void handle(const can::Frame& f);
  void handle_error(const can::Frame& f);
  void handle_counters(std::uint32_t code, const can::Frame& f);
  void handle_dacs(std::uint32_t code, const can::Frame& f);
  void handle_resolvers(std::uint32_t code, const can::Frame& f);
  void handle_inertial(std::uint32_t code, const can::Frame& f);
  void handle_navigation(std::uint32_t code, const can::Frame& f);
  bool count(FrameError e);
  bool current(std::uint8_t sync);
  void latch(Fault f, std::uint8_t node, std::uint16_t code = 0);
  bool send(const can::Frame& f);
  void send_safe();
  onboard::DeviceStatus reading(bool have) const;

  can::Bus& bus_;
  NetworkConfig config_;
  Clock clock_;
  Waiter waiter_;
  std::array<Node, 5> nodes_{};
  NetworkCounters counters_;
  Fault fault_ = Fault::none;
  std::uint8_t fault_node_ = 0;
  std::uint16_t fault_code_ = 0;
  std::chrono::nanoseconds fault_time_{0};
  can::BusState bus_state_ = can::BusState::active;

  std::uint8_t sync_ = 0;  // this cycle's SYNC counter; 0 before the first
  // Down counters: commands sent, and as of this cycle's SYNC (the node's accepted count must match).
  std::uint16_t counter_commands_ = 0;
  std::uint16_t counter_commands_at_sync_ = 0;
  bool have_counter_status_ = false;
  std::uint64_t on_mask_ = 0;
  // The channels loaded with a non-zero count since the last all-off (bit k: channel k + 1), now
  // and as of this cycle's SYNC: a channel the node reports on outside this set was never
  // commanded. Inside it, off is fine (the channel finished counting).
  std::uint64_t loaded_ = 0;
  std::uint64_t loaded_at_sync_ = 0;
  std::array<std::uint16_t, onboard::jet_channel_count> readback_{};
  std::uint32_t readback_frames_ = 0;  // bit k: frame k of the read-back came
  // DACs: last written, the write before, as of this cycle's SYNC, and the echo of the last write.
  onboard::DacCounts dac_written_{};
  onboard::DacCounts dac_previous_{};
  onboard::DacCounts dac_written_at_sync_{};
  bool have_dac_output_ = false;
  bool dac_echoed_ = true;
  onboard::DacCounts dac_echo_{};
  // Resolvers: this cycle's angles, unwrapped.
  bool have_resolvers_ = false;
  bool resolvers_seeded_ = false;
  std::array<std::uint16_t, onboard::motor_count> last_angle_{};
  std::array<std::int64_t, onboard::motor_count> resolver_counts_{};
  // Sampler: this cycle's samples, one bit per index received.
  bool have_samples() const;
  onboard::InertialSamples samples_;
  std::uint32_t sample_bits_ = 0;
  bool samples_disagree_ = false;
  // Navigation.
  bool have_fix_ = false;
  bool fix_valid_ = false;
  onboard::NavigationFix fix_;

  CanDownCounters counters_client_{*this};
  CanDacs dacs_client_{*this};
  CanResolvers resolvers_client_{*this};
  CanInertialSampler inertial_client_{*this};
  CanNavigation navigation_client_{*this};
  onboard::Devices devices_{counters_client_, dacs_client_, resolvers_client_, inertial_client_,
                            navigation_client_};
};

}  // namespace flatfloor::drivers
