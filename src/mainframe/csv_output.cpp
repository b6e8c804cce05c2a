#include "csv_output.hpp"

#include <fmt/format.h>


namespace flatfloor::mainframe {

void CsvWriter::separator() {
  if (row_started_) out_ << ',';
  row_started_ = true;
}

void CsvWriter::header(std::initializer_list<std::string_view> names) {
  for (auto name : names) {
    separator();
    out_ << name;
  }
  end_row();
}

void CsvWriter::real(double value) {
  separator();
  out_ << fmt::format("{:.17g}", value);
}

void CsvWriter::integer(long value) {
  separator();
  out_ << value;
}

void CsvWriter::command(const Command& cmd) {
  for (double v : {cmd.yaw, cmd.x, cmd.y, cmd.z, cmd.pitch, cmd.roll}) real(v);
  integer(static_cast<long>(cmd.mode));
}

void CsvWriter::end_row() {
  out_ << '\n';
  row_started_ = false;
}

}  // namespace flatfloor::mainframe
