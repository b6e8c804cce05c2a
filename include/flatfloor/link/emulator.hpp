#pragma once
// The TDRSS link emulator (report ch. 1.4.1, line 174: "NASA has chosen to incorporate this time
// delay into the OMV simulation", 1 Mbit/s down, 10 kbit/s up). One Channel per direction relays
// units (delimited blocks of the serial stream, i.e. frames) with:
//   - a rate limit: a unit occupies the link for 8 * (bytes + 2 delimiters) / rate seconds, after
//     the units queued before it (the 8N1 start and stop bits belong to the local serial line, not
//     to the satellite link);
//   - a one-way delay: fixed plus uniform jitter in [0, jitter]; jitter never reorders (a link does
//     not), so a unit leaves no earlier than the one before it;
//   - loss, bit errors (each bit flipped with probability bit_error_rate), duplication (a second
//     copy right behind the first) and reordering (a unit held back reorder_delay longer, so that
//     later ones may overtake it);
//   - a queue of at most queue_limit units: a sender faster than the rate limit would otherwise grow
//     memory and latency without bound; a unit that finds the queue full is dropped (`overflow`)
//     before it occupies the link, as a full relay buffer drops it;
//   - outages: windows [start, end) of the emulator's time in which the link is cut: every unit
//     that enters then is lost (`cut`) without occupying the link or drawing from the generator;
//     units that entered before the window still arrive (they are past the cut, in the relay);
// all drawn from one seeded generator in a fixed order: the same seed and the same input give the
// same output, bit for bit. Time is a parameter of every call, so tests run in simulated time and
// the process (flatfloor-link-emu) passes the monotonic clock, or in lockstep the ticks' time.
// The emulator's time is measured from an origin given to the Channel: the process's start, or
// the simulation's zero in lockstep.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

namespace flatfloor::link {

using EmulatorClock = std::chrono::steady_clock;

// A window of the emulator's time, from its origin: start <= t < end.
struct Outage {
  std::chrono::nanoseconds start{0};
  std::chrono::nanoseconds end{0};
  bool operator==(const Outage&) const = default;
};

struct ChannelConfig {
  std::chrono::nanoseconds delay{0};
  std::chrono::nanoseconds jitter{0};
  double rate_bps = 0.0;  // 0: no limit
  double loss = 0.0;
  double bit_error_rate = 0.0;
  double duplicate = 0.0;
  double reorder = 0.0;
  std::chrono::nanoseconds reorder_delay{0};
  // 512 frames: a full queue of 25-byte command frames is 10 s of the 10 kbit/s uplink, far beyond
  // the 0.27 s delay, yet a burst of a few hundred frames (a test, a reconnect) still passes whole.
  std::size_t queue_limit = 512;
  std::vector<Outage> outages{};
};

struct EmulatorConfig {
  ChannelConfig uplink{std::chrono::milliseconds(270), std::chrono::milliseconds(20), 10e3};
  ChannelConfig downlink{std::chrono::milliseconds(270), std::chrono::milliseconds(20), 1e6};
  std::uint64_t seed = 1;
};

struct ChannelCounters {
  std::uint64_t units = 0;      // entered
  std::uint64_t delivered = 0;  // left, copies included
  std::uint64_t bytes = 0;      // bytes delivered, delimiters excluded
  std::uint64_t lost = 0;
  std::uint64_t corrupted = 0;  // units with at least one bit flipped
  std::uint64_t bits_flipped = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t reordered = 0;  // delivered after a unit that entered later
  std::uint64_t overflow = 0;   // dropped on entry: the queue held queue_limit units
  std::uint64_t cut = 0;        // lost on entry: inside an outage window
};

class Channel {
 public:
  // `origin`: the time the outage windows are measured from.
  Channel(ChannelConfig config, std::uint64_t seed, EmulatorClock::time_point origin = {});

  void push(std::span<const std::uint8_t> unit, EmulatorClock::time_point now);

  // Calls deliver(std::span<const std::uint8_t>) for each unit due at or before now, in order.
  template <class Deliver>
  void deliver_due(EmulatorClock::time_point now, Deliver&& deliver) {
    while (!queue_.empty() && queue_.front().due <= now) {
      const Pending unit = pop();
      deliver(std::span<const std::uint8_t>(unit.bytes));
    }
  }

  std::optional<EmulatorClock::time_point> next_due() const;
  std::size_t queued() const { return queue_.size(); }
  const ChannelCounters& counters() const { return counters_; }
  const ChannelConfig& config() const { return config_; }

 private:
  struct Pending {
    EmulatorClock::time_point due;
    std::uint64_t order;  // ties keep entry order
    std::uint64_t index;  // entry number, for the reorder counter
    std::vector<std::uint8_t> bytes;
  };

  bool cut_at(EmulatorClock::time_point now) const;
  double uniform();
  bool happens(double probability);
  void flip_bits(std::vector<std::uint8_t>& bytes);
  void schedule(Pending unit);
  Pending pop();

  ChannelConfig config_;
  EmulatorClock::time_point origin_;
  std::mt19937_64 rng_;
  std::vector<Pending> queue_;  // sorted by (due, order)
  EmulatorClock::time_point link_free_{};
  EmulatorClock::time_point last_in_order_{};
  std::uint64_t next_order_ = 0;
  std::uint64_t entered_ = 0;
  std::optional<std::uint64_t> latest_delivered_;
  ChannelCounters counters_;
};

// Splits a byte stream at 0x00 into units for a Channel, without decoding them: the emulator is a
// wire, not a receiver. A unit longer than max_unit is passed on in pieces.
class UnitSplitter {
 public:
  static constexpr std::size_t max_unit = 1024;

  template <class OnUnit>
  void feed(std::span<const std::uint8_t> bytes, OnUnit&& on_unit) {
    for (const std::uint8_t byte : bytes) {
      if (byte != 0) buffer_.push_back(byte);
      if ((byte == 0 || buffer_.size() == max_unit) && !buffer_.empty()) {
        on_unit(std::span<const std::uint8_t>(buffer_));
        buffer_.clear();
      }
    }
  }

 private:
  std::vector<std::uint8_t> buffer_;
};

}  // namespace flatfloor::link
