#pragma once
// An in-process CAN bus for tests on hosts without kernel CAN: a frame sent on one port reaches every
// other port whose filters pass it, as on a real bus (a port does not receive its own frames,
// SocketCAN's default). Single-threaded: every port is used from the thread that owns the bus.

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "flatfloor/can/bus.hpp"

namespace flatfloor::can {

class LoopbackBus;

class LoopbackPort final : public Bus {
 public:
  // A port's receive queue holds this many frames; more are dropped and counted in rx_dropped, as
  // a full socket receive buffer does.
  static constexpr std::size_t queue_capacity = 64;

  SendStatus send(const Frame& frame) override;
  std::optional<Frame> receive() override;
  bool wait_readable(std::chrono::milliseconds timeout) override;
  void set_filters(std::span<const Filter> filters) override;
  void set_error_mask(std::uint32_t mask) override;
  BusCounters counters() const override;

 private:
  friend class LoopbackBus;
  explicit LoopbackPort(LoopbackBus& bus);
  void deliver(const Frame& frame);

  LoopbackBus& bus_;
  // SocketCAN's default filter: everything.
  std::vector<Filter> filters_{Filter{0, 0}};
  std::uint32_t error_mask_ = 0;
  std::array<Frame, queue_capacity> queue_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  BusCounters counters_{};
};

class LoopbackBus {
 public:
  using Clock = std::function<std::chrono::nanoseconds()>;
  // The clock stamps received frames; by default the steady clock.
  explicit LoopbackBus(Clock clock = {});
  LoopbackBus(const LoopbackBus&) = delete;
  LoopbackBus& operator=(const LoopbackBus&) = delete;

  // The port lives as long as the bus; the bus keeps ownership.
  LoopbackPort& open();
  // A controller's error report: reaches every port whose error mask has one of its classes.
  void inject_error(const Frame& error_frame);

 private:
  friend class LoopbackPort;
  void broadcast(const LoopbackPort& from, const Frame& frame);

  Clock clock_;
  std::vector<std::unique_ptr<LoopbackPort>> ports_;
};

}  // namespace flatfloor::can
