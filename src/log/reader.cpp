#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "flatfloor/link/crc32c.hpp"
#include "flatfloor/log/log.hpp"
#include "format.hpp"

namespace flatfloor::log {
namespace {

// Reads a declaration's fields in order; the first field that runs past the body ends the parse.
class Cursor {
 public:
  explicit Cursor(std::span<const std::uint8_t> body) : body_(body) {}
  bool u8(std::uint8_t& v) {
    if (left() < 1) return false;
    v = body_[at_++];
    return true;
  }
  bool u16(std::uint16_t& v) {
    if (left() < 2) return false;
    v = format::load16(body_.data() + at_);
    at_ += 2;
    return true;
  }
  bool text(std::string& v) {
    std::uint8_t size = 0;
    if (!u8(size) || left() < size) return false;
    v.assign(reinterpret_cast<const char*>(body_.data() + at_), size);
    at_ += size;
    return true;
  }
  std::size_t left() const { return body_.size() - at_; }

 private:
  std::span<const std::uint8_t> body_;
  std::size_t at_ = 0;
};

}  // namespace

Reader::Reader(const std::string& path) : path_(path), buffer_(64 * 1024) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    const int error = errno;
    throw std::runtime_error(fmt::format("log {}: cannot open: {}", path, std::strerror(error)));
  }
  const auto bad = [&path](std::string_view why) {
    return std::runtime_error(fmt::format("log {}: {}", path, why));
  };
  try {
    const std::size_t fixed = fill(format::file_header_fixed_bytes);
    const std::uint8_t* in = buffer_.data();
    if (fixed == 0) throw bad("empty file: not a flatfloor run log, which has its header from its creation");
    if (!std::equal(in, in + std::min(fixed, format::magic.size()), format::magic.begin()))
      throw bad("not a flatfloor run log: it does not start with the magic 89 46 46 4c 4f 47 0d 0a");
    if (fixed < format::file_header_fixed_bytes)
      throw bad(fmt::format("file header truncated: the file is {} bytes long", fixed));
    const std::uint16_t version = format::load16(in + 8);
    if (version != format_version)
      throw bad(fmt::format("format version {} is not supported: this build reads version {}", version,
                            format_version));
    const std::size_t producer = format::load16(in + 10);
    const std::size_t header = format::file_header_fixed_bytes + producer + format::crc_bytes;
    if (producer > max_name_bytes)
      throw bad(fmt::format("file header names a producer of {} bytes: expected at most {}", producer,
                            max_name_bytes));
    const std::size_t have = fill(header);
    in = buffer_.data();
    if (have < header)
      throw bad(fmt::format("file header truncated: {} of its {} bytes are there", have, header));
    const std::uint32_t stored = format::load32(in + header - format::crc_bytes);
    const std::uint32_t computed = link::crc32c({in, header - format::crc_bytes});
    if (stored != computed)
      throw bad(fmt::format("file header CRC-32C mismatch (stored 0x{:08x}, computed 0x{:08x}): damaged",
                            stored, computed));
    producer_.assign(reinterpret_cast<const char*>(in + format::file_header_fixed_bytes), producer);
    if (auto problem = format::name_problem("producer", producer_); !problem.empty())
      throw bad("file header: " + problem);
    begin_ = header;
    offset_ = header;
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

Reader::~Reader() { ::close(fd_); }

std::size_t Reader::fill(std::size_t need) {
  if (end_ - begin_ >= need || eof_) return end_ - begin_;
  if (buffer_.size() - begin_ < need) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
    if (buffer_.size() < need) buffer_.resize(std::max(need, 2 * buffer_.size()));
  }
  while (end_ - begin_ < need) {
    const ssize_t n = ::read(fd_, buffer_.data() + end_, buffer_.size() - end_);
    if (n < 0) {
      const int error = errno;
      if (error == EINTR) continue;
      throw std::runtime_error(fmt::format("log {}: read failed at byte offset {}: {}", path_,
                                           offset_ + (end_ - begin_), std::strerror(error)));
    }
    if (n == 0) {
      eof_ = true;
      break;
    }
    end_ += static_cast<std::size_t>(n);
  }
  return end_ - begin_;
}

bool Reader::stop(std::string why, bool torn_tail) {
  torn_tail_ = torn_tail;
  stop_offset_ = offset_;
  stop_record_ = records_ + 1;
  stop_reason_ = fmt::format(
      "log {}: record {} at byte offset {}: {}; the read stops there, after {} good records", path_,
      stop_record_, stop_offset_, why, records_);
  done_ = true;
  return false;
}

std::optional<Sample> Reader::next() {
  Sample sample;
  if (!next(sample)) return std::nullopt;
  return sample;
}

bool Reader::next(Sample& sample) {
  while (!done_) {
    const std::size_t have = fill(format::record_header_bytes);
    if (have == 0) {
      done_ = true;
      return false;
    }
    if (have < format::record_header_bytes)
      return stop(fmt::format("the file ends {} bytes into the record's {}-byte header: torn last record",
                              have, format::record_header_bytes),
                  true);
    const std::uint8_t* head = buffer_.data() + begin_;
    const std::size_t body_bytes = format::load32(head);
    const std::uint16_t type = format::load16(head + 4);
    const std::uint16_t id = format::load16(head + 6);
    if (body_bytes > format::max_record_body)
      return stop(fmt::format("body length {} is over the format's limit of {} bytes: corrupt length",
                              body_bytes, format::max_record_body));
    const std::size_t record = format::record_overhead + body_bytes;
    if (const std::size_t got = fill(record); got < record)
      return stop(fmt::format("the record is {} bytes long (body {}), the file ends {} bytes into it: torn "
                              "last record (or a damaged length)",
                              record, body_bytes, got),
                  true);
    const std::uint8_t* in = buffer_.data() + begin_;
    const std::uint32_t stored = format::load32(in + record - format::crc_bytes);
    const std::uint32_t computed = link::crc32c({in, record - format::crc_bytes});
    if (stored != computed)
      return stop(fmt::format("CRC-32C mismatch (stored 0x{:08x}, computed 0x{:08x}): corrupt record", stored,
                              computed));
    const std::span<const std::uint8_t> body(in + format::record_header_bytes, body_bytes);
    bool ok = false;
    if (type == format::type_declaration) {
      ok = read_declaration(id, body);
    } else if (type == format::type_sample) {
      ok = read_sample(id, body, sample);
    } else {
      return stop(fmt::format("unknown record type {}: version {} has 1 (declaration) and 2 (sample)", type,
                              format_version));
    }
    if (!ok) return false;
    begin_ += record;
    offset_ += record;
    ++records_;
    if (type == format::type_sample) return true;
  }
  return false;
}

bool Reader::read_declaration(StreamId id, std::span<const std::uint8_t> body) {
  if (id != streams_.size())
    return stop(fmt::format("declaration of stream id {} out of order: ids count up from 0, expected {}", id,
                            streams_.size()));
  Cursor cursor(body);
  StreamSpec spec;
  std::uint8_t flags = 0;
  std::uint16_t columns = 0;
  const auto truncated = [&](std::string_view field) {
    return stop(fmt::format("declaration body of {} bytes ends inside its {}", body.size(), field));
  };
  if (!cursor.u8(flags)) return truncated("flags");
  if ((flags & ~format::flag_bytes) != 0)
    return stop(fmt::format("declaration flags 0x{:02x} have unknown bits: version {} knows 0x01 (bytes)",
                            flags, format_version));
  spec.bytes = (flags & format::flag_bytes) != 0;
  if (!cursor.text(spec.name)) return truncated("stream name");
  if (!cursor.u16(columns)) return truncated("column count");
  // Checked before the columns are read, so a damaged count cannot make the reader allocate much.
  if (columns == 0 || columns > max_columns)
    return stop(
        fmt::format("stream {:?} declares {} columns: expected 1..{}", spec.name, columns, max_columns));
  spec.columns.resize(columns);
  for (std::size_t i = 0; i < columns; ++i) {
    if (!cursor.text(spec.columns[i].name)) return truncated(fmt::format("column {} name", i + 1));
    if (!cursor.text(spec.columns[i].unit)) return truncated(fmt::format("column {} unit", i + 1));
  }
  if (cursor.left() != 0)
    return stop(fmt::format("declaration of stream {:?} has {} bytes after its last column", spec.name,
                            cursor.left()));
  if (auto problem = format::spec_problem(spec); !problem.empty()) return stop("bad declaration: " + problem);
  for (const StreamSpec& known : streams_) {
    if (known.name == spec.name) return stop(fmt::format("stream {:?} is declared a second time", spec.name));
  }
  streams_.push_back(std::move(spec));
  return true;
}

bool Reader::read_sample(StreamId id, std::span<const std::uint8_t> body, Sample& sample) {
  if (id >= streams_.size())
    return stop(fmt::format("sample for undeclared stream id {} ({} streams declared)", id, streams_.size()));
  const StreamSpec& spec = streams_[id];
  if (body.size() < format::sample_head_bytes)
    return stop(fmt::format("sample of stream {:?} has a body of {} bytes: shorter than its {}-byte head",
                            spec.name, body.size(), format::sample_head_bytes));
  const std::size_t values = format::load16(body.data() + 8);
  if (values != spec.columns.size())
    return stop(fmt::format("sample of stream {:?} carries {} values, its declaration has {} columns",
                            spec.name, values, spec.columns.size()));
  const std::size_t head = format::sample_head_bytes + 8 * values;
  if (body.size() < head)
    return stop(fmt::format("sample of stream {:?} has a body of {} bytes: too short for its {} values",
                            spec.name, body.size(), values));
  const std::size_t bytes = body.size() - head;
  if (!spec.bytes && bytes != 0)
    return stop(fmt::format("sample of stream {:?} has {} bytes after its values, but the stream has none",
                            spec.name, bytes));
  if (bytes > max_sample_bytes)
    return stop(fmt::format("sample of stream {:?} carries {} bytes: over the limit of {}", spec.name, bytes,
                            max_sample_bytes));
  sample.stream = id;
  sample.t_ns = static_cast<std::int64_t>(format::load64(body.data()));
  sample.values.resize(values);
  for (std::size_t i = 0; i < values; ++i)
    sample.values[i] = format::load_double(body.data() + format::sample_head_bytes + 8 * i);
  sample.bytes.assign(body.begin() + static_cast<std::ptrdiff_t>(head), body.end());
  return true;
}

std::vector<Sample> read_stream(const std::string& path, std::string_view stream, std::string* warning) {
  Reader reader(path);
  const auto find = [&]() -> std::optional<StreamId> {
    for (std::size_t i = 0; i < reader.streams().size(); ++i) {
      if (reader.streams()[i].name == stream) return static_cast<StreamId>(i);
    }
    return std::nullopt;
  };
  std::optional<StreamId> wanted;
  std::vector<Sample> out;
  Sample sample;
  while (reader.next(sample)) {
    // Declarations come before samples, so the id is known by the first sample of the stream.
    if (!wanted) wanted = find();
    if (wanted && sample.stream == *wanted) out.push_back(sample);
  }
  if (!wanted) wanted = find();
  if (!wanted) {
    std::string names;
    for (const StreamSpec& spec : reader.streams()) names += (names.empty() ? "" : ", ") + spec.name;
    throw std::runtime_error(fmt::format("log {}: no stream {:?} in it (streams: {}){}{}", path, stream,
                                         names.empty() ? "none" : names,
                                         reader.stop_reason().empty() ? "" : "; ", reader.stop_reason()));
  }
  if (warning != nullptr) *warning = reader.stop_reason();
  return out;
}

}  // namespace flatfloor::log
