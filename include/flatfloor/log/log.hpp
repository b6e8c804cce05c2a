#pragma once
// The run log (docs/log.md): every frame and every sample with its timestamp, append-only, each
// record carrying a CRC-32C, so that a crash leaves at worst a torn last record, which the reader
// stops at and reports. Self-describing: a stream is declared (name, columns with units, whether
// its records carry raw bytes) before its first sample, so `flatfloor log csv` needs no schema.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace flatfloor::log {

// The format's limits (docs/log.md, "Limits"); the writer refuses past them, the reader stops.
inline constexpr std::uint16_t format_version = 1;
inline constexpr std::size_t max_columns = 1024;
inline constexpr std::size_t max_sample_bytes = 1U << 20;  // raw bytes of one sample: 1 MiB
inline constexpr std::size_t max_name_bytes = 255;         // stream, column, unit, producer

struct Column {
  std::string name;  // CSV header, e.g. "x"
  std::string unit;  // SI: "m", "rad", "m/s", "count", "" for none
};

struct StreamSpec {
  std::string name;             // e.g. "plant.state"; one CSV file per stream
  std::vector<Column> columns;  // every sample has exactly this many values (float64)
  bool bytes = false;           // samples also carry raw bytes (a frame), written as hex in CSV
};

using StreamId = std::uint16_t;

// Where the records go after flush(). By default flush() writes them itself (write(2) in the
// caller's thread). With a queue, a thread of the writer's own writes them, so that a stalled
// disk never stalls the caller's loop (the plant's and the executive's major cycle).
struct WriterOptions {
  std::size_t queue_bytes = 0;  // 0: no thread; else the queue's size (at least min_queue_bytes)
  // A full queue (the disk has not kept up): drop the samples flush() was given, counted and
  // recorded as the stream "log.dropped", and never wait (real time); or wait for room, so that
  // the log stays whole and a lockstep run's logs the same bytes every time.
  enum class WhenFull { drop, wait } when_full = WhenFull::drop;
  static constexpr std::size_t min_queue_bytes = 64 * 1024;
};

// The options of a run log written from a major-cycle loop (the plant's, the executive's):
// queued, 4 MiB (some 200 s of the plant's log, the larger, in real time); in lockstep waiting
// for room, in real time dropping.
inline WriterOptions loop_log_options(bool lockstep) {
  return {4U << 20, lockstep ? WriterOptions::WhenFull::wait : WriterOptions::WhenFull::drop};
}

// Samples a queued writer dropped because its queue was full.
struct Dropped {
  std::uint64_t samples = 0;
  std::uint64_t bytes = 0;  // their records' bytes
};

// Not thread-safe: one writer per producer, called from one thread.
class Writer {
 public:
  // Creates `path` (an existing file is an error: a log is never overwritten) and writes the file
  // header naming `producer` (e.g. "flatfloor-plant"). Throws std::runtime_error naming the file.
  Writer(const std::string& path, std::string_view producer, WriterOptions options = {});
  // The same into `fd`, open for writing (a pipe, a socket, a file), which the writer then owns;
  // `name` names it in messages.
  Writer(int fd, const std::string& name, std::string_view producer, WriterOptions options = {});
  // Flushes; an error then goes to stderr (a destructor cannot throw). A queued writer waits at
  // most close_timeout for the disk to take the queue, then says on stderr what is lost.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Declares a stream (a record in the file); throws std::invalid_argument for a duplicate name,
  // no columns, duplicate column names, or a name or unit docs/log.md does not allow (a stream
  // name is a file name: letters, digits, '.', '_', '-', not starting with '.'; "log.dropped" is
  // the writer's own).
  StreamId declare(const StreamSpec& spec);
  // One sample at t_ns (simulation time in lockstep, CLOCK_MONOTONIC in real time). Throws
  // std::invalid_argument if values.size() differs from the stream's columns, or bytes are given
  // to a stream without them. Does not allocate once the buffer has grown to the largest record.
  // Flushes by itself when more than auto_flush_bytes are buffered, so memory stays bounded if
  // the caller forgets; an I/O error then throws std::runtime_error as flush() does.
  void write(StreamId stream, std::int64_t t_ns, std::span<const double> values,
             std::span<const std::uint8_t> bytes = {});
  // Writes what is buffered to the file, or into the queue (once a major cycle, and at exit);
  // throws on an I/O error (a queued writer: the error its thread met). What the kernel did not
  // take stays buffered, so a later flush() continues the file exactly.
  void flush();
  Dropped dropped() const { return dropped_; }

  static constexpr std::size_t auto_flush_bytes = 1U << 20;
  static constexpr std::chrono::seconds close_timeout{10};
  static constexpr std::string_view dropped_stream_name = "log.dropped";

 private:
  struct Queue;
  void start(std::string_view producer, const WriterOptions& options);
  StreamId add_stream(const StreamSpec& spec);
  void append_record(std::uint16_t type, StreamId stream, std::size_t body_bytes);
  void append_sample(StreamId stream, std::int64_t t_ns, std::span<const double> values,
                     std::span<const std::uint8_t> bytes);
  void enqueue();
  void drop_samples();

  int fd_ = -1;
  std::string path_;
  std::vector<StreamSpec> streams_;
  std::vector<std::uint8_t> buffer_;
  // Queued writers only.
  std::shared_ptr<Queue> queue_;
  WriterOptions::WhenFull when_full_ = WriterOptions::WhenFull::drop;
  std::int64_t last_t_ns_ = 0;
  Dropped dropped_;
  Dropped unreported_;  // dropped, not yet in a log.dropped sample that reached the queue
  std::optional<StreamId> dropped_stream_;
};

struct Sample {
  StreamId stream = 0;
  std::int64_t t_ns = 0;
  std::vector<double> values;
  std::vector<std::uint8_t> bytes;
};

class Reader {
 public:
  // Opens and checks the file header; throws std::runtime_error naming the file and what is
  // wrong (not a flatfloor log, unsupported version, truncated or damaged header).
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::string& producer() const { return producer_; }
  // Declarations seen so far (a stream is declared before its first sample).
  const std::vector<StreamSpec>& streams() const { return streams_; }
  // The next sample, or nullopt at the end of the valid records. A torn or corrupt record ends
  // the read: stop_reason() then says where (byte offset, record number) and why.
  std::optional<Sample> next();
  // The same into `sample`, reusing its vectors' storage; false where next() gives nullopt.
  bool next(Sample& sample);
  const std::string& stop_reason() const { return stop_reason_; }  // empty: clean end of file
  // The read stopped at damage: anything but the end of the file or a torn last record (the
  // file ending inside a record, what a crash during a write leaves).
  bool damaged() const { return !stop_reason_.empty() && !torn_tail_; }
  // Where the read stopped, once stop_reason() is not empty: the byte offset of the bad record's
  // first byte (everything before it is good) and its number (records count from 1 after the
  // file header).
  std::uint64_t stop_offset() const { return stop_offset_; }
  std::uint64_t stop_record() const { return stop_record_; }

 private:
  std::size_t fill(std::size_t need);
  bool stop(std::string why, bool torn_tail = false);
  bool read_declaration(StreamId id, std::span<const std::uint8_t> body);
  bool read_sample(StreamId id, std::span<const std::uint8_t> body, Sample& sample);

  int fd_ = -1;
  std::string path_;
  std::string producer_;
  std::vector<StreamSpec> streams_;
  std::string stop_reason_;
  std::uint64_t offset_ = 0;  // file offset of buffer_[begin_]
  std::uint64_t records_ = 0;
  std::uint64_t stop_offset_ = 0;
  std::uint64_t stop_record_ = 0;
  bool torn_tail_ = false;
  bool done_ = false;
  bool eof_ = false;
  std::vector<std::uint8_t> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
};

// Every sample of `stream` in `path`, in file order (for the launcher's summary and tests).
// Throws std::runtime_error naming the file if it has no such stream. A torn or corrupt tail ends
// the samples; its stop_reason() goes to `warning` if given (empty if none).
std::vector<Sample> read_stream(const std::string& path, std::string_view stream,
                                std::string* warning = nullptr);

// `flatfloor log csv LOG DIR`: one CSV per stream, DIR/<stream>.csv, header "t [s],x [m],..."
// (a column without a unit is just its name), then "bytes" (hex) for a stream with bytes; t in
// seconds, exact to the nanosecond; values with 17 significant digits, NaN as "nan". Creates DIR
// if missing and overwrites CSVs of the same names there. Returns the files written, in
// declaration order; where the read stopped is reported through `warning` (empty if it read to
// the end) and `damaged` (if given: Reader::damaged()). Each CSV is an OutputFile (output.hpp).
// Throws std::runtime_error naming the file for a bad log header or a CSV that cannot be written.
std::vector<std::string> write_csvs(const std::string& log_path, const std::string& dir,
                                    std::string& warning, bool* damaged = nullptr);

}  // namespace flatfloor::log
