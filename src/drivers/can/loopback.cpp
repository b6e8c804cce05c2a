#include "flatfloor/can/loopback.hpp"

#include <algorithm>

namespace flatfloor::can {

LoopbackPort::LoopbackPort(LoopbackBus& bus) : bus_(bus) {}

SendStatus LoopbackPort::send(const Frame& frame) {
  if (frame.dlc > max_dlc) return SendStatus::error;
  bus_.broadcast(*this, frame);
  ++counters_.sent;
  return SendStatus::sent;
}

std::optional<Frame> LoopbackPort::receive() {
  if (size_ == 0) return std::nullopt;
  const Frame frame = queue_[head_];
  head_ = (head_ + 1) % queue_capacity;
  --size_;
  ++counters_.received;
  if (frame.error) ++counters_.error_frames;
  return frame;
}

bool LoopbackPort::wait_readable(std::chrono::milliseconds /*timeout*/) {
  // Single-threaded: nothing can arrive while this thread waits, so the answer is already known.
  return size_ > 0;
}

void LoopbackPort::set_filters(std::span<const Filter> filters) {
  filters_.assign(filters.begin(), filters.end());
}

void LoopbackPort::set_error_mask(std::uint32_t mask) { error_mask_ = mask; }

BusCounters LoopbackPort::counters() const { return counters_; }

void LoopbackPort::deliver(const Frame& frame) {
  const bool wanted =
      frame.error ? (frame.id & error_mask_) != 0
                  : std::any_of(filters_.begin(), filters_.end(),
                                [&](const Filter& f) { return matches(f, frame); });
  if (!wanted) return;
  if (size_ == queue_capacity) {
    ++counters_.rx_dropped;
    return;
  }
  queue_[(head_ + size_) % queue_capacity] = frame;
  ++size_;
}

LoopbackBus::LoopbackBus(Clock clock) : clock_(std::move(clock)) {
  if (!clock_) {
    clock_ = [] { return std::chrono::steady_clock::now().time_since_epoch(); };
  }
}

LoopbackPort& LoopbackBus::open() {
  ports_.push_back(std::unique_ptr<LoopbackPort>(new LoopbackPort(*this)));
  return *ports_.back();
}

void LoopbackBus::inject_error(const Frame& error_frame) {
  Frame stamped = error_frame;
  stamped.error = true;
  stamped.timestamp = clock_();
  for (auto& port : ports_) port->deliver(stamped);
}

void LoopbackBus::broadcast(const LoopbackPort& from, const Frame& frame) {
  Frame stamped = frame;
  stamped.timestamp = clock_();
  for (auto& port : ports_) {
    if (port.get() != &from) port->deliver(stamped);
  }
}

}  // namespace flatfloor::can
