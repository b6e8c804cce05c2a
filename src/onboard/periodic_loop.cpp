#include "flatfloor/onboard/periodic_loop.hpp"

#include <cerrno>
#include <stdexcept>
#include <time.h>

namespace flatfloor::onboard {

namespace {

timespec to_timespec(std::chrono::nanoseconds t) {
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(t);
  return {static_cast<time_t>(seconds.count()), static_cast<long>((t - seconds).count())};
}

}  // namespace

std::chrono::nanoseconds MonotonicClock::now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

void MonotonicClock::sleep_until(std::chrono::nanoseconds deadline) {
  const timespec ts = to_timespec(deadline);
  // A signal ends the sleep early; the absolute deadline makes retrying exact.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

PeriodicLoop::PeriodicLoop(CycleClock& clock, std::chrono::nanoseconds period)
    : clock_(clock), period_(period), start_(clock.now()) {
  if (period <= std::chrono::nanoseconds::zero())
    throw std::invalid_argument("PeriodicLoop: the period must be positive");
}

PeriodicLoop::Wake PeriodicLoop::wait_for_next_cycle() {
  Wake wake;
  const auto late = clock_.now() - (start_ + period_ * static_cast<std::int64_t>(next_));
  if (late > std::chrono::nanoseconds::zero()) {
    // Deadlines next_ .. next_ + slipped - 1 are gone; ending exactly on one is on time.
    const auto gone = (late + period_ - std::chrono::nanoseconds(1)) / period_;
    wake.slipped = static_cast<std::uint64_t>(gone);
    next_ += wake.slipped;
    overruns_ += wake.slipped;
  }
  const auto deadline = start_ + period_ * static_cast<std::int64_t>(next_);
  clock_.sleep_until(deadline);
  wake.deadline = next_++;
  wake.lateness = clock_.now() - deadline;
  return wake;
}

}  // namespace flatfloor::onboard
