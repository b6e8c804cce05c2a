#include "flatfloor/onboard/link_transport.hpp"

#include <array>
#include <stdexcept>

namespace flatfloor::onboard {
namespace {

using SteadyClock = std::chrono::steady_clock;

// Sink adaptor for the link's templated callbacks.
struct Forward {
  FrameSink& sink;
  void operator()(std::span<const std::uint8_t> bytes) const { sink.on_frame(bytes); }
};

}  // namespace

SerialTransport::SerialTransport(const link::SerialConfig& config,
                                 std::chrono::milliseconds reconnect_interval)
    : port_(config), reconnect_interval_(reconnect_interval) {
  if (!port_.reopen()) throw std::runtime_error(port_.last_error());
}

bool SerialTransport::send(const link::Frame& frame) {
  std::array<std::uint8_t, link::max_serial_bytes> bytes{};
  const std::size_t n = link::encode_serial(frame, bytes);
  // No waiting for a full device inside the cycle: a frame that does not fit is cut, and the
  // receiver drops it at the next delimiter.
  if (!port_.write(std::span<const std::uint8_t>(bytes.data(), n), 0)) return false;
  bytes_written_ += n;
  return true;
}

void SerialTransport::poll(FrameSink& sink) {
  if (!port_.up()) {
    const auto now = SteadyClock::now();
    if (now < next_reopen_) return;
    next_reopen_ = now + reconnect_interval_;
    if (!port_.reopen()) return;
  }
  std::array<std::uint8_t, 512> buffer{};
  while (const std::size_t n = port_.read(buffer)) {
    bytes_read_ += n;
    deframer_.feed(std::span<const std::uint8_t>(buffer.data(), n), framing_, Forward{sink});
  }
}

CanTransport::CanTransport(can::Bus& bus, const link::IsoTpConfig& config)
    : bus_(bus), channel_(bus, config) {}

bool CanTransport::send(const link::Frame& frame) {
  std::array<std::uint8_t, link::max_frame_bytes> bytes{};
  const std::size_t n = link::encode_frame(frame, bytes);
  return channel_.send(std::span<const std::uint8_t>(bytes.data(), n), SteadyClock::now());
}

void CanTransport::poll(FrameSink& sink) { channel_.poll(SteadyClock::now(), Forward{sink}); }

void CanTransport::flush(FrameSink& sink, std::chrono::milliseconds budget) {
  const auto end = SteadyClock::now() + budget;
  while (channel_.sending()) {
    const auto now = SteadyClock::now();
    if (now >= end) return;
    const auto wake = std::min(end, channel_.next_deadline().value_or(end));
    bus_.wait_readable(std::chrono::ceil<std::chrono::milliseconds>(wake - now));
    channel_.poll(SteadyClock::now(), Forward{sink});
  }
}

}  // namespace flatfloor::onboard
