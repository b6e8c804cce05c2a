#pragma once
// The Bus on a Linux SocketCAN raw socket: non-blocking, error frames, kernel receive timestamps,
// the kernel's drop counter, and a bounded retry when the transmit queue is full.

#include <string>

#include "flatfloor/can/bus.hpp"

namespace flatfloor::can {

class SocketCanBus final : public Bus {
 public:
  // Bounded retry on ENOBUFS/EAGAIN: this many waits of retry_wait for the queue to drain, so a
  // full queue costs the caller's cycle at most max_send_retries * retry_wait.
  static constexpr int max_send_retries = 3;
  static constexpr std::chrono::milliseconds retry_wait{1};

  // Throws std::system_error naming the interface and the failing call; on a kernel without CAN
  // the message says so (socket(AF_CAN) fails with EAFNOSUPPORT) and points to tests/rig/vcan-run.
  explicit SocketCanBus(const std::string& interface);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  SendStatus send(const Frame& frame) override;
  std::optional<Frame> receive() override;
  bool wait_readable(std::chrono::milliseconds timeout) override;
  void set_filters(std::span<const Filter> filters) override;
  void set_error_mask(std::uint32_t mask) override;
  BusCounters counters() const override;

  // Socket buffer sizes in bytes (SO_RCVBUF, SO_SNDBUF), for tests that provoke drops and
  // ENOBUFS; the kernel doubles the value and applies its minimum.
  void set_receive_buffer(int bytes);
  void set_send_buffer(int bytes);
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  std::string interface_;
  std::uint32_t kernel_drops_ = 0;  // last SO_RXQ_OVFL value: the kernel counts since bind
  BusCounters counters_{};
};

}  // namespace flatfloor::can
