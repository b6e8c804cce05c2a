#include "csv_output.hpp"

#include <algorithm>
#include <charconv>

namespace flatfloor::mainframe {

namespace {
// Rows accumulate up to this much before one write to the stream.
constexpr std::size_t buffer_bytes = 64 * 1024;
// The longest shortest form of a double, "-2.2250738585072014e-308", is 24 characters; a long's
// is 20.
constexpr std::size_t number_bytes = 32;
}  // namespace

CsvWriter::CsvWriter(std::ostream& out) : out_(out), buffer_(buffer_bytes) {}

void CsvWriter::flush() {
  out_.write(buffer_.data(), static_cast<std::streamsize>(used_));
  used_ = 0;
}

void CsvWriter::make_room(std::size_t bytes) {
  if (buffer_.size() - used_ < bytes) flush();
}

void CsvWriter::append(std::string_view text) {
  make_room(text.size());
  if (text.size() > buffer_.size()) {
    out_.write(text.data(), static_cast<std::streamsize>(text.size()));
    return;
  }
  std::copy(text.begin(), text.end(), buffer_.data() + used_);
  used_ += text.size();
}

void CsvWriter::separator() {
  if (row_started_) append(",");
  row_started_ = true;
}

void CsvWriter::header(std::initializer_list<std::string_view> names) {
  for (auto name : names) {
    separator();
    append(name);
  }
  end_row();
}

template <typename Number>
void CsvWriter::number(Number value) {
  separator();
  make_room(number_bytes);
  char* const at = buffer_.data() + used_;
  used_ += static_cast<std::size_t>(std::to_chars(at, at + number_bytes, value).ptr - at);
}

void CsvWriter::real(double value) { number(value); }

void CsvWriter::integer(long value) { number(value); }

void CsvWriter::command(const Command& cmd) {
  for (double v : {cmd.yaw, cmd.x, cmd.y, cmd.z, cmd.pitch, cmd.roll}) real(v);
  integer(static_cast<long>(cmd.mode));
}

void CsvWriter::end_row() {
  append("\n");
  row_started_ = false;
}

}  // namespace flatfloor::mainframe
