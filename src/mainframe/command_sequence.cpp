#include "flatfloor/mainframe/command_sequence.hpp"

#include "csv_input.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>

#include <fmt/format.h>

namespace flatfloor::mainframe {
namespace {

constexpr std::string_view kHeader = "t,yaw,x,y,z,pitch,roll,mode";
constexpr std::array<std::string_view, 8> kColumns = {"t",     "yaw",  "x",   "y",
                                                       "z",     "pitch", "roll", "mode"};
// Columns 2..7, in the command string's order (ch. 3.1).
constexpr std::array<double Command::*, 6> kValues = {&Command::yaw, &Command::x,     &Command::y,
                                                      &Command::z,   &Command::pitch, &Command::roll};

class Parser {
 public:
  explicit Parser(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(fmt::format("{}:{}: {}", source_, line, what));
  }

  CommandEntry row(std::string_view text, std::size_t line) const {
    const auto fields = csv::split_fields(text);
    if (fields.size() != kColumns.size()) {
      fail(line, fmt::format("expected {} comma-separated fields ({}), found {}", kColumns.size(),
                             kHeader, fields.size()));
    }
    CommandEntry entry;
    entry.line = line;
    const double t = number(fields[0], line, 0);
    if (t < 0.0 || t > max_sequence_time) {
      fail(line, fmt::format("column 1 (t): {} s is outside 0 .. {:g} s", fields[0],
                             max_sequence_time));
    }
    entry.t = std::chrono::nanoseconds(std::llround(t * 1e9));
    Command& c = entry.command;
    for (std::size_t k = 0; k < kValues.size(); ++k) {
      c.*kValues[k] = number(fields[k + 1], line, k + 1);
    }
    if (fields[7] == "1") {
      c.mode = CommandMode::position;
    } else if (fields[7] == "0") {
      c.mode = CommandMode::rate;
    } else if (fields[7] == "2") {
      c.mode = CommandMode::ace;
    } else {
      fail(line, fmt::format("column 8 (mode): expected 1 (position), 0 (rate) or 2 (an ACE "
                             "firing), got '{}'",
                             fields[7]));
    }
    return entry;
  }

 private:
  double number(std::string_view field, std::size_t line, std::size_t index) const {
    std::string error;
    const auto value = csv::parse_finite(field, error);
    if (!value) fail(line, fmt::format("column {} ({}): {}", index + 1, kColumns[index], error));
    return *value;
  }

  const std::string& source_;
};

}  // namespace

const CommandEntry& CommandSequence::in_force(std::chrono::nanoseconds t) const {
  const auto after = std::upper_bound(entries.begin(), entries.end(), t,
                                      [](auto time, const CommandEntry& e) { return time < e.t; });
  return after == entries.begin() ? entries.front() : *(after - 1);
}

CommandSequence read_command_sequence(std::istream& in, const std::string& source) {
  const Parser parser(source);
  CommandSequence sequence;
  sequence.source = source;
  bool header = false;
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::string_view row = csv::without_carriage_return(text);
    if (!row.empty() && row.front() == '#') continue;
    if (row.empty()) {
      parser.fail(line, "blank line; expected a command row (or '#' for a comment)");
    }
    if (!header) {
      if (row != kHeader) {
        parser.fail(line, fmt::format("header is '{}'; expected exactly '{}'", row, kHeader));
      }
      header = true;
      continue;
    }
    CommandEntry entry = parser.row(row, line);
    if (sequence.entries.empty() && entry.t.count() != 0) {
      parser.fail(line, fmt::format("the first row is at t = {} s; expected 0, so that a command "
                                    "is in force from the first cycle",
                                    csv::split_fields(row)[0]));
    }
    if (!sequence.entries.empty() && entry.t <= sequence.entries.back().t) {
      const auto& previous = sequence.entries.back();
      parser.fail(line, fmt::format("t = {} s is not after the previous row's (line {}, {} s); "
                                    "expected t strictly increasing",
                                    csv::split_fields(row)[0], previous.line,
                                    std::chrono::duration<double>(previous.t).count()));
    }
    sequence.entries.push_back(entry);
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", source));
  if (!header) parser.fail(line + 1, fmt::format("no header; expected '{}'", kHeader));
  if (sequence.entries.empty()) {
    parser.fail(line + 1, "no command rows; expected at least one, at t = 0");
  }
  return sequence;
}

CommandSequence read_command_sequence(const std::filesystem::path& file) {
  std::ifstream in = csv::open(file);
  return read_command_sequence(in, file.string());
}

}  // namespace flatfloor::mainframe
