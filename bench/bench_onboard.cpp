// The cost of one major cycle of the TOM-B executive (report ch. 4.3) on this machine, against the
// in-process fake devices: UPDATE, CMDFIX, DECISN, THRSTR, FIRE and MOTORS with the vehicle data of
// config/vehicle.toml (the built-in defaults). Reported in microseconds; never run by the tests.

#include <benchmark/benchmark.h>

#include <cmath>

#include "fakes.hpp"
#include "flatfloor/onboard/allocation.hpp"
#include "flatfloor/onboard/executive.hpp"

namespace {

using namespace flatfloor;
using namespace flatfloor::onboard;

// The ch. 4.5 run's command, +5 cm along x and a 30 degree yaw, with the vehicle held at the
// origin by the fakes: every cycle plans and loads thrusters and drives the motors.
void fly_firing_cycles(benchmark::State& state, const VehicleConfig& config) {
  Executive executive{config};
  testing::FakeVehicle vehicle;
  Command command;
  command.x = 0.05;
  command.yaw = 30.0 * 3.14159265358979323846 / 180.0;
  command.z = 0.1;
  Telemetry last;
  for (auto _ : state) {
    vehicle.journal.clear();
    last = executive.major_cycle(&command, vehicle.devices);
    benchmark::DoNotOptimize(last);
  }
  // What the measured cycle did, so that the figure is known to include the firing logic.
  state.counters["channels_fired"] = last.thrusters_fired;
  state.counters["hold"] = static_cast<double>(last.hold);
}

void BM_MajorCycleFiring(benchmark::State& state) { fly_firing_cycles(state, VehicleConfig{}); }
BENCHMARK(BM_MajorCycleFiring)->Unit(benchmark::kMicrosecond);

// The same with the optimal allocator (allocation = "optimal").
void BM_MajorCycleFiringOptimal(benchmark::State& state) {
  VehicleConfig config;
  config.allocation = ThrusterAllocation::optimal;
  fly_firing_cycles(state, config);
}
BENCHMARK(BM_MajorCycleFiringOptimal)->Unit(benchmark::kMicrosecond);

// The allocator's worst case: a demand out of reach, so the least-time LP finds no basis, the
// share is found (the LP with the demand's column) and the least-time LP runs again; with one
// jet failed in every group, so no group is as full as the others.
void BM_AllocatorWorstCase(benchmark::State& state) {
  VehicleConfig config;
  config.failed_jets = 0x249249;  // channels 1, 4, 7, ..., 22: one of each group of three
  const Allocator allocator(config);
  const Eigen::Vector3d demand(50.0, -40.0, 30.0);  // N s, N s, N m s: beyond one cycle
  Allocator::Allocation last;
  for (auto _ : state) {
    last = allocator.allocate(demand);
    benchmark::DoNotOptimize(last);
  }
  state.counters["delivered"] = last.delivered;
}
BENCHMARK(BM_AllocatorWorstCase)->Unit(benchmark::kMicrosecond);

// The solver alone on 25 distinct columns, C(25, 3) = 2300 bases: the bound for 24 jets that
// share no direction (TOM-B's merge into 8 groups) and the demand's column.
void BM_BoundedLpTwentyFiveColumns(benchmark::State& state) {
  LpProblem lp;
  for (int j = 0; j < 25; ++j) {
    const double a = 0.7 * j;
    lp.column[static_cast<std::size_t>(j)] =
        Eigen::Vector3d(std::cos(a), std::sin(a), std::cos(1.3 * a + 0.2));
    lp.cost[static_cast<std::size_t>(j)] = 1.0;
    lp.upper[static_cast<std::size_t>(j)] = 0.1;
  }
  lp.size = 25;
  lp.rhs = Eigen::Vector3d(0.2, 0.1, -0.05);
  LpSolution last;
  for (auto _ : state) {
    last = solve_bounded_lp(lp);
    benchmark::DoNotOptimize(last);
  }
  state.counters["feasible"] = last.feasible;
}
BENCHMARK(BM_BoundedLpTwentyFiveColumns)->Unit(benchmark::kMicrosecond);

// At the target: UPDATE and the deadband checks only.
void BM_MajorCycleInsideTheDeadband(benchmark::State& state) {
  Executive executive{VehicleConfig{}};
  testing::FakeVehicle vehicle;
  const Command command;
  for (auto _ : state) {
    vehicle.journal.clear();
    benchmark::DoNotOptimize(executive.major_cycle(&command, vehicle.devices));
  }
}
BENCHMARK(BM_MajorCycleInsideTheDeadband)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
