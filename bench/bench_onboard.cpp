// The cost of one major cycle of the TOM-B executive (report ch. 4.3) on this machine, against the
// in-process fake devices: UPDATE, CMDFIX, DECISN, THRSTR, FIRE and MOTORS with the vehicle data of
// config/vehicle.toml (the built-in defaults). Reported in microseconds; never run by the tests.

#include <benchmark/benchmark.h>

#include "fakes.hpp"
#include "flatfloor/onboard/executive.hpp"

namespace {

using namespace flatfloor;
using namespace flatfloor::onboard;

// The ch. 4.5 run's command, +5 cm along x and a 30 degree yaw, with the vehicle held at the
// origin by the fakes: every cycle plans and loads thrusters and drives the motors.
void BM_MajorCycleFiring(benchmark::State& state) {
  Executive executive{VehicleConfig{}};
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
BENCHMARK(BM_MajorCycleFiring)->Unit(benchmark::kMicrosecond);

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
