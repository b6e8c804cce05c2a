#pragma once
// TOM-B's end of the link as whole frames in and out, over either transport of docs/protocol.md:
// a serial line (COBS-delimited frames) or CAN (ISO-TP). Nothing blocks longer than the caller
// allows, and nothing allocates while the link is up.

#include <chrono>
#include <cstdint>
#include <span>

#include "flatfloor/can/bus.hpp"
#include "flatfloor/link/frame.hpp"
#include "flatfloor/link/isotp.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/serial_port.hpp"

namespace flatfloor::onboard {

// Where received frames go (candidates: the session checks them).
class FrameSink {
 public:
  virtual void on_frame(std::span<const std::uint8_t> bytes) = 0;

 protected:
  ~FrameSink() = default;
};

class LinkTransport {
 public:
  virtual ~LinkTransport() = default;
  // One frame; false when it could not go out (link down, device full, transmitter busy).
  virtual bool send(const link::Frame& frame) = 0;
  // Hands every complete frame that has arrived to `sink`; never blocks.
  virtual void poll(FrameSink& sink) = 0;
  // After a send: serves the transport (ISO-TP flow control) until the frame is out, at most
  // `budget`, handing frames that arrive meanwhile to `sink`.
  virtual void flush(FrameSink& sink, std::chrono::milliseconds budget) = 0;
  // Faults found below the frame checks (serial COBS violations, oversize blocks); the session
  // counts the rest. The telemetry's uplink counters are the sum.
  virtual link::LinkCounters framing() const = 0;
};

// A terminal device in raw mode; after EOF or EIO it is reopened every reconnect_interval.
class SerialTransport final : public LinkTransport {
 public:
  // Throws std::runtime_error naming the device when it cannot be opened.
  SerialTransport(const link::SerialConfig& config, std::chrono::milliseconds reconnect_interval);
  bool send(const link::Frame& frame) override;
  void poll(FrameSink& sink) override;
  void flush(FrameSink&, std::chrono::milliseconds) override {}
  link::LinkCounters framing() const override { return framing_; }

  // Running totals of the bytes read from and written to the line (lockstep counts them).
  std::uint64_t bytes_read() const { return bytes_read_; }
  std::uint64_t bytes_written() const { return bytes_written_; }
  // Waits at most timeout_ms for input; true when there is some (or the line went down).
  bool wait_readable(int timeout_ms) const { return port_.wait_readable(timeout_ms); }

 private:
  link::SerialPort port_;
  std::uint64_t bytes_read_ = 0;
  std::uint64_t bytes_written_ = 0;
  std::chrono::milliseconds reconnect_interval_;
  std::chrono::steady_clock::time_point next_reopen_{};
  link::SerialDeframer deframer_;
  link::LinkCounters framing_;
};

// ISO-TP over a CAN bus (SocketCAN on the vehicle).
class CanTransport final : public LinkTransport {
 public:
  CanTransport(can::Bus& bus, const link::IsoTpConfig& config);
  bool send(const link::Frame& frame) override;
  void poll(FrameSink& sink) override;
  void flush(FrameSink& sink, std::chrono::milliseconds budget) override;
  link::LinkCounters framing() const override { return {}; }

 private:
  can::Bus& bus_;
  link::IsoTpChannel channel_;
};

}  // namespace flatfloor::onboard
