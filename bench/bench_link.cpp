// Link benchmarks: codec throughput, pty round trip, and the link budget of one major cycle.
//   build/bin/bench_link
// The budget figures (bytes per cycle, uplink share) are exact numbers from the encoder, reported
// as counters; the timings are indicative of this machine only.

#include <benchmark/benchmark.h>

#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <array>
#include <stdexcept>
#include <vector>

#include "flatfloor/can/loopback.hpp"
#include "flatfloor/link/crc32c.hpp"
#include "flatfloor/link/isotp.hpp"
#include "flatfloor/link/receiver.hpp"
#include "flatfloor/link/serial_framing.hpp"
#include "flatfloor/link/serial_port.hpp"

namespace {

using namespace flatfloor;
using namespace flatfloor::link;

const MessageFormat format{};
const Command command{0.5, 12.345, 6.789, 0.3, -0.1, 0.05, CommandMode::position};

Telemetry telemetry() {
  Telemetry t;
  t.x = 12.345;
  t.y = 6.789;
  t.major_cycle = 1234;
  return t;
}

std::vector<std::uint8_t> serial_stream(const Message& m, int frames) {
  Sender sender(format);
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < frames; ++i) {
    Frame f;
    sender.prepare(m, f);
    std::array<std::uint8_t, max_serial_bytes> out{};
    const std::size_t n = encode_serial(f, out);
    stream.insert(stream.end(), out.begin(), out.begin() + static_cast<long>(n));
  }
  return stream;
}

void encode(benchmark::State& state, const Message& m) {
  Sender sender(format);
  std::array<std::uint8_t, max_serial_bytes> out{};
  std::size_t bytes = 0;
  for (auto _ : state) {
    Frame f;
    sender.prepare(m, f);
    const std::size_t n = encode_serial(f, out);
    benchmark::DoNotOptimize(out.data());
    bytes += n;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

void decode(benchmark::State& state, const Message& m) {
  const std::vector<std::uint8_t> stream = serial_stream(m, 1000);
  std::size_t accepted = 0;
  for (auto _ : state) {
    SerialDeframer deframer;
    Receiver receiver(format, Direction::both);
    deframer.feed(stream, receiver.counters(), [&](std::span<const std::uint8_t> block) {
      if (receiver.accept(block)) ++accepted;
    });
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(accepted), benchmark::Counter::kIsRate);
}

void BM_EncodeCommand(benchmark::State& state) { encode(state, command); }
void BM_EncodeTelemetry(benchmark::State& state) { encode(state, telemetry()); }
void BM_DecodeCommand(benchmark::State& state) { decode(state, command); }
void BM_DecodeTelemetry(benchmark::State& state) { decode(state, telemetry()); }
BENCHMARK(BM_EncodeCommand);
BENCHMARK(BM_EncodeTelemetry);
BENCHMARK(BM_DecodeCommand);
BENCHMARK(BM_DecodeTelemetry);

// crc32c as the link and the log call it (the hardware's instructions where the CPU has them)
// against the table method it replaced, in one run.
void crc(benchmark::State& state, Crc32cFunction method) {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(state.range(0)), 0x5A);
  for (auto _ : state) benchmark::DoNotOptimize(method(bytes));
  state.SetBytesProcessed(state.iterations() * state.range(0));
}
BENCHMARK_CAPTURE(crc, Crc32c, crc32c)->Arg(64)->Arg(256)->Arg(4096);
BENCHMARK_CAPTURE(crc, Crc32cTable, crc32c_table)->Arg(64)->Arg(256)->Arg(4096);

// A command frame out through the termios transport, echoed back by the pty master, received and
// accepted: one iteration is one round trip.
void BM_PtyRoundTrip(benchmark::State& state) {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    state.SkipWithError("openpty failed");
    return;
  }
  SerialPort port(SerialConfig{name});
  if (!port.reopen()) {
    state.SkipWithError(port.last_error().c_str());
    return;
  }
  Sender sender(format);
  Receiver receiver(format, Direction::uplink);
  SerialDeframer deframer;
  std::array<std::uint8_t, 512> buffer{};
  for (auto _ : state) {
    Frame f;
    sender.prepare(command, f);
    std::array<std::uint8_t, max_serial_bytes> out{};
    const std::size_t n = encode_serial(f, out);
    port.write(std::span<const std::uint8_t>(out.data(), n));
    std::size_t echoed = 0;
    while (echoed < n) {
      pollfd p{master, POLLIN, 0};
      poll(&p, 1, 1000);
      const ssize_t r = read(master, buffer.data(), buffer.size());
      if (r > 0) {
        write(master, buffer.data(), static_cast<std::size_t>(r));
        echoed += static_cast<std::size_t>(r);
      }
    }
    bool done = false;
    while (!done && port.wait_readable(1000)) {
      const std::size_t r = port.read(buffer);
      deframer.feed(std::span<const std::uint8_t>(buffer.data(), r), receiver.counters(),
                    [&](std::span<const std::uint8_t> block) { done = receiver.accept(block).has_value(); });
    }
  }
  close(slave);
  close(master);
}
BENCHMARK(BM_PtyRoundTrip)->Unit(benchmark::kMicrosecond)->UseRealTime();

// A command through ISO-TP on the loopback bus (first frame, flow control, three consecutive).
void BM_IsoTpLoopbackCommand(benchmark::State& state) {
  can::LoopbackBus bus([] { return std::chrono::nanoseconds(0); });
  IsoTpChannel mainframe(bus.open(), IsoTpConfig{0x100, 0x101});
  IsoTpChannel tom_b(bus.open(), IsoTpConfig{0x101, 0x100});
  Frame f;
  Sender(format).prepare(command, f);
  std::array<std::uint8_t, max_frame_bytes> pdu{};
  const std::size_t n = encode_frame(f, pdu);
  const IsoTpClock::time_point now{};
  for (auto _ : state) {
    mainframe.send(std::span<const std::uint8_t>(pdu.data(), n), now);
    bool got = false;
    while (!got) {
      tom_b.poll(now, [&](std::span<const std::uint8_t>) { got = true; });
      mainframe.poll(now, [](std::span<const std::uint8_t>) {});
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
BENCHMARK(BM_IsoTpLoopbackCommand);

// The link budget of one major cycle (report line 6757: 0.1 s): one command up, one telemetry down.
void BM_LinkBudgetPerMajorCycle(benchmark::State& state) {
  std::size_t up = 0;
  std::size_t down = 0;
  std::size_t up_frame = 0;
  std::size_t down_frame = 0;
  for (auto _ : state) {
    up = serial_stream(command, 1).size();
    down = serial_stream(telemetry(), 1).size();
    Frame f;
    Sender(format).prepare(command, f);
    std::array<std::uint8_t, max_frame_bytes> b{};
    up_frame = encode_frame(f, b);
    Sender(format).prepare(telemetry(), f);
    down_frame = encode_frame(f, b);
  }
  const double cycle_hz = 10.0;
  state.counters["serial_up_bytes"] = static_cast<double>(up);
  state.counters["serial_down_bytes"] = static_cast<double>(down);
  state.counters["command_overhead_bytes"] = static_cast<double>(up - 14);
  state.counters["uplink_share_10kbps_pct"] = 100.0 * static_cast<double>(up) * 8 * cycle_hz / 10e3;
  state.counters["downlink_share_1Mbps_pct"] = 100.0 * static_cast<double>(down) * 8 * cycle_hz / 1e6;
  state.counters["can_up_frames"] = static_cast<double>(isotp_frame_count(up_frame));
  state.counters["can_down_frames"] = static_cast<double>(isotp_frame_count(down_frame));
}
BENCHMARK(BM_LinkBudgetPerMajorCycle)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
