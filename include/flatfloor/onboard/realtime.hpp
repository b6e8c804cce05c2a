#pragma once
// The real-time settings of the on-board process, each optional (the issue's "optional SCHED_FIFO
// priority, mlockall and CPU affinity from the command line").

#include <optional>
#include <string>

namespace flatfloor::onboard {

struct RealtimeOptions {
  std::optional<int> fifo_priority;  // SCHED_FIFO priority, 1..99
  bool lock_memory = false;          // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::optional<int> cpu;            // pin the process to this CPU
};

// Applies what is asked, in the order CPU affinity, memory lock, priority. Returns the first
// refusal: the setting, the call, the system's reason and what would let it through (EPERM names
// the capability or limit); nullopt when everything asked for took effect.
std::optional<std::string> apply_realtime(const RealtimeOptions& options);

}  // namespace flatfloor::onboard
