#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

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

}  // namespace

Writer::Writer(const std::string& path, std::string_view producer) : path_(path) {
  if (auto problem = format::name_problem("producer", producer); !problem.empty())
    throw std::invalid_argument(fmt::format("log {}: {}", path, problem));
  // O_EXCL: a run log is evidence, so an existing file (an earlier run's) is never touched.
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int error = errno;
    throw std::runtime_error(error == EEXIST
                                 ? fmt::format("log {}: already exists; a run log is never overwritten", path)
                                 : fmt::format("log {}: cannot create: {}", path, std::strerror(error)));
  }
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
    ::unlink(path.c_str());  // ours: O_EXCL created it just now
    throw std::runtime_error(
        fmt::format("log {}: cannot write the file header: {}", path, std::strerror(error)));
  }
  buffer_.clear();
}

Writer::~Writer() {
  try {
    flush();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s; the log's last records are lost\n", e.what());
  }
  ::close(fd_);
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
  if (buffer_.size() >= auto_flush_bytes) flush();
}

void Writer::flush() {
  const auto [done, error] = write_all(fd_, buffer_.data(), buffer_.size());
  // What went out is in the file for good; the rest is kept for the next try.
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(done));
  if (error != 0)
    throw std::runtime_error(fmt::format("log {}: write failed with {} bytes still buffered: {}", path_,
                                         buffer_.size(), std::strerror(error)));
}

}  // namespace flatfloor::log
