#pragma once
// TOM-B's device nodes, emulated on any can::Bus (the device side of docs/can.md): what the
// physics model of the plant drives, and what the drivers' tests talk to. Lockstep: a node acts
// only in poll() (handle the frames waiting on its bus) and advance(dt) (its own time: heartbeats,
// the down counters' ticks, the SYNC watchdog); no wall clock. A test sets each node's state (an
// angle, the samples, a fix) and can make it misbehave (stop, send an emergency).

#include <array>
#include <chrono>
#include <functional>
#include <cstdint>
#include <vector>

#include "flatfloor/can/bus.hpp"
#include "flatfloor/drivers/protocol.hpp"
#include "flatfloor/onboard/devices.hpp"

namespace flatfloor::plant {

struct NodeCounters {
  std::uint64_t received = 0;      // frames handled (SYNC included)
  std::uint64_t accepted = 0;      // commands acted on
  std::uint64_t bad_length = 0;    // never acted on
  std::uint64_t unknown_id = 0;
  std::uint64_t out_of_range = 0;
  std::uint64_t syncs = 0;
  std::uint64_t sync_timeouts = 0;  // the SYNC watchdog made the outputs safe
  std::uint64_t error_frames = 0;   // the node's controller reported bus errors
  std::uint64_t bus_off = 0;        // ... and bus-off: outputs safe
};

class Node {
 public:
  // sync_timeout zero: no SYNC watchdog (the sensors' case). Throws std::invalid_argument for a
  // non-positive heartbeat_period or a negative sync_timeout.
  Node(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period,
       std::chrono::nanoseconds sync_timeout = {});
  virtual ~Node() = default;
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  // Handles every frame waiting on the bus; false if there was none.
  bool poll();
  // The node's time moves on by dt: heartbeats fall due, counters tick.
  void advance(std::chrono::nanoseconds dt);

  // On the wall clock (steady_clock), for a node in a process of its own (flatfloor-can-devices
  // node): polls and advances until it has handled `frames` frames or `timeout` passed.
  void run(std::uint64_t frames, std::chrono::milliseconds timeout);

  // Called on each SYNC before the node answers it: a synchronous node's readings are of that
  // instant (the plant in real time, docs/plant.md).
  void set_before_sync(std::function<void()> hook) { before_sync_ = std::move(hook); }
  // A dead node sends nothing and handles nothing (its heartbeat stops).
  void set_alive(bool alive) { alive_ = alive; }
  void send_emergency(std::uint16_t code, std::uint8_t error_register = 1);
  // Sends a frame as if from this node (bad frames on purpose, in tests).
  void send_raw(const can::Frame& f) { bus_.send(f); }

  std::uint8_t id() const { return id_; }
  const NodeCounters& counters() const { return counters_; }

 protected:
  // One frame addressed to this node, not SYNC. Returns false if its identifier is not one the
  // node handles (counted as unknown).
  virtual bool on_command(std::uint32_t function_code, const can::Frame& f) = 0;
  virtual void on_sync(std::uint8_t counter) = 0;
  virtual void on_advance(std::chrono::nanoseconds /*dt*/) {}
  // Called when no SYNC came for the watchdog's time, or the node's controller went bus-off:
  // outputs to safe. Sensors do nothing.
  virtual void on_sync_lost() {}
  void send(const can::Frame& f) { bus_.send(f); }
  // Counts the decoder's verdict; true if the frame may be acted on.
  bool check(drivers::FrameError e);

  NodeCounters counters_;

 private:
  can::Bus& bus_;
  std::uint8_t id_;
  std::chrono::nanoseconds heartbeat_period_;
  std::chrono::nanoseconds sync_timeout_;
  std::chrono::nanoseconds since_heartbeat_{0};
  std::chrono::nanoseconds since_sync_{0};
  bool sync_lost_ = false;
  std::function<void()> before_sync_;
  bool alive_ = true;
};

// Time without SYNC after which an actuator node makes its outputs safe: 3 major cycles.
inline constexpr std::chrono::milliseconds default_sync_timeout{300};

// The thruster down counters (JETBUF): 40 channels, each counting down one per tick of the
// board's clock while above zero; the thruster of a channel is on while its count is.
class DownCounterNode final : public Node {
 public:
  // Throws std::invalid_argument for a non-positive tick (and as Node).
  DownCounterNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period,
                  std::chrono::nanoseconds tick, std::chrono::nanoseconds sync_timeout = default_sync_timeout);
  const onboard::JetBuffer& remaining() const { return counts_; }
  bool thruster_on(std::size_t channel) const { return counts_.at(channel - 1) > 0; }
  // Load records acted on since power-up: each loads one channel with a non-zero count, a
  // thruster firing.
  std::uint64_t loads() const { return loads_; }
  // Ignores every command from now on and acknowledges none (a read-back disagreement on purpose).
  void set_deaf(bool deaf) { deaf_ = deaf; }
  // A channel switches on by itself (a shorted driver, a flipped bit): its count is set with no
  // command. An all-off clears it as any other.
  void switch_on_uncommanded(std::size_t channel, std::uint16_t count) { counts_.at(channel - 1) = count; }

 protected:
  bool on_command(std::uint32_t function_code, const can::Frame& f) override;
  void on_sync(std::uint8_t counter) override;
  void on_advance(std::chrono::nanoseconds dt) override;
  void on_sync_lost() override { counts_ = {}; }

 private:
  onboard::JetBuffer counts_{};
  std::chrono::nanoseconds tick_;
  std::chrono::nanoseconds since_tick_{0};
  std::uint16_t accepted_ = 0;
  std::uint64_t loads_ = 0;
  bool deaf_ = false;
};

// The motor-rate DACs of Z, pitch and roll (DACBUF), 12-bit bipolar.
class DacNode final : public Node {
 public:
  DacNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period,
          std::chrono::nanoseconds sync_timeout = default_sync_timeout);
  const onboard::DacCounts& output() const { return output_; }
  // The converter outputs this instead of what it was told (a read-back disagreement on purpose).
  void set_stuck(const onboard::DacCounts& stuck) { stuck_ = stuck; stuck_set_ = true; }

 protected:
  bool on_command(std::uint32_t function_code, const can::Frame& f) override;
  void on_sync(std::uint8_t counter) override;
  void on_sync_lost() override { output_ = {}; }

 private:
  onboard::DacCounts reported() const { return stuck_set_ ? stuck_ : output_; }
  onboard::DacCounts output_{};
  onboard::DacCounts stuck_{};
  bool stuck_set_ = false;
};

// The resolvers of the Z, pitch and roll motors (MTRBUF): continuous motor positions in, single-turn
// angles of `bits` resolution out (65536 counts a turn on the wire, the low 16 - bits zero).
class ResolverNode final : public Node {
 public:
  ResolverNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period, int bits = 12);
  // Motor positions in counts of 1/65536 turn, any number of turns.
  void set_position(const std::array<std::int64_t, onboard::motor_count>& counts) { position_ = counts; }

 protected:
  bool on_command(std::uint32_t, const can::Frame&) override { return false; }
  void on_sync(std::uint8_t counter) override;

 private:
  std::array<std::int64_t, onboard::motor_count> position_{};
  std::uint16_t mask_;
};

// The gyro and accelerometer sampler (GYRBUF): the samples taken since the last SYNC go out on
// the next one, then the buffer is empty.
class InertialNode final : public Node {
 public:
  InertialNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period);
  // One sample of gyro, accel x, accel y (raw counts); at most 16 per major cycle.
  void add_sample(const std::array<std::int16_t, 3>& sample);

 protected:
  bool on_command(std::uint32_t, const can::Frame&) override { return false; }
  void on_sync(std::uint8_t counter) override;

 private:
  std::vector<std::array<std::int16_t, 3>> pending_;
};

// The navigation node: it ranges the reflectors and solves for the floor position and heading
// itself, and reports the fix (NAVBUF, raw units).
class NavigationNode final : public Node {
 public:
  NavigationNode(can::Bus& bus, std::uint8_t id, std::chrono::nanoseconds heartbeat_period);
  void set_fix(std::int16_t x, std::int16_t y, std::int16_t heading) { fix_ = {x, y, heading, 0}; }
  void lose_fix() { fix_.x = drivers::no_fix; }

 protected:
  bool on_command(std::uint32_t, const can::Frame&) override { return false; }
  void on_sync(std::uint8_t counter) override;

 private:
  drivers::NavFix fix_;
};

}  // namespace flatfloor::plant
