// OMM's cost: one major cycle at N = 4 and N = 10 for each integrator, with the hand controller
// held (the usual case: the per-demand set-up is cached) and changing every cycle (the worst case),
// and Table 2-3's 60-minute run (36,000 major cycles) without I/O. The target is 1 us per major
// cycle at N = 10 on one core (docs/omm-svx.md). Then `flatfloor-mainframe simulate`'s two halves
// over a 60-minute hand file: the rows (OMM and SVX), and their CSV, written to /dev/null.

#include "flatfloor/mainframe/batch.hpp"
#include "flatfloor/mainframe/omm.hpp"

#include <benchmark/benchmark.h>

#include <fstream>
#include <vector>

namespace mf = flatfloor::mainframe;

namespace {

mf::MainframeConfig config_for(mf::Integrator integrator, int minor_steps) {
  mf::MainframeConfig c;
  c.integrator = integrator;
  c.model.minor_steps = minor_steps;
  return c;
}

// +1 thrust with a yaw, and the same with +2 thrust and a pitch instead.
const mf::HandWord held_word(0b010000000001);
const mf::HandWord other_word(0b000100000100);

void major_cycle(benchmark::State& st, mf::Integrator integrator, bool changing) {
  const auto config = config_for(integrator, static_cast<int>(st.range(0)));
  mf::Omm omm(config);
  const mf::BodyDemand demands[] = {mf::decode(held_word, config.model),
                                    mf::decode(other_word, config.model)};
  std::size_t i = 0;
  for (auto _ : st) {
    omm.major_cycle(demands[changing ? (i++ & 1) : 0]);
    benchmark::DoNotOptimize(omm.state());
  }
  st.SetItemsProcessed(st.iterations());
}

void run_60_minutes(benchmark::State& st, mf::Integrator integrator) {
  auto config = config_for(integrator, 10);
  config.orbit_rate = 0.001183776;
  config.initial.velocity = {0.05, 0.0, 0.0};
  for (auto _ : st) {
    mf::Omm omm(config);
    for (int i = 0; i < 36000; ++i) omm.major_cycle(mf::BodyDemand{});
    benchmark::DoNotOptimize(omm.state());
  }
  st.SetItemsProcessed(st.iterations() * 36000);
}

const std::vector<mf::HandWord> hand_60_minutes(36000, held_word);

void simulate_60_minutes(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(mf::simulate(mf::MainframeConfig{}, hand_60_minutes));
}

void csv_60_minutes(benchmark::State& st) {
  const auto rows = mf::simulate(mf::MainframeConfig{}, hand_60_minutes);
  for (auto _ : st) {
    std::ofstream out("/dev/null");
    mf::write_simulation_csv(out, rows);
  }
}

}  // namespace

BENCHMARK(simulate_60_minutes)->Unit(benchmark::kMillisecond);
BENCHMARK(csv_60_minutes)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(major_cycle, report_held, mf::Integrator::report, false)->Arg(4)->Arg(10);
BENCHMARK_CAPTURE(major_cycle, exact_held, mf::Integrator::exact, false)->Arg(4)->Arg(10);
BENCHMARK_CAPTURE(major_cycle, report_changing, mf::Integrator::report, true)->Arg(4)->Arg(10);
BENCHMARK_CAPTURE(major_cycle, exact_changing, mf::Integrator::exact, true)->Arg(4)->Arg(10);
BENCHMARK_CAPTURE(run_60_minutes, report, mf::Integrator::report)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_60_minutes, exact, mf::Integrator::exact)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
