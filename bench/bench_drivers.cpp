// The device protocol's figures (docs/can.md, README):
//   BM_SocketCanFrames   frames per second through kernel SocketCAN on vcan0, one socket sending,
//                        another receiving; in tests/rig/vcan-run that is an emulated (TCG) guest,
//                        so the figure is only indicative. Fails without vcan0.
//   BM_MajorCycleLoopback one major cycle of the drivers with the node emulators on the loopback
//                        bus (SYNC, every answer, a worst-case load, the DACs): the CPU cost.
//   BM_BusLoad           the bus load of one major cycle computed from the frame set, worst-case
//                        bit stuffing, at 1 Mbit/s and 125 kbit/s (counters; no timing).
//   tests/rig/vcan-run build/bin/bench_drivers
#include <benchmark/benchmark.h>

#include <memory>
#include <system_error>
#include <vector>

#include "flatfloor/can/loopback.hpp"
#include "flatfloor/can/socketcan.hpp"
#include "flatfloor/drivers/device_network.hpp"
#include "flatfloor/drivers/protocol.hpp"
#include "flatfloor/plant/nodes.hpp"

namespace {

using namespace flatfloor;
using namespace std::chrono_literals;

void BM_SocketCanFrames(benchmark::State& state) {
  std::unique_ptr<can::SocketCanBus> tx, rx;
  try {
    tx = std::make_unique<can::SocketCanBus>("vcan0");
    rx = std::make_unique<can::SocketCanBus>("vcan0");
  } catch (const std::system_error& e) {
    state.SkipWithError("needs vcan0: run in tests/rig/vcan-run");
    return;
  }
  const auto frame = drivers::encode_counter_status(0x10, {0x5, 2, 1});
  const auto batch = static_cast<int>(state.range(0));
  std::int64_t frames = 0;
  for (auto _ : state) {
    for (int i = 0; i < batch; ++i) tx->send(frame);
    for (int got = 0; got < batch && rx->wait_readable(1000ms);)
      while (rx->receive()) ++got;
    frames += batch;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SocketCanFrames)->Arg(1)->Arg(32)->UseRealTime();

void BM_MajorCycleLoopback(benchmark::State& state) {
  can::LoopbackBus bus;
  const drivers::NetworkConfig config;
  std::chrono::nanoseconds now{0};
  auto& host = bus.open();
  plant::DownCounterNode counters(bus.open(), config.nodes.counters, config.heartbeat_period, 1ms);
  plant::DacNode dacs(bus.open(), config.nodes.dacs, config.heartbeat_period);
  plant::ResolverNode resolvers(bus.open(), config.nodes.resolvers, config.heartbeat_period);
  plant::InertialNode inertial(bus.open(), config.nodes.inertial, config.heartbeat_period);
  plant::NavigationNode navigation(bus.open(), config.nodes.navigation, config.heartbeat_period);
  const std::vector<plant::Node*> nodes{&counters, &dacs, &resolvers, &inertial, &navigation};
  drivers::DeviceNetwork net(host, config, [&] { return now; }, [&](std::chrono::milliseconds) {
    for (auto* n : nodes) n->poll();
    return true;
  });
  onboard::JetBuffer jets{};
  jets.fill(50);  // every channel: 20 CTR_LOAD frames, the worst case
  for (auto _ : state) {
    now += config.heartbeat_period;
    for (auto* n : nodes) n->advance(config.heartbeat_period);
    for (std::size_t s = 0; s < onboard::gyrbuf_samples; ++s) inertial.add_sample({1, 2, 3});
    net.sync();
    benchmark::DoNotOptimize(net.collect(20ms));
    net.devices().counters.load(jets);
    net.devices().dacs.set({100, -100, 5});
    for (auto* n : nodes) n->poll();
  }
  if (net.fault() != drivers::Fault::none) state.SkipWithError(drivers::to_string(net.fault()));
}
BENCHMARK(BM_MajorCycleLoopback);

// One major cycle's frames with every node present: SYNC; the answers (counter status, DAC
// output, resolver angles, 6 samples, the fix); a worst-case LDCTR of all 40 channels (20
// frames); the DAC write and its echo; the five heartbeats (period = major cycle).
int major_cycle_bits(int load_frames) {
  int bits = drivers::worst_case_bits(1);                                     // SYNC
  bits += drivers::worst_case_bits(8) + 2 * drivers::worst_case_bits(7);     // CTR, DAC, RES
  bits += static_cast<int>(onboard::gyrbuf_samples) * drivers::worst_case_bits(8);  // IMU_SAMPLE
  bits += drivers::worst_case_bits(7);                                       // NAV_FIX
  bits += load_frames * drivers::worst_case_bits(6);                         // CTR_LOAD
  bits += drivers::worst_case_bits(6) + drivers::worst_case_bits(7);         // DAC_SET + echo
  bits += 5 * drivers::worst_case_bits(1);                                   // heartbeats
  return bits;
}

void BM_BusLoad(benchmark::State& state) {
  const double cycle_s = 0.1;
  int bits = 0;
  for (auto _ : state) benchmark::DoNotOptimize(bits = major_cycle_bits(static_cast<int>(state.range(0))));
  state.counters["bits/cycle"] = bits;
  state.counters["load_1M_%"] = 100.0 * bits / (1e6 * cycle_s);
  state.counters["load_125k_%"] = 100.0 * bits / (125e3 * cycle_s);
  state.counters["cycle_time_1M_us"] = bits / 1.0;       // 1 bit = 1 us
  state.counters["cycle_time_125k_us"] = bits * 8.0;     // 1 bit = 8 us
}
// 20 load frames: all 40 channels; 2: a typical cycle (4 channels).
BENCHMARK(BM_BusLoad)->Arg(20)->Arg(2)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
