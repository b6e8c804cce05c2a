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
  bool seen(std::string_view text) {
    const std::lock_guard lock(mutex_);
    return std::search(bytes_.begin(), bytes_.end(), text.begin(), text.end()) != bytes_.end();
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

  // The sink moves: the next flush that finds room takes the report (and the kept declaration).
  pipe.start();
  for (int n = 0; n < 1'000'000 && !pipe.seen(Writer::dropped_stream_name); ++n, ++k) {
    cycle(*writer, late, k);
    written += 10;
  }
  ASSERT_TRUE(pipe.seen(Writer::dropped_stream_name));
  for (int n = 0; n < 10; ++n, ++k) {
    cycle(*writer, late, k);
    written += 10;
  }
  const Dropped total = writer->dropped();
  writer.reset();

  const Bytes all = pipe.all();
  {
    std::ofstream out(path("received.fflog"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(all.data()), static_cast<std::streamsize>(all.size()));
  }
  Reader reader(path("received.fflog"));
  std::int64_t kept = 0;
  std::vector<double> reports;
  std::int64_t last_t = -1;
  std::int64_t late_samples = 0;
  Sample sample;
  while (reader.next(sample)) {
    const std::string& name = reader.streams()[sample.stream].name;
    EXPECT_GE(sample.t_ns, last_t) << "samples out of order";
    last_t = sample.t_ns;
    if (name == Writer::dropped_stream_name) {
      ASSERT_EQ(sample.values.size(), 2U);
      reports.push_back(sample.values[0]);
      continue;
    }
    ++kept;
    late_samples += name == "late";
    const auto k_of_t = sample.t_ns / 100'000'000;
    EXPECT_EQ(sample.values[0], double(k_of_t)) << "a record mixed with another";
    EXPECT_EQ(sample.values[1], double(sample.t_ns % 100'000'000));
  }
  EXPECT_EQ(reader.stop_reason(), "");
  EXPECT_EQ(kept + std::int64_t(total.samples), written);
  EXPECT_GT(late_samples, 0);
  ASSERT_FALSE(reports.empty());
  // The first report that got through counts at least every sample the stall dropped.
  EXPECT_GE(reports.front(), double(while_stalled.samples));
  double reported = 0;
  for (const double r : reports) reported += r;
  EXPECT_LE(reported, double(total.samples));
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

// SIGTERM and SIGINT end the program's waits only if they reach its own thread: the writer's
// thread blocks every signal (read from the kernel's view of each thread, /proc/self/task).
TEST_F(QueuedLog, ItsThreadTakesNoSignal) {
  const auto blocked = [](const std::filesystem::path& task) {
    std::ifstream status(task / "status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("SigBlk:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
    return 0ULL;
  };
  const auto self = std::filesystem::path("/proc/self/task") / std::to_string(::gettid());
  const auto mask_before = blocked(self);
  PipeReader pipe;
  pipe.start();
  Writer writer(pipe.write_fd(), "pipe", "flatfloor-test", {WriterOptions::min_queue_bytes, WhenFull::wait});
  EXPECT_EQ(blocked(self), mask_before) << "the caller's mask changed";
  // A thread starts with every signal blocked until it sets its own mask: judged once it has
  // written a sample.
  const StreamId s = writer.declare(state);
  cycle(writer, s, 0, 1);
  ASSERT_TRUE(pipe.received(113));  // the header (30), the declaration (37), the sample (46)
  const unsigned long long term_and_int = (1ULL << (SIGTERM - 1)) | (1ULL << (SIGINT - 1));
  int taking_none = 0;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    if (task.path() == self) continue;
    taking_none += (blocked(task.path()) & term_and_int) == term_and_int;
  }
  EXPECT_EQ(taking_none, 1);  // the writer's; the test's pipe reader takes them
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
