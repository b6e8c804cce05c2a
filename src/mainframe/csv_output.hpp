#pragma once
// CSV output shared by the batch interface and SVX's CSV writer: reals in the shortest form that
// reads back as the same double (std::to_chars), formatted into one buffer that goes to the
// stream in large writes: per-field strings and stream insertions were most of `simulate`'s time.

#include "flatfloor/command.hpp"

#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <string_view>
#include <vector>
#include <string_view>

namespace flatfloor::mainframe {

class CsvWriter {
 public:
  explicit CsvWriter(std::ostream& out);
  // Writes what is still buffered.
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void header(std::initializer_list<std::string_view> names);
  void real(double value);
  void integer(long value);
  // The seven command fields, mode as 0 or 1.
  void command(const Command& cmd);
  void end_row();

 private:
  void separator();
  template <typename Number>
  void number(Number value);
  void append(std::string_view text);
  // Writes out what is buffered if fewer than `bytes` are free.
  void make_room(std::size_t bytes);
  void flush();
  std::ostream& out_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool row_started_ = false;
};

// Writes through a temporary file that replaces `file` only when complete, so a failed run never
// leaves half a file; throws std::runtime_error naming the file if it cannot be written.
void write_atomically(const std::filesystem::path& file,
                      const std::function<void(std::ostream&)>& write);

}  // namespace flatfloor::mainframe
