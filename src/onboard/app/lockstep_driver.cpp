#include "flatfloor/onboard/lockstep_driver.hpp"

#include <stdexcept>
#include <string>

namespace flatfloor::onboard {

LockstepSerial::LockstepSerial(SerialTransport& serial, std::chrono::milliseconds timeout)
    : serial_(serial), timeout_(timeout) {}

void LockstepSerial::poll(FrameSink& sink) {
  const auto expected = expected_.load(std::memory_order_acquire);
  const auto give_up = std::chrono::steady_clock::now() + timeout_;
  serial_.poll(sink);
  while (serial_.bytes_read() < expected) {
    sim::throw_if_stopped("waiting for the link's bytes");
    if (std::chrono::steady_clock::now() >= give_up)
      throw std::runtime_error("lockstep: the link brought " + std::to_string(serial_.bytes_read()) +
                               " bytes, the peer wrote " + std::to_string(expected) + ", after " +
                               std::to_string(timeout_.count()) + " ms");
    serial_.wait_readable(10);
    serial_.poll(sink);
  }
}

namespace {

sim::Counts totals(const LockstepPorts& ports) {
  return {{"link_tx", ports.link_tx()}, {"can_tx", ports.can_tx()}};
}

// Until the executive sleeps for a later deadline, or its run ended. The slices only matter when
// the run ends inside a cycle (the executive then never sleeps again).
bool wait_for_cycle(LockstepClock& clock, const std::atomic<bool>& finished) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!clock.wait_until_idle(std::chrono::milliseconds(50))) {
    if (finished.load()) return false;
    if (std::chrono::steady_clock::now() >= give_up)
      throw std::runtime_error("lockstep: the executive did not finish its major cycle in 60 s");
  }
  return true;
}

}  // namespace

void drive_lockstep(sim::Follower& follower, const LockstepPorts& ports, LockstepClock& clock,
                    std::atomic<bool>& terminate, const std::atomic<bool>& finished,
                    const std::function<void()>& started) {
  bool first = true;
  for (;;) {
    const sim::Tick tick = follower.next();
    if (tick.end) {
      terminate = true;
      clock.release();
      if (first) started();
      return;
    }
    ports.link.expect(sim::count_of(tick.counts, ports.link_input_key));
    if (first) {
      // The executive's periodic loop must start at t = 0: let it start, and reach its first
      // sleep, before time moves.
      started();
      first = false;
      if (!wait_for_cycle(clock, finished)) {
        follower.done(tick.cycle, totals(ports));
        return;
      }
    }
    clock.advance_to(tick.time);
    const bool idle = wait_for_cycle(clock, finished);
    follower.done(tick.cycle, totals(ports));
    if (!idle) return;
  }
}

}  // namespace flatfloor::onboard
