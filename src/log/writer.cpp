#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "flatfloor/link/crc32c.hpp"
#include "flatfloor/log/log.hpp"
#include "format.hpp"

namespace flatfloor::log {
namespace {

// Loops over partial writes and EINTR; returns how many bytes went out and errno (0 if all did).
std::pair<std::size_t, int> write_all(int fd, const std::uint8_t* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return {done, errno};
    }
    // write(2) of a non-zero count returns 0 only where no progress is possible; EIO says so.
    if (n == 0) return {done, EIO};
    done += static_cast<std::size_t>(n);
  }
  return {done, 0};
}

// What is wrong with a writer's producer or options, or empty.
std::string setup_problem(std::string_view producer, const WriterOptions& options) {
  if (auto problem = format::name_problem("producer", producer); !problem.empty()) return problem;
  if (options.queue_bytes != 0 && options.queue_bytes < WriterOptions::min_queue_bytes)
    return fmt::format("a queue of {} bytes: expected 0 or at least {}", options.queue_bytes,
                       WriterOptions::min_queue_bytes);
  return {};
}


}  // namespace

// The queue between flush() and the writer's thread: a ring of bytes, whole records pushed by
// flush() into what is free, written from its head by the thread, which holds the lock only to
// move the indices (never during write(2)). It owns the file descriptor, and outlives a writer
// whose destructor gave up on a stalled disk.
struct Writer::Queue {
  Queue(int file, std::string name, std::size_t bytes) : fd(file), path(std::move(name)), ring(bytes) {}
  ~Queue() { ::close(fd); }
  Queue(const Queue&) = delete;
  Queue& operator=(const Queue&) = delete;

  std::size_t room() const { return ring.size() - size; }
  // The lock held, n <= room().
  void push(const std::uint8_t* data, std::size_t n) {
    const std::size_t tail = (head + size) % ring.size();
    const std::size_t first = std::min(n, ring.size() - tail);
    std::memcpy(ring.data() + tail, data, first);
    std::memcpy(ring.data(), data + first, n - first);
    size += n;
  }
  static void run(const std::shared_ptr<Queue>& q);

  const int fd;
  const std::string path;
  std::mutex mutex;
  std::condition_variable changed;  // size, error, closing or finished changed
  std::vector<std::uint8_t> ring;
  std::size_t head = 0;
  std::size_t size = 0;
  int error = 0;  // errno of the write(2) that failed; the thread then stops
  bool closing = false;
  bool finished = false;
};

void Writer::Queue::run(const std::shared_ptr<Queue>& q) {
  std::unique_lock lock(q->mutex);
  for (;;) {
    q->changed.wait(lock, [&] { return q->size > 0 || q->closing; });
    if (q->size == 0) break;
    const std::size_t n = std::min(q->size, q->ring.size() - q->head);
    const std::uint8_t* data = q->ring.data() + q->head;
    lock.unlock();
    const auto [done, error] = write_all(q->fd, data, n);
    lock.lock();
    q->head = (q->head + done) % q->ring.size();
    q->size -= done;
    q->changed.notify_all();
    if (error != 0) {
      q->error = error;
      break;
    }
  }
  q->finished = true;
  q->changed.notify_all();
}

Writer::Writer(const std::string& path, std::string_view producer, WriterOptions options)
    : path_(path) {
  if (auto problem = setup_problem(producer, options); !problem.empty())
    throw std::invalid_argument(fmt::format("log {}: {}", path, problem));
  // O_EXCL: a run log is evidence, so an existing file (an earlier run's) is never touched.
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int error = errno;
    throw std::runtime_error(error == EEXIST
                                 ? fmt::format("log {}: already exists; a run log is never overwritten", path)
                                 : fmt::format("log {}: cannot create: {}", path, std::strerror(error)));
  }
  try {
    start(producer, options);
  } catch (...) {
    ::unlink(path.c_str());  // ours: O_EXCL created it just now
    throw;
  }
}

Writer::Writer(int fd, const std::string& name, std::string_view producer, WriterOptions options)
    : fd_(fd), path_(name) {
  if (auto problem = setup_problem(producer, options); !problem.empty()) {
    ::close(fd_);
    throw std::invalid_argument(fmt::format("log {}: {}", name, problem));
  }
  start(producer, options);
}

void Writer::start(std::string_view producer, const WriterOptions& options) {
  // Room for many records, so that a major cycle's worth rarely makes the buffer grow.
  buffer_.reserve(64 * 1024);
  buffer_.resize(format::file_header_fixed_bytes + producer.size() + format::crc_bytes);
  std::uint8_t* out = buffer_.data();
  std::memcpy(out, format::magic.data(), format::magic.size());
  format::store16(out + 8, format_version);
  format::store16(out + 10, static_cast<std::uint16_t>(producer.size()));
  std::memcpy(out + 12, producer.data(), producer.size());
  const std::size_t covered = buffer_.size() - format::crc_bytes;
  format::store32(out + covered, link::crc32c({out, covered}));
  // The header goes out at once, so that even a run that dies before its first flush leaves a log
  // that reads as empty rather than as damaged.
  const auto [done, error] = write_all(fd_, buffer_.data(), buffer_.size());
  if (error != 0) {
    ::close(fd_);
    throw std::runtime_error(
        fmt::format("log {}: cannot write the file header: {}", path_, std::strerror(error)));
  }
  buffer_.clear();
  if (options.queue_bytes == 0) return;
  when_full_ = options.when_full;
  // Declared now, not at the first drop, so that dropping allocates nothing.
  if (when_full_ == WriterOptions::WhenFull::drop)
    dropped_stream_ = add_stream(
        {std::string(dropped_stream_name), {{"samples", "count"}, {"record_bytes", "B"}}, false});
  queue_ = std::make_shared<Queue>(fd_, path_, options.queue_bytes);
  fd_ = -1;
  // Every signal blocked in the thread (it inherits the mask): a SIGTERM or SIGINT must reach the
  // program's own thread, whose waits it ends.
  sigset_t all;
  sigset_t before;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &before);
  try {
    // Detached: the thread holds the queue, so a destructor that gave up on a stalled write(2)
    // can return while the thread stays blocked in it.
    std::thread(Queue::run, queue_).detach();
  } catch (...) {
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
    throw;
  }
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
}

Writer::~Writer() {
  bool failed = false;
  try {
    flush();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s; the log's last records are lost\n", e.what());
    failed = true;
  }
  if (queue_) {
    std::unique_lock lock(queue_->mutex);
    queue_->closing = true;
    queue_->changed.notify_all();
    if (!queue_->changed.wait_for(lock, close_timeout, [&] { return queue_->finished; }))
      std::fprintf(stderr, "log %s: the disk has not taken the last %zu bytes in %lld s; they are lost\n",
                   path_.c_str(), queue_->size, static_cast<long long>(close_timeout.count()));
    else if (queue_->error != 0 && !failed)
      std::fprintf(stderr, "log %s: write failed with %zu bytes still queued: %s; the log's last records are lost\n",
                   path_.c_str(), queue_->size, std::strerror(queue_->error));
  }
  if (dropped_.samples > 0)
    std::fprintf(stderr,
                 "log %s: %llu samples (%llu bytes) dropped: the disk did not keep up with the queue "
                 "of %zu bytes (the stream log.dropped says when)\n",
                 path_.c_str(), static_cast<unsigned long long>(dropped_.samples),
                 static_cast<unsigned long long>(dropped_.bytes), queue_->ring.size());
  if (fd_ >= 0) ::close(fd_);
}

void Writer::append_record(std::uint16_t type, StreamId stream, std::size_t body_bytes) {
  // resize() within the capacity reached earlier does not allocate.
  buffer_.resize(buffer_.size() + format::record_overhead + body_bytes);
  std::uint8_t* record = buffer_.data() + buffer_.size() - format::record_overhead - body_bytes;
  format::store32(record, static_cast<std::uint32_t>(body_bytes));
  format::store16(record + 4, type);
  format::store16(record + 6, stream);
}

StreamId Writer::declare(const StreamSpec& spec) {
  if (spec.name == dropped_stream_name)
    throw std::invalid_argument(
        fmt::format("log {}: stream {:?} is the writer's own record of dropped samples", path_, spec.name));
  return add_stream(spec);
}

StreamId Writer::add_stream(const StreamSpec& spec) {
  if (auto problem = format::spec_problem(spec); !problem.empty())
    throw std::invalid_argument(fmt::format("log {}: {}", path_, problem));
  for (const StreamSpec& known : streams_) {
    if (known.name == spec.name)
      throw std::invalid_argument(fmt::format("log {}: stream {:?} is declared twice", path_, spec.name));
  }
  if (streams_.size() == format::max_streams)
    throw std::invalid_argument(
        fmt::format("log {}: stream {:?} would be stream {}: at most {} streams", path_, spec.name,
                    streams_.size() + 1, format::max_streams));
  const auto id = static_cast<StreamId>(streams_.size());
  std::size_t body = 1 + 1 + spec.name.size() + 2;
  for (const Column& column : spec.columns) body += 1 + column.name.size() + 1 + column.unit.size();
  append_record(format::type_declaration, id, body);
  std::uint8_t* out = buffer_.data() + buffer_.size() - format::crc_bytes - body;
  const auto put_text = [&out](const std::string& text) {
    *out++ = static_cast<std::uint8_t>(text.size());
    std::memcpy(out, text.data(), text.size());
    out += text.size();
  };
  *out++ = spec.bytes ? format::flag_bytes : 0;
  put_text(spec.name);
  format::store16(out, static_cast<std::uint16_t>(spec.columns.size()));
  out += 2;
  for (const Column& column : spec.columns) {
    put_text(column.name);
    put_text(column.unit);
  }
  const std::size_t record = format::record_overhead + body;
  std::uint8_t* start = buffer_.data() + buffer_.size() - record;
  format::store32(out, link::crc32c({start, record - format::crc_bytes}));
  streams_.push_back(spec);
  return id;
}

void Writer::write(StreamId stream, std::int64_t t_ns, std::span<const double> values,
                   std::span<const std::uint8_t> bytes) {
  if (stream >= streams_.size())
    throw std::invalid_argument(
        fmt::format("log {}: write to stream id {}, but {} streams are declared", path_, stream,
                    streams_.size()));
  const StreamSpec& spec = streams_[stream];
  if (values.size() != spec.columns.size())
    throw std::invalid_argument(fmt::format("log {}: stream {:?} has {} columns, a sample gave {} values",
                                            path_, spec.name, spec.columns.size(), values.size()));
  if (!spec.bytes && !bytes.empty())
    throw std::invalid_argument(
        fmt::format("log {}: stream {:?} carries no bytes, a sample gave {}", path_, spec.name,
                    bytes.size()));
  if (bytes.size() > max_sample_bytes)
    throw std::invalid_argument(fmt::format("log {}: stream {:?}: a sample of {} bytes, over the limit of {}",
                                            path_, spec.name, bytes.size(), max_sample_bytes));
  append_sample(stream, t_ns, values, bytes);
  last_t_ns_ = t_ns;
  if (buffer_.size() >= auto_flush_bytes) flush();
}

void Writer::append_sample(StreamId stream, std::int64_t t_ns, std::span<const double> values,
                           std::span<const std::uint8_t> bytes) {
  const std::size_t body = format::sample_head_bytes + 8 * values.size() + bytes.size();
  append_record(format::type_sample, stream, body);
  const std::size_t record = format::record_overhead + body;
  std::uint8_t* start = buffer_.data() + buffer_.size() - record;
  std::uint8_t* out = start + format::record_header_bytes;
  format::store64(out, static_cast<std::uint64_t>(t_ns));
  format::store16(out + 8, static_cast<std::uint16_t>(values.size()));
  out += format::sample_head_bytes;
  for (const double value : values) {
    format::store_double(out, value);
    out += 8;
  }
  if (!bytes.empty()) std::memcpy(out, bytes.data(), bytes.size());
  out += bytes.size();
  format::store32(out, link::crc32c({start, record - format::crc_bytes}));
}

void Writer::flush() {
  if (queue_) {
    enqueue();
    return;
  }
  const auto [done, error] = write_all(fd_, buffer_.data(), buffer_.size());
  // What went out is in the file for good; the rest is kept for the next try.
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(done));
  if (error != 0)
    throw std::runtime_error(fmt::format("log {}: write failed with {} bytes still buffered: {}", path_,
                                         buffer_.size(), std::strerror(error)));
}

void Writer::enqueue() {
  Queue& q = *queue_;
  std::unique_lock lock(q.mutex);
  const auto failed = [&] {
    return std::runtime_error(fmt::format("log {}: write failed with {} bytes still buffered: {}", path_,
                                          q.size + buffer_.size(), std::strerror(q.error)));
  };
  if (q.error != 0) throw failed();
  // The samples dropped since the last report are counted after this flush's samples, at the
  // last sample's time; a report that is dropped itself is made again, larger, next time.
  if (unreported_.samples > 0 && when_full_ == WriterOptions::WhenFull::drop) {
    const std::array<double, 2> v = {static_cast<double>(unreported_.samples),
                                     static_cast<double>(unreported_.bytes)};
    append_sample(*dropped_stream_, last_t_ns_, v, {});
  }
  if (buffer_.empty()) return;
  if (when_full_ == WriterOptions::WhenFull::wait) {
    std::size_t pushed = 0;
    while (pushed < buffer_.size()) {
      q.changed.wait(lock, [&] { return q.room() > 0 || q.finished; });
      if (q.finished) {
        buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pushed));
        throw failed();
      }
      const std::size_t n = std::min(q.room(), buffer_.size() - pushed);
      q.push(buffer_.data() + pushed, n);
      pushed += n;
      q.changed.notify_all();
    }
  } else if (buffer_.size() <= q.room()) {
    q.push(buffer_.data(), buffer_.size());
    q.changed.notify_all();
    unreported_ = {};
  } else {
    lock.unlock();
    drop_samples();
    return;
  }
  buffer_.clear();
}

// The queue has no room for the buffer: its samples go, its declarations stay (a stream's later
// samples need them) and wait for the next flush.
void Writer::drop_samples() {
  std::size_t kept = 0;
  for (std::size_t at = 0; at < buffer_.size();) {
    const std::size_t record = format::record_overhead + format::load32(buffer_.data() + at);
    const std::uint16_t type = format::load16(buffer_.data() + at + 4);
    const StreamId stream = format::load16(buffer_.data() + at + 6);
    if (type == format::type_declaration) {
      std::memmove(buffer_.data() + kept, buffer_.data() + at, record);
      kept += record;
    } else if (stream != dropped_stream_) {
      ++dropped_.samples;
      dropped_.bytes += record;
      ++unreported_.samples;
      unreported_.bytes += record;
    }
    at += record;
  }
  buffer_.resize(kept);
}

}  // namespace flatfloor::log
