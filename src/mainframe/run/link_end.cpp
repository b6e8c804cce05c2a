#include "link_end.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <variant>

namespace flatfloor::mainframe {

MainframeLink::MainframeLink(const link::LinkConfig& config, RunLog& log)
    : device_(config.serial.device),
      port_(config.serial),
      reconnect_interval_(config.reconnect_interval),
      session_(config.hello(link::Role::mainframe)),
      log_(log) {
  if (!port_.reopen()) throw std::runtime_error(port_.last_error());
}

std::uint64_t MainframeLink::read(std::int64_t t_ns, std::uint64_t limit) {
  std::array<std::uint8_t, 512> buffer{};
  std::uint64_t total = 0;
  while (total < limit && port_.up()) {
    const auto want = static_cast<std::size_t>(std::min<std::uint64_t>(buffer.size(), limit - total));
    const std::size_t n = port_.read(std::span<std::uint8_t>(buffer.data(), want));
    if (n == 0) break;
    total += n;
    deframer_.feed(std::span<const std::uint8_t>(buffer.data(), n), framing_,
                   [&](std::span<const std::uint8_t> block) {
                     log_.received(t_ns, block);
                     const auto message = session_.accept(block);
                     if (!message) return;
                     // The session takes only the downlink: telemetry is all that gets through.
                     if (const auto* t = std::get_if<link::Telemetry>(&*message)) {
                       telemetry_.push_back(*t);
                     }
                   });
  }
  rx_bytes_ += total;
  return total;
}

bool MainframeLink::wait_readable(std::chrono::milliseconds timeout) const {
  return port_.wait_readable(static_cast<int>(timeout.count()));
}

void MainframeLink::reconnect_if_due() {
  if (port_.up()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_reopen_) return;
  next_reopen_ = now + reconnect_interval_;
  port_.reopen();
}

bool MainframeLink::send_hello(std::int64_t t_ns, int timeout_ms) {
  return write(session_.hello(), t_ns, timeout_ms);
}

bool MainframeLink::send(const link::Message& message, std::int64_t t_ns, int timeout_ms) {
  link::Frame frame;
  // Flight checked every command against the codec before the run, and the caller sends only
  // while the session runs: an error here is a bug, not an input.
  if (const auto error = session_.prepare(message, frame)) throw std::logic_error(error->message);
  return write(frame, t_ns, timeout_ms);
}

bool MainframeLink::write(const link::Frame& frame, std::int64_t t_ns, int timeout_ms) {
  std::array<std::uint8_t, link::max_serial_bytes> bytes{};
  const std::size_t n = link::encode_serial(frame, bytes);
  if (!port_.write(std::span<const std::uint8_t>(bytes.data(), n), timeout_ms)) return false;
  tx_bytes_ += n;
  log_.sent(t_ns, frame);
  return true;
}


std::vector<link::Telemetry> MainframeLink::take_telemetry() {
  std::vector<link::Telemetry> out;
  out.swap(telemetry_);
  return out;
}

}  // namespace flatfloor::mainframe
