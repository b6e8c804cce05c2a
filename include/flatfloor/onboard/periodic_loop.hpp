#pragma once
// The major-cycle schedule (ch. 4.3: "interrupt the system ten times every second"): absolute
// deadlines start + k * period on a clock the caller chooses, CLOCK_MONOTONIC on the vehicle, a
// simulated clock in tests and lockstep runs.

#include <chrono>
#include <cstdint>

namespace flatfloor::onboard {

class CycleClock {
 public:
  virtual ~CycleClock() = default;
  virtual std::chrono::nanoseconds now() = 0;
  // Returns at or after `deadline`, on the timeline of now().
  virtual void sleep_until(std::chrono::nanoseconds deadline) = 0;
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME): no drift from relative sleeps, immune to
// wall-clock steps.
class MonotonicClock final : public CycleClock {
 public:
  std::chrono::nanoseconds now() override;
  void sleep_until(std::chrono::nanoseconds deadline) override;
};

class PeriodicLoop {
 public:
  // The first deadline is one period after construction.
  PeriodicLoop(CycleClock& clock, std::chrono::nanoseconds period);

  struct Wake {
    std::uint64_t deadline = 0;             // k of the deadline this wake-up serves, from 1
    std::chrono::nanoseconds lateness{0};   // wake-up time minus the deadline
    std::uint64_t slipped = 0;              // deadlines missed since the previous wake-up
  };

  // Sleeps until the next deadline. If the cycle ran past it, the deadlines already gone are
  // skipped (no burst of catch-up cycles) and counted as overruns.
  Wake wait_for_next_cycle();

  std::uint64_t overruns() const { return overruns_; }
  std::chrono::nanoseconds period() const { return period_; }

 private:
  CycleClock& clock_;
  std::chrono::nanoseconds period_;
  std::chrono::nanoseconds start_;
  std::uint64_t next_ = 1;
  std::uint64_t overruns_ = 0;
};

}  // namespace flatfloor::onboard
