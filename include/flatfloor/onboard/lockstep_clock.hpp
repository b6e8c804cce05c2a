#pragma once
// A simulation's clock for the major-cycle schedule (the lockstep mode): time moves only
// when the simulation advances it, so a run is deterministic and as fast as the computer allows.
// The executive's thread sleeps on it; the simulation's thread advances it and waits for the cycle
// to finish before it integrates its own model over the same period.

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "flatfloor/onboard/periodic_loop.hpp"

namespace flatfloor::onboard {

class LockstepClock final : public CycleClock {
 public:
  std::chrono::nanoseconds now() override;
  // Returns once the simulation has advanced to `deadline`, or released the clock.
  void sleep_until(std::chrono::nanoseconds deadline) override;

  // The simulation's side. Time never goes back: an earlier t is ignored.
  void advance_to(std::chrono::nanoseconds t);
  // True once the executive sleeps for a deadline after now(), i.e. it has finished every cycle
  // due; false if it has not after `timeout` (wall clock).
  bool wait_until_idle(std::chrono::milliseconds timeout);
  // Every sleep returns at once from now on (shutting the simulation down).
  void release();

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::chrono::nanoseconds now_{0};
  bool sleeping_ = false;
  std::chrono::nanoseconds deadline_{0};
  bool released_ = false;
};

}  // namespace flatfloor::onboard
