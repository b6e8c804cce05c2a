#include "flatfloor/onboard/lockstep_clock.hpp"

namespace flatfloor::onboard {

std::chrono::nanoseconds LockstepClock::now() {
  const std::lock_guard lock(mutex_);
  return now_;
}

void LockstepClock::sleep_until(std::chrono::nanoseconds deadline) {
  std::unique_lock lock(mutex_);
  sleeping_ = true;
  deadline_ = deadline;
  changed_.notify_all();
  changed_.wait(lock, [&] { return released_ || now_ >= deadline; });
  sleeping_ = false;
}

void LockstepClock::advance_to(std::chrono::nanoseconds t) {
  const std::lock_guard lock(mutex_);
  if (t > now_) now_ = t;
  changed_.notify_all();
}

bool LockstepClock::wait_until_idle(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return sleeping_ && deadline_ > now_; });
}

void LockstepClock::release() {
  const std::lock_guard lock(mutex_);
  released_ = true;
  changed_.notify_all();
}

}  // namespace flatfloor::onboard
