#pragma once
// The Bus on a Linux SocketCAN raw socket: non-blocking, error frames, kernel receive timestamps,
// the kernel's drop counter, and a bounded retry when the transmit queue is full. Where the kernel
// or an emulator lacks one of the options behind these, the bus still opens, says so once on
// stderr and lists it in missing_options() (socket_options.hpp, docs/can.md).

#include <optional>
#include <string>
#include <vector>

#include "flatfloor/can/bus.hpp"
#include "flatfloor/can/socket_options.hpp"

namespace flatfloor::can {

class SocketCanBus final : public Bus {
 public:
  // Bounded retry on ENOBUFS/EAGAIN: this many waits of retry_wait for the queue to drain, so a
  // full queue costs the caller's cycle at most max_send_retries * retry_wait.
  static constexpr int max_send_retries = 3;
  static constexpr std::chrono::milliseconds retry_wait{1};

  // Throws std::system_error naming the interface and the failing call; on a kernel without CAN
  // the message says so (socket(AF_CAN) fails with EAFNOSUPPORT) and points to tests/rig/vcan-run.
  // A socket, the interface and the bind are required; an unknown option is not (missing_options).
  explicit SocketCanBus(const std::string& interface);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  SendStatus send(const Frame& frame) override;
  std::optional<Frame> receive() override;
  bool wait_readable(std::chrono::milliseconds timeout) override;
  // Without CAN_RAW_FILTER the filters are applied here, to every frame the kernel delivers.
  void set_filters(std::span<const Filter> filters) override;
  // Without CAN_RAW_ERR_FILTER no error frames come (docs/can.md: what catches a bus-off then).
  void set_error_mask(std::uint32_t mask) override;
  BusCounters counters() const override;
  // The options this kernel (or emulator) lacks, each with what it costs; empty on a full kernel.
  const std::vector<MissingOption>& missing_options() const { return missing_; }

  // Socket buffer sizes in bytes (SO_RCVBUF, SO_SNDBUF), for tests that provoke drops and
  // ENOBUFS; the kernel doubles the value and applies its minimum.
  void set_receive_buffer(int bytes);
  void set_send_buffer(int bytes);
  int fd() const { return fd_; }

 private:
  // The next frame the filters pass, straight from the socket.
  std::optional<Frame> next();
  // Records a missing option and says it, once per option.
  void note(const MissingOption& missing);
  SetOption setter() const;  // setsockopt on this socket

  int fd_ = -1;
  std::string interface_;
  std::uint32_t kernel_drops_ = 0;  // last SO_RXQ_OVFL value: the kernel counts since bind
  BusCounters counters_{};
  std::vector<MissingOption> missing_;
  bool filter_here_ = false;        // CAN_RAW_FILTER missing: filters_ applied in next()
  std::vector<Filter> filters_;
  std::optional<Frame> ready_;      // with filter_here_: a wanted frame wait_readable took
};

}  // namespace flatfloor::can
