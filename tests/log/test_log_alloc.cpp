// Writer::write() runs in every cycle of the real-time loops: once its buffer has grown to a
// major cycle's worth, writing and flushing allocate nothing. This program counts every operator
// new (replaced for the whole test binary).

#include <gtest/gtest.h>

#include "count_new.hpp"

#include <array>
#include <cstdint>

#include "flatfloor/log/log.hpp"
#include "temp_dir.hpp"

using flatfloor::tests::allocations;

namespace flatfloor::log {
namespace {

class RunLogAllocation : public tests::TempDirTest {
 protected:
  RunLogAllocation() : TempDirTest("flatfloor-test-log-alloc") {}
};

// One major cycle as the plant logs it: the state, the 40 counter loads and a few frames.
void cycle(Writer& writer, StreamId state, StreamId counters, StreamId frames, int k) {
  std::array<double, 11> x{};
  x.fill(0.001 * k);
  writer.write(state, k * 100'000'000LL, x);
  std::array<double, 40> loads{};
  loads[static_cast<std::size_t>(k % 40)] = k;
  writer.write(counters, k * 100'000'000LL, loads);
  std::array<std::uint8_t, 72> frame{};
  const double seq = k;
  for (int f = 0; f < 4; ++f) {
    const auto bytes = std::span(frame).first(static_cast<std::size_t>(8 + 16 * f));
    writer.write(frames, k * 100'000'000LL + f, {&seq, 1}, bytes);
  }
  writer.flush();
}

void expect_no_allocation_once_warm(const std::string& path, WriterOptions options) {
  Writer writer(path, "flatfloor-test", options);
  StreamSpec state{"plant.state", {}, false};
  for (int c = 0; c < 11; ++c) state.columns.push_back({"v" + std::to_string(c), ""});
  StreamSpec counters{"plant.counters", {}, false};
  for (int c = 1; c <= 40; ++c) counters.columns.push_back({"ch" + std::to_string(c), "count"});
  const StreamId s = writer.declare(state);
  const StreamId c = writer.declare(counters);
  const StreamId f = writer.declare({"link.downlink", {{"seq", ""}}, true});
  for (int k = 0; k < 10; ++k) cycle(writer, s, c, f, k);

  const long before = allocations.load();
  for (int k = 10; k < 2010; ++k) cycle(writer, s, c, f, k);
  EXPECT_EQ(allocations.load() - before, 0);
}

TEST_F(RunLogAllocation, WriteAndFlushAllocateNothingOnceWarm) {
  expect_no_allocation_once_warm((dir_ / "run.fflog").string(), {});
  // The counter does see the library's allocations (a reader's buffer, say).
  const long at_reader = allocations.load();
  Reader reader((dir_ / "run.fflog").string());
  EXPECT_GT(allocations.load(), at_reader);
}

// The writer's thread and its queue are made when the writer is; a flush only copies into it, and
// a flush that finds the queue full (the small one, written faster than a disk takes it) drops
// without allocating either.
TEST_F(RunLogAllocation, AQueuedWritersFlushAllocatesNothing) {
  using WhenFull = WriterOptions::WhenFull;
  expect_no_allocation_once_warm((dir_ / "drop.fflog").string(), {8U << 20, WhenFull::drop});
  expect_no_allocation_once_warm((dir_ / "small.fflog").string(),
                                 {WriterOptions::min_queue_bytes, WhenFull::drop});
  expect_no_allocation_once_warm((dir_ / "wait.fflog").string(), {1U << 20, WhenFull::wait});
}

}  // namespace
}  // namespace flatfloor::log
