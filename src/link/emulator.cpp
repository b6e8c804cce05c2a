#include "flatfloor/link/emulator.hpp"

#include <algorithm>
#include <utility>

namespace flatfloor::link {

Channel::Channel(ChannelConfig config, std::uint64_t seed, EmulatorClock::time_point origin)
    : config_(std::move(config)), origin_(origin), rng_(seed) {}

bool Channel::cut_at(EmulatorClock::time_point now) const {
  const auto t = now - origin_;
  return std::any_of(config_.outages.begin(), config_.outages.end(),
                     [&](const Outage& o) { return o.start <= t && t < o.end; });
}

double Channel::uniform() {
  // 53 random bits: the same doubles on every platform (std's distributions are not specified).
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

bool Channel::happens(double probability) { return probability > 0.0 && uniform() < probability; }

void Channel::flip_bits(std::vector<std::uint8_t>& bytes) {
  bool flipped = false;
  for (auto& byte : bytes) {
    for (int bit = 0; bit < 8; ++bit) {
      if (happens(config_.bit_error_rate)) {
        byte = static_cast<std::uint8_t>(byte ^ (1U << bit));
        ++counters_.bits_flipped;
        flipped = true;
      }
    }
  }
  if (flipped) ++counters_.corrupted;
}

void Channel::push(std::span<const std::uint8_t> unit, EmulatorClock::time_point now) {
  ++counters_.units;
  const std::uint64_t index = entered_++;
  if (cut_at(now)) {
    ++counters_.cut;
    return;
  }
  if (queue_.size() >= config_.queue_limit) {
    ++counters_.overflow;
    return;
  }
  // Occupancy of the link: the unit and its two delimiters.
  const auto bits = 8.0 * static_cast<double>(unit.size() + 2);
  const EmulatorClock::time_point start = std::max(now, link_free_);
  const auto transmission =
      config_.rate_bps > 0.0
          ? std::chrono::duration_cast<EmulatorClock::duration>(
                std::chrono::duration<double>(bits / config_.rate_bps))
          : EmulatorClock::duration::zero();
  link_free_ = start + transmission;
  if (happens(config_.loss)) {
    ++counters_.lost;
    return;
  }
  Pending pending{{}, 0, index, std::vector<std::uint8_t>(unit.begin(), unit.end())};
  if (config_.bit_error_rate > 0.0) flip_bits(pending.bytes);
  const bool twice = happens(config_.duplicate);
  const bool late = happens(config_.reorder);
  const auto jitter = std::chrono::duration_cast<EmulatorClock::duration>(
      std::chrono::duration<double, std::nano>(uniform() * static_cast<double>(config_.jitter.count())));
  EmulatorClock::time_point due = link_free_ + config_.delay + jitter;
  if (late) {
    due += config_.reorder_delay;
  } else {
    due = std::max(due, last_in_order_);
    last_in_order_ = due;
  }
  pending.due = due;
  if (twice) {
    ++counters_.duplicated;
    schedule(pending);
  }
  schedule(std::move(pending));
}

void Channel::schedule(Pending unit) {
  unit.order = next_order_++;
  const auto at = std::upper_bound(queue_.begin(), queue_.end(), unit,
                                   [](const Pending& a, const Pending& b) {
                                     return a.due != b.due ? a.due < b.due : a.order < b.order;
                                   });
  queue_.insert(at, std::move(unit));
}

Channel::Pending Channel::pop() {
  Pending unit = std::move(queue_.front());
  queue_.erase(queue_.begin());
  if (latest_delivered_ && unit.index < *latest_delivered_) ++counters_.reordered;
  latest_delivered_ = std::max(latest_delivered_.value_or(0), unit.index);
  ++counters_.delivered;
  counters_.bytes += unit.bytes.size();
  return unit;
}

std::optional<EmulatorClock::time_point> Channel::next_due() const {
  if (queue_.empty()) return std::nullopt;
  return queue_.front().due;
}

}  // namespace flatfloor::link
