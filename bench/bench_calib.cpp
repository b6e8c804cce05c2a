// The calibration fit's wall time (docs/calibration.md, "How long it takes") at about 10^5 and
// 10^6 inertial samples: the synthetic campaign of the tests (tests/calib/synthetic.hpp: ten ACE
// runs of 100 Hz samples) repeated until it has that many, simulated once outside the timing.
// Reported in seconds, with and without the jackknife (the second argument: threads, which the
// jackknife's groups share); never run by the tests.

#include <benchmark/benchmark.h>

#include <map>

#include "flatfloor/calib/fit.hpp"
#include "synthetic.hpp"

namespace {

using namespace flatfloor;

const std::vector<calib::Run>& campaign(std::int64_t samples) {
  static std::map<std::int64_t, std::vector<calib::Run>> cache;
  auto& runs = cache[samples];
  if (!runs.empty()) return runs;
  const auto c = tests::random_campaign(1);
  const auto one = tests::standard_plan();
  std::int64_t per_plan = 0;
  for (const auto& r : tests::simulate(c, one))
    per_plan += static_cast<std::int64_t>(r.inertial.size());
  calib::AcePlan plan;
  for (std::int64_t have = 0; have < samples; have += per_plan)
    plan.runs.insert(plan.runs.end(), one.runs.begin(), one.runs.end());
  runs = tests::simulate(c, plan);
  return runs;
}

void fit(benchmark::State& state, bool jackknife) {
  const auto& runs = campaign(state.range(0));
  calib::FitOptions options;
  options.jackknife = jackknife;
  options.threads = static_cast<int>(state.range(1));
  std::int64_t samples = 0;
  for (const auto& r : runs) samples += static_cast<std::int64_t>(r.inertial.size());
  calib::FitResult result;
  for (auto _ : state) {
    result = calib::fit(runs, options);
    benchmark::DoNotOptimize(result);
  }
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["runs"] = static_cast<double>(runs.size());
  state.counters["residuals"] = static_cast<double>(result.residuals);
}

void BM_FitWithJackknife(benchmark::State& state) { fit(state, true); }
void BM_FitWithoutJackknife(benchmark::State& state) { fit(state, false); }

BENCHMARK(BM_FitWithoutJackknife)
    ->Args({100000, 1})
    ->Args({1000000, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK(BM_FitWithJackknife)
    ->Args({100000, 1})
    ->Args({100000, 2})
    ->Args({1000000, 1})
    ->Args({1000000, 2})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
