// A queued writer (WriterOptions::queue_bytes): its thread writes, so a stalled disk never stalls
// the caller. The stall here is real: a pipe nobody reads, whose write(2) blocks in the kernel as
// a stalled filesystem's does.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <future>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "flatfloor/log/log.hpp"
#include "temp_dir.hpp"

namespace flatfloor::log {
namespace {

using Bytes = std::vector<std::uint8_t>;
using WhenFull = WriterOptions::WhenFull;

// Long enough that only a writer that blocks or a thread that never writes can miss it.
constexpr auto patience = std::chrono::seconds(60);

const StreamSpec state{"plant.state", {{"k", ""}, {"i", ""}, {"x", "m"}}, false};
const StreamSpec frames{"can", {{"id", ""}}, true};

class QueuedLog : public tests::TempDirTest {
 protected:
  QueuedLog() : TempDirTest("flatfloor-test-log-queue") {}
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
};

Bytes read_bytes(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// One major cycle's worth: `n` samples of `stream` at cycle k, each saying (k, i) so that a mixed
// or torn record shows.
void cycle(Writer& writer, StreamId stream, std::int64_t k, int n = 10) {
  for (int i = 0; i < n; ++i) {
    const std::array<double, 3> v = {double(k), double(i), 0.001 * double(k)};
    writer.write(stream, k * 100'000'000 + i, v);
  }
  writer.flush();
}

// A pipe's read end, read on a thread of its own once started, into bytes the test can look at.
class PipeReader {
 public:
  PipeReader() {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    read_fd_ = fds[0];
    write_fd_ = fds[1];
  }
  ~PipeReader() {
    if (thread_.joinable()) thread_.join();
    ::close(read_fd_);
  }
  PipeReader(const PipeReader&) = delete;
  PipeReader& operator=(const PipeReader&) = delete;

  int write_fd() const { return write_fd_; }  // the writer's, which owns it
  void start() {
    thread_ = std::thread([this] {
      std::array<std::uint8_t, 65536> chunk;
      for (;;) {
        const ssize_t n = ::read(read_fd_, chunk.data(), chunk.size());
        if (n <= 0) break;
        const std::lock_guard lock(mutex_);
        bytes_.insert(bytes_.end(), chunk.begin(), chunk.begin() + n);
        changed_.notify_all();
      }
      const std::lock_guard lock(mutex_);
      eof_ = true;
      changed_.notify_all();
    });
  }
  // Waits until at least n bytes have come; false if they did not within the patience.
  bool received(std::size_t n) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, patience, [&] { return bytes_.size() >= n; });
  }
  Bytes so_far() {
    const std::lock_guard lock(mutex_);
    return bytes_;
  }
  // Everything, once the writer's end is closed.
  Bytes all() {
    std::unique_lock lock(mutex_);
    if (!changed_.wait_for(lock, patience, [&] { return eof_; }))
      throw std::runtime_error("the writer's end of the pipe was never closed");
    return bytes_;
  }

 private:
  int read_fd_ = -1;
  int write_fd_ = -1;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable changed_;
  Bytes bytes_;
  bool eof_ = false;
};

// What a log's bytes (all, or those received so far: a torn tail ends them) hold.
struct Received {
  std::int64_t kept = 0;          // samples of the test's streams
  std::int64_t late = 0;          // ... of the stream "late"
  std::vector<double> reports;    // log.dropped's sample counts
  double reported = 0.0;          // their sum
  bool in_order = true;           // samples' times never decrease
  bool records_whole = true;      // each sample says its own time (no record mixed with another)
  std::string stop_reason;
};

Received parse(const Bytes& bytes, const std::string& file) {
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  Received got;
  Reader reader(file);
  std::int64_t last_t = -1;
  Sample sample;
  while (reader.next(sample)) {
    const std::string& name = reader.streams()[sample.stream].name;
    got.in_order = got.in_order && sample.t_ns >= last_t;
    last_t = sample.t_ns;
    if (name == Writer::dropped_stream_name) {
      got.reports.push_back(sample.values.at(0));
      got.reported += sample.values.at(0);
      continue;
    }
    ++got.kept;
    got.late += name == "late";
    got.records_whole = got.records_whole && sample.values[0] == double(sample.t_ns / 100'000'000) &&
                        sample.values[1] == double(sample.t_ns % 100'000'000);
  }
  got.stop_reason = reader.stop_reason();
  return got;
}

// Lockstep's mode: every byte an unqueued writer writes, in the same order, also through a queue
// smaller than one burst (pushed piece by piece as the thread makes room).
TEST_F(QueuedLog, WaitingForRoomKeepsTheLogByteForByte) {
  const auto write = [&](Writer&& writer) {
    const StreamId s = writer.declare(state);
    const StreamId f = writer.declare(frames);
    for (std::int64_t k = 0; k < 500; ++k) {
      const std::array<std::uint8_t, 8> data = {std::uint8_t(k), 1, 2, 3, 4, 5, 6, 7};
      const double id = 0x100 + k % 7;
      writer.write(f, k * 100'000'000, {&id, 1}, data);
      cycle(writer, s, k, k == 250 ? 5000 : 10);  // one burst of 230 kB
    }
  };
  write(Writer(path("plain.fflog"), "flatfloor-test"));
  write(Writer(path("queued.fflog"), "flatfloor-test", {WriterOptions::min_queue_bytes, WhenFull::wait}));
  const Bytes plain = read_bytes(path("plain.fflog"));
  EXPECT_GT(plain.size(), 400'000U);
  EXPECT_EQ(read_bytes(path("queued.fflog")), plain);
}

// Real time's mode. The sink stalls: every flush still returns, the samples that found no room
// are dropped and counted, and the declarations are kept. Once the sink moves again the log goes
// on, reads clean, and says in log.dropped how many samples went.
TEST_F(QueuedLog, AStalledSinkNeverStallsTheCycle) {
  PipeReader pipe;
  auto writer = std::make_unique<Writer>(pipe.write_fd(), "stalled pipe", "flatfloor-test",
                                         WriterOptions{WriterOptions::min_queue_bytes, WhenFull::drop});
  const StreamId s = writer->declare(state);
  std::int64_t written = 0;
  std::int64_t k = 0;
  StreamId late = 0;
  // 2000 cycles of 460 bytes: 920 kB into a 64 kB pipe and a 64 kB queue, nothing read.
  auto stalled = std::async(std::launch::async, [&] {
    for (; k < 2000; ++k) {
      if (k == 1000) late = writer->declare({"late", {{"k", ""}, {"i", ""}, {"x", "m"}}, false});
      cycle(*writer, k < 1000 ? s : late, k);
      written += 10;
    }
  });
  if (stalled.wait_for(patience) != std::future_status::ready) {
    pipe.start();  // so that the test ends, failed, rather than hangs
    stalled.wait();
    FAIL() << "a flush waited for the stalled sink";
  }
  const Dropped while_stalled = writer->dropped();
  EXPECT_GT(while_stalled.samples, 15'000U);
  EXPECT_EQ(while_stalled.bytes, while_stalled.samples * 46);  // 12 + 10 + 3 x 8 bytes a record

  // The sink moves: a flush that finds room takes the report of what went before it (which can
  // have been in part while the thread still emptied the ring into the pipe). Flushed on until
  // everything the stall dropped has been reported.
  pipe.start();
  bool reported_all = false;
  for (int n = 1; n <= 100'000 && !reported_all; ++n, ++k) {
    cycle(*writer, late, k);
    written += 10;
    if (n % 50 != 0) continue;
    const Bytes so_far = pipe.so_far();
    reported_all = so_far.size() > 30 &&  // the file header, 30 bytes, whole
                   parse(so_far, path("so-far.fflog")).reported >= double(while_stalled.samples);
  }
  ASSERT_TRUE(reported_all);
  const Dropped total = writer->dropped();
  writer.reset();

  const Received got = parse(pipe.all(), path("received.fflog"));
  EXPECT_EQ(got.stop_reason, "");
  EXPECT_TRUE(got.in_order);
  EXPECT_TRUE(got.records_whole);
  EXPECT_EQ(got.kept + std::int64_t(total.samples), written);
  EXPECT_GT(got.late, 0);  // the stream declared during the stall, its declaration kept
  EXPECT_GE(got.reported, double(while_stalled.samples));
  EXPECT_LE(got.reported, double(total.samples));
}

// The thread's write(2) fails (the reader went away): the caller's next flush throws, naming the
// log and the error, as an unqueued flush would.
TEST_F(QueuedLog, TheThreadsWriteErrorIsThrownByAFlush) {
  const auto old_handler = ::signal(SIGPIPE, SIG_IGN);
  for (const WhenFull mode : {WhenFull::drop, WhenFull::wait}) {
    auto pipe = std::make_unique<PipeReader>();
    Writer writer(pipe->write_fd(), "the recorder's pipe", "flatfloor-test",
                  {WriterOptions::min_queue_bytes, mode});
    const StreamId s = writer.declare(state);
    pipe.reset();  // the read end closed: EPIPE from here on
    std::string error;
    const auto deadline = std::chrono::steady_clock::now() + patience;
    for (std::int64_t k = 0; error.empty() && std::chrono::steady_clock::now() < deadline; ++k) {
      try {
        cycle(writer, s, k);
      } catch (const std::runtime_error& e) {
        error = e.what();
      }
    }
    EXPECT_NE(error.find("log the recorder's pipe: write failed"), std::string::npos) << error;
    EXPECT_NE(error.find("Broken pipe"), std::string::npos) << error;
  }
  ::signal(SIGPIPE, old_handler);
}

// A thread's blocked signals as the kernel shows them.
unsigned long long blocked_signals(const std::filesystem::path& task) {
  std::ifstream status(task / "status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("SigBlk:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
  return 0;
}

unsigned long long bit(int signal) { return 1ULL << (signal - 1); }

// SIGTERM and SIGINT end the program's waits only if they reach its own thread: the writer's
// thread blocks every signal (read from the kernel's view of each thread, /proc/self/task).
TEST_F(QueuedLog, ItsThreadTakesNoSignal) {
  const auto self = std::filesystem::path("/proc/self/task") / std::to_string(::gettid());
  {
    // Under qemu-user /proc shows the emulator's host threads, whose masks are not the program's.
    sigset_t usr2;
    sigset_t before;
    sigemptyset(&usr2);
    sigaddset(&usr2, SIGUSR2);
    ::pthread_sigmask(SIG_BLOCK, &usr2, &before);
    const bool shown = (blocked_signals(self) & bit(SIGUSR2)) != 0;
    ::pthread_sigmask(SIG_SETMASK, &before, nullptr);
    if (!shown) GTEST_SKIP() << "this thread's mask does not show in " << self << " (qemu-user?)";
  }
  const auto mask_before = blocked_signals(self);
  PipeReader pipe;
  pipe.start();
  const auto tasks = [] {
    std::set<std::filesystem::path> out;
    for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) out.insert(task);
    return out;
  };
  const auto before = tasks();  // the test's own, its pipe reader's, a sanitizer's
  Writer writer(pipe.write_fd(), "pipe", "flatfloor-test", {WriterOptions::min_queue_bytes, WhenFull::wait});
  EXPECT_EQ(blocked_signals(self), mask_before) << "the caller's mask changed";
  // A thread starts with every signal blocked until it sets the mask it was given: judged once
  // it has written a sample.
  cycle(writer, writer.declare(state), 0, 1);
  ASSERT_TRUE(pipe.received(113));  // the header (30), the declaration (37), the sample (46)
  int writers = 0;
  for (const auto& task : tasks()) {
    if (before.count(task)) continue;
    ++writers;
    EXPECT_EQ(blocked_signals(task) & (bit(SIGTERM) | bit(SIGINT)), bit(SIGTERM) | bit(SIGINT)) << task;
  }
  EXPECT_EQ(writers, 1);
}

TEST_F(QueuedLog, RefusesWhatItCannotDo) {
  EXPECT_THROW(Writer(path("small.fflog"), "flatfloor-test", {1000, WhenFull::drop}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path("small.fflog")));
  Writer writer(path("own.fflog"), "flatfloor-test", {WriterOptions::min_queue_bytes, WhenFull::drop});
  try {
    writer.declare({std::string(Writer::dropped_stream_name), {{"samples", "count"}}, false});
    ADD_FAILURE() << "a stream named log.dropped was declared";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the writer's own record of dropped samples"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace flatfloor::log
