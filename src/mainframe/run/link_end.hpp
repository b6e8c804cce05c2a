#pragma once
// The mainframe's end of the serial link: COBS framing, the session (hello, checks, numbering),
// the run log of every frame, and running totals of the bytes each way (lockstep counts them).

#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "flatfloor/link/config.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/serial_port.hpp"
#include "flatfloor/link/session.hpp"
#include "run_log.hpp"

namespace flatfloor::mainframe {

class MainframeLink {
 public:
  // Opens the device; throws std::runtime_error naming it when it cannot.
  MainframeLink(const link::LinkConfig& config, RunLog& log);

  // Reads at most `limit` bytes of what is waiting, never blocking, and hands every whole block
  // to the session; accepted telemetry waits in take_telemetry(). Returns the bytes read.
  std::uint64_t read(std::int64_t t_ns,
                     std::uint64_t limit = std::numeric_limits<std::uint64_t>::max());
  // True when read() has something (or the line went down) within `timeout`.
  bool wait_readable(std::chrono::milliseconds timeout) const;
  bool up() const { return port_.up(); }
  // After EOF or EIO: reopens at the link config's reconnect_interval.
  void reconnect_if_due();

  // Each writes one frame; false when the device did not take it whole within timeout_ms.
  bool send_hello(std::int64_t t_ns, int timeout_ms);
  bool send(const link::Message& message, std::int64_t t_ns, int timeout_ms);

  std::vector<link::Telemetry> take_telemetry();
  const link::Session& session() const { return session_; }
  link::LinkCounters counters() const { return session_.counters() + framing_; }
  std::uint64_t tx_bytes() const { return tx_bytes_; }
  std::uint64_t rx_bytes() const { return rx_bytes_; }
  const std::string& device() const { return device_; }

 private:
  bool write(const link::Frame& frame, std::int64_t t_ns, int timeout_ms);

  std::string device_;
  link::SerialPort port_;
  std::chrono::milliseconds reconnect_interval_;
  std::chrono::steady_clock::time_point next_reopen_{};
  link::SerialDeframer deframer_;
  link::LinkCounters framing_;
  link::Session session_;
  RunLog& log_;
  std::vector<link::Telemetry> telemetry_;
  std::uint64_t tx_bytes_ = 0;
  std::uint64_t rx_bytes_ = 0;
};

}  // namespace flatfloor::mainframe
