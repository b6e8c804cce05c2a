#pragma once
// CSV output shared by the batch interface and SVX's CSV writer: reals with 17 significant digits,
// enough to round-trip a double.

#include "flatfloor/command.hpp"

#include <initializer_list>
#include <ostream>
#include <string_view>

namespace flatfloor::mainframe {

class CsvWriter {
 public:
  explicit CsvWriter(std::ostream& out) : out_(out) {}
  void header(std::initializer_list<std::string_view> names);
  void real(double value);
  void integer(long value);
  // The seven command fields, mode as 0 or 1.
  void command(const Command& cmd);
  void end_row();

 private:
  void separator();
  std::ostream& out_;
  bool row_started_ = false;
};

}  // namespace flatfloor::mainframe
