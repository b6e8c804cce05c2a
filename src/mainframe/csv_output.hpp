#pragma once
// CSV output shared by the batch interface and SVX's CSV writer: reals in the shortest form that
// reads back as the same double (std::to_chars), formatted into one buffer that goes to the
// stream in large writes: per-field strings and stream insertions were most of `simulate`'s time.

#include "flatfloor/command.hpp"

#include <initializer_list>
#include <ostream>
#include <string_view>
#include <vector>

namespace flatfloor::mainframe {

class CsvWriter {
 public:
  explicit CsvWriter(std::ostream& out);
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void header(std::initializer_list<std::string_view> names);
  void real(double value);
  void integer(long value);
  // The seven command fields, mode as 0 or 1.
  void command(const Command& cmd);
  void end_row();
  // Writes out what is buffered: the caller's last step. Not left to a destructor, because a
  // failed write throws (the output's stream has its exceptions on), and a destructor must not.
  void flush();

 private:
  void separator();
  template <typename Number>
  void number(Number value);
  void append(std::string_view text);
  // Writes out what is buffered if fewer than `bytes` are free.
  void make_room(std::size_t bytes);
  std::ostream& out_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool row_started_ = false;
};

}  // namespace flatfloor::mainframe
