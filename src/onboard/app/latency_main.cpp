// flatfloor-onboard-latency: how late the major-cycle schedule wakes on this machine. Runs the
// executive's PeriodicLoop on CLOCK_MONOTONIC with nothing else in the cycle and prints the
// wake-up lateness (wake-up time minus the deadline) at p50, p99 and the maximum. A measurement,
// not a test: the figures go into the README.

#include <algorithm>
#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>

#include "flatfloor/cli.hpp"
#include "flatfloor/log/output.hpp"

#include "flatfloor/onboard/periodic_loop.hpp"
#include "flatfloor/onboard/realtime.hpp"

int main(int argc, char** argv) {
  using namespace flatfloor::onboard;
  CLI::App app{"flatfloor-onboard-latency: wake-up latency of the major-cycle schedule"};
  double rate = 10.0;
  double seconds = 60.0;
  RealtimeOptions realtime;
  app.add_option("--rate", rate, "cycles per second")->check(CLI::Range(0.1, 100000.0));
  app.add_option("--seconds", seconds, "how long to run")->check(CLI::Range(0.1, 86400.0));
  app.add_option("--priority", realtime.fifo_priority, "SCHED_FIFO priority (1..99)");
  app.add_flag("--mlockall", realtime.lock_memory, "lock every page in memory");
  app.add_option("--cpu", realtime.cpu, "pin to this CPU");
  if (const auto status = flatfloor::parse_command_line(app, argc, argv)) return *status;
  if (auto refused = apply_realtime(realtime)) {
    std::fprintf(stderr, "flatfloor-onboard-latency: %s\n", refused->c_str());
    return 2;
  }

  const auto period = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(1.0 / rate));
  const auto cycles = static_cast<std::size_t>(seconds * rate);
  std::vector<std::chrono::nanoseconds> lateness;
  lateness.reserve(cycles);
  MonotonicClock clock;
  PeriodicLoop loop(clock, period);
  while (lateness.size() < cycles) lateness.push_back(loop.wait_for_next_cycle().lateness);

  std::sort(lateness.begin(), lateness.end());
  const auto at = [&](double q) {
    const auto k = static_cast<std::size_t>(q * static_cast<double>(lateness.size() - 1) + 0.5);
    return std::chrono::duration<double, std::micro>(lateness[k]).count();
  };
  std::printf("rate %.6g Hz, %zu cycles over %.6g s: wake-up latency p50 %.1f us, p99 %.1f us, "
              "max %.1f us; overruns %llu\n",
              rate, lateness.size(), seconds, at(0.5), at(0.99), at(1.0),
              static_cast<unsigned long long>(loop.overruns()));
  return flatfloor::log::finish_stdout(0, "flatfloor-onboard-latency");
}
