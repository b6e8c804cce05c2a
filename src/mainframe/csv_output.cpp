#include "csv_output.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <system_error>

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

void write_atomically(const std::filesystem::path& file,
                      const std::function<void(std::ostream&)>& write) {
  auto partial = file;
  partial += ".partial";
  const auto fail = [&](const std::string& why) {
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    throw std::runtime_error(fmt::format("{}: {}", file.string(), why));
  };
  {
    std::ofstream out(partial, std::ios::trunc);
    if (!out) fail("cannot open for writing");
    write(out);
    out.flush();
    if (!out) fail("write failed");
  }
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec) fail("cannot replace: " + ec.message());
}

}  // namespace flatfloor::mainframe
