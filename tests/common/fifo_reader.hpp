#pragma once
// A FIFO with a reader draining it on a thread, for the tests of output files: what a writer put
// into the FIFO, and (the caller checks) whether the path is still a FIFO afterwards. The read end
// is open before the writer starts, so the writer's open never waits; a writer that never opens
// the FIFO (one that replaced it) leaves the text empty instead of hanging the test.

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace flatfloor::tests {

class FifoReader {
 public:
  explicit FifoReader(const std::filesystem::path& path) {
    if (::mkfifo(path.c_str(), 0644) != 0) ADD_FAILURE() << "mkfifo " << path;
    fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) ADD_FAILURE() << "cannot open " << path;
    reader_ = std::thread([this] {
      while (!writer_done_) {
        pollfd p{fd_, POLLIN, 0};
        ::poll(&p, 1, 20);
        drain();
      }
      drain();  // what the writer left in the pipe before it closed
    });
  }
  ~FifoReader() {
    if (reader_.joinable()) finish();
    ::close(fd_);
  }
  FifoReader(const FifoReader&) = delete;
  FifoReader& operator=(const FifoReader&) = delete;

  // Once the writer has finished (returned, or exited): everything it wrote.
  std::string finish() {
    writer_done_ = true;
    reader_.join();
    return text_;
  }

 private:
  void drain() {
    char buffer[4096];
    for (ssize_t n; (n = ::read(fd_, buffer, sizeof buffer)) > 0;)
      text_.append(buffer, static_cast<std::size_t>(n));
  }

  int fd_ = -1;
  std::atomic<bool> writer_done_{false};
  std::string text_;
  std::thread reader_;
};

}  // namespace flatfloor::tests
