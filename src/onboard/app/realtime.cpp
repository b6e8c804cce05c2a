#include "flatfloor/onboard/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace flatfloor::onboard {
namespace {

// `permission`: what lets the call through when the system says EPERM.
std::string refusal(const std::string& what, int error, const std::string& permission) {
  std::string message = fmt::format("{}: {}", what, std::strerror(error));
  if (error == EPERM && !permission.empty()) message += fmt::format(" ({})", permission);
  return message;
}

}  // namespace

std::optional<std::string> apply_realtime(const RealtimeOptions& options) {
  if (options.cpu) {
    const long cpus = sysconf(_SC_NPROCESSORS_CONF);
    if (*options.cpu < 0 || *options.cpu >= cpus || *options.cpu >= CPU_SETSIZE) {
      return fmt::format("CPU affinity: CPU {} does not exist (this machine has CPUs 0..{})",
                         *options.cpu, cpus - 1);
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(*options.cpu), &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      const int error = errno;
      // EINVAL: the CPU exists but a cpuset (container, systemd CPUAffinity=) excludes it.
      return refusal(fmt::format("CPU affinity: sched_setaffinity(CPU {})", *options.cpu), error,
                     "");
    }
  }
  if (options.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int error = errno;
    return refusal("memory lock: mlockall(MCL_CURRENT | MCL_FUTURE)", error,
                   "needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK; systemd: LimitMEMLOCK=infinity");
  }
  if (options.fifo_priority) {
    const int low = sched_get_priority_min(SCHED_FIFO);
    const int high = sched_get_priority_max(SCHED_FIFO);
    if (*options.fifo_priority < low || *options.fifo_priority > high) {
      return fmt::format("SCHED_FIFO priority {} is outside {}..{}", *options.fifo_priority, low,
                         high);
    }
    sched_param param{};
    param.sched_priority = *options.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
      const int error = errno;
      return refusal(fmt::format("SCHED_FIFO priority {}: sched_setscheduler", *options.fifo_priority),
                     error,
                     fmt::format("needs CAP_SYS_NICE or RLIMIT_RTPRIO >= {}; systemd: LimitRTPRIO=",
                                 *options.fifo_priority));
    }
  }
  return std::nullopt;
}

}  // namespace flatfloor::onboard
