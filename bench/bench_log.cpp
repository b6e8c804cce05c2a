// Run-log benchmarks: how fast the writer takes samples (a state vector, the 40 counter loads, a
// 72-byte frame), and how fast a log is read back and turned into CSVs.
//   build/bin/bench_log
// Files go to a fresh folder under the system's temporary directory, removed at the end. The
// write figures include the write(2) of each flush (every 100 records, about a major cycle's
// worth); none includes an fsync, which the writer does not do. Timings are this machine's only.

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "flatfloor/log/log.hpp"

namespace {

using namespace flatfloor::log;
namespace fs = std::filesystem;

fs::path bench_dir() {
  static const fs::path dir = [] {
    auto d = fs::temp_directory_path() / ("flatfloor-bench-log-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string fresh_log() {
  static int n = 0;
  return (bench_dir() / ("run-" + std::to_string(n++) + ".fflog")).string();
}

StreamSpec numbered(const std::string& name, const std::string& prefix, int columns, const std::string& unit,
                    bool bytes = false) {
  StreamSpec spec{name, {}, bytes};
  for (int c = 1; c <= columns; ++c) spec.columns.push_back({prefix + std::to_string(c), unit});
  return spec;
}

// Record sizes (docs/log.md): 12 bytes of header and CRC, 10 of sample head, 8 per value, bytes.
constexpr std::size_t record_bytes(std::size_t values, std::size_t bytes) { return 22 + 8 * values + bytes; }

void write_samples(benchmark::State& state, int values, std::size_t frame_bytes) {
  const std::string path = fresh_log();
  {
    Writer writer(path, "bench");
    const StreamId id = writer.declare(numbered("s", "v", values, "m", frame_bytes > 0));
    std::vector<double> v(static_cast<std::size_t>(values), 0.125);
    const std::vector<std::uint8_t> frame(frame_bytes, 0xA5);
    std::int64_t t = 0;
    for (auto _ : state) {
      v[0] = static_cast<double>(t);
      writer.write(id, t, v, frame);
      if (++t % 100 == 0) writer.flush();
    }
    writer.flush();
  }
  state.SetItemsProcessed(state.iterations());
  const std::size_t bytes = record_bytes(static_cast<std::size_t>(values), frame_bytes);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes));
  fs::remove(path);
}

void BM_WriteState(benchmark::State& state) { write_samples(state, 11, 0); }
void BM_WriteCounters(benchmark::State& state) { write_samples(state, 40, 0); }
void BM_WriteFrame(benchmark::State& state) { write_samples(state, 1, 72); }
BENCHMARK(BM_WriteState);
BENCHMARK(BM_WriteCounters);
BENCHMARK(BM_WriteFrame);

// A run of 100 s at 100 Hz: state, counters and two frames per step (80 000 records, ~9 MB).
const std::string& sample_log() {
  static const std::string path = [] {
    const std::string p = fresh_log();
    Writer writer(p, "bench");
    const StreamId s = writer.declare(numbered("plant.state", "v", 11, "m"));
    const StreamId c = writer.declare(numbered("plant.counters", "ch", 40, "count"));
    const StreamId f = writer.declare(numbered("link.frames", "seq", 1, "", true));
    std::vector<double> state(11), loads(40);
    std::array<std::uint8_t, 72> frame{};
    for (int k = 0; k < 20'000; ++k) {
      const std::int64_t t = k * 10'000'000LL;
      for (std::size_t i = 0; i < state.size(); ++i) state[i] = 0.001 * k + static_cast<double>(i) / 3;
      loads[static_cast<std::size_t>(k % 40)] = k;
      writer.write(s, t, state);
      writer.write(c, t, loads);
      const double seq = k;
      writer.write(f, t, {&seq, 1}, frame);
      writer.write(f, t + 1, {&seq, 1}, frame);
      if (k % 100 == 0) writer.flush();
    }
    return p;
  }();
  return path;
}

void BM_Read(benchmark::State& state) {
  const std::string& path = sample_log();
  std::int64_t records = 0;
  for (auto _ : state) {
    Reader reader(path);
    Sample sample;
    while (reader.next(sample)) {
      benchmark::DoNotOptimize(sample.values.data());
      ++records;
    }
  }
  state.SetItemsProcessed(records);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(path)));
}
BENCHMARK(BM_Read)->Unit(benchmark::kMillisecond);

void BM_ToCsv(benchmark::State& state) {
  const std::string& path = sample_log();
  const std::string dir = (bench_dir() / "csv").string();
  std::int64_t records = 0;
  std::string warning;
  for (auto _ : state) {
    write_csvs(path, dir, warning);
    records += 80'000;
  }
  state.SetItemsProcessed(records);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(path)));
  std::uintmax_t csv_bytes = 0;
  for (const auto& entry : fs::directory_iterator(dir)) csv_bytes += entry.file_size();
  state.counters["csv_MB"] = static_cast<double>(csv_bytes) / 1e6;
}
BENCHMARK(BM_ToCsv)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  fs::remove_all(bench_dir());
  return 0;
}
