// The major-cycle schedule on a simulated clock: on-time wake-ups, overruns skipped and counted.
#include "flatfloor/onboard/periodic_loop.hpp"

#include <gtest/gtest.h>

namespace flatfloor::onboard {
namespace {

using namespace std::chrono_literals;

// Time passes only when the test says so (work) or when the loop sleeps (to the deadline plus a
// fixed wake-up latency).
class SimulatedClock : public CycleClock {
 public:
  std::chrono::nanoseconds now() override { return now_; }
  void sleep_until(std::chrono::nanoseconds deadline) override {
    if (deadline > now_) now_ = deadline;
    now_ += latency;
  }
  void work(std::chrono::nanoseconds d) { now_ += d; }

  std::chrono::nanoseconds latency{0};

 private:
  std::chrono::nanoseconds now_{5s};
};

TEST(PeriodicLoop, WakesAtAbsoluteDeadlines) {
  SimulatedClock clock;
  clock.latency = 30us;
  PeriodicLoop loop(clock, 100ms);
  for (std::uint64_t k = 1; k <= 5; ++k) {
    clock.work(10ms);
    const auto wake = loop.wait_for_next_cycle();
    EXPECT_EQ(wake.deadline, k);
    EXPECT_EQ(wake.lateness, 30us);  // latency does not accumulate: deadlines are absolute
    EXPECT_EQ(wake.slipped, 0u);
    EXPECT_EQ(clock.now(), 5s + k * 100ms + 30us);
  }
  EXPECT_EQ(loop.overruns(), 0u);
}

TEST(PeriodicLoop, AnOverrunSkipsTheDeadlinesItMissedAndCountsThem) {
  SimulatedClock clock;
  PeriodicLoop loop(clock, 100ms);
  loop.wait_for_next_cycle();  // at 5.1 s
  clock.work(250ms);           // ends at 5.35 s: deadlines 5.2 s and 5.3 s are gone
  const auto wake = loop.wait_for_next_cycle();
  EXPECT_EQ(wake.slipped, 2u);
  EXPECT_EQ(wake.deadline, 4u);
  EXPECT_EQ(clock.now(), 5s + 400ms);
  EXPECT_EQ(loop.overruns(), 2u);
  clock.work(10ms);
  EXPECT_EQ(loop.wait_for_next_cycle().deadline, 5u);
  EXPECT_EQ(loop.overruns(), 2u);
}

TEST(PeriodicLoop, EndingExactlyOnADeadlineIsOnTime) {
  SimulatedClock clock;
  PeriodicLoop loop(clock, 100ms);
  clock.work(100ms);
  const auto wake = loop.wait_for_next_cycle();
  EXPECT_EQ(wake.slipped, 0u);
  EXPECT_EQ(wake.deadline, 1u);
}

TEST(PeriodicLoop, RunsAtOneKilohertzToo) {
  SimulatedClock clock;
  PeriodicLoop loop(clock, 1ms);
  for (int k = 0; k < 1000; ++k) loop.wait_for_next_cycle();
  EXPECT_EQ(clock.now(), 6s);
  EXPECT_EQ(loop.overruns(), 0u);
}

TEST(PeriodicLoop, RefusesANonPositivePeriod) {
  SimulatedClock clock;
  EXPECT_THROW(PeriodicLoop(clock, 0ms), std::invalid_argument);
}

TEST(MonotonicClock, SleepsUntilAnAbsoluteDeadlineInThePast) {
  // A deadline already gone returns at once; the clock never runs backwards.
  MonotonicClock clock;
  const auto before = clock.now();
  clock.sleep_until(before - 1s);
  EXPECT_GE(clock.now(), before);
}

}  // namespace
}  // namespace flatfloor::onboard
