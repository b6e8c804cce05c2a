#pragma once
// One interface to a CAN bus: the link and the device drivers run unchanged on SocketCAN and on the
// in-process loopback. Every call is non-blocking; wait_readable is the only place that waits.

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>

#include "flatfloor/can/frame.hpp"

namespace flatfloor::can {

enum class SendStatus {
  sent,
  busy,   // the transmit queue stayed full through the bounded retries: frame dropped, counted
  error,  // the interface refused the frame (down, or an invalid frame)
};

struct BusCounters {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t error_frames = 0;  // error frames received (they are also returned by receive)
  std::uint64_t rx_dropped = 0;    // frames lost in the receive queue (SocketCAN: SO_RXQ_OVFL)
  std::uint64_t tx_retries = 0;    // ENOBUFS/EAGAIN retries
  std::uint64_t tx_dropped = 0;    // frames given up after the bounded retries
};

class Bus {
 public:
  virtual ~Bus() = default;
  virtual SendStatus send(const Frame& frame) = 0;
  virtual std::optional<Frame> receive() = 0;
  // True when a frame is ready, false when the timeout expired first.
  virtual bool wait_readable(std::chrono::milliseconds timeout) = 0;
  // Replaces the receive filters; an empty list receives nothing (SocketCAN's rule).
  virtual void set_filters(std::span<const Filter> filters) = 0;
  // Error classes (error_class bits) delivered as error frames; 0, the default, delivers none.
  virtual void set_error_mask(std::uint32_t mask) = 0;
  virtual BusCounters counters() const = 0;
};

}  // namespace flatfloor::can
