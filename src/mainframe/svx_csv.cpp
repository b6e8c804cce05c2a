#include "flatfloor/mainframe/svx_csv.hpp"

#include "csv_output.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

namespace flatfloor::mainframe {
namespace {

constexpr std::string_view kStateHeader = "s1,s2,s3,s4,s5,s6,s7,s8,s9,s10,s11,s12,s13,s14";

std::string_view without_carriage_return(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

class StateParser {
 public:
  explicit StateParser(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(fmt::format("{}:{}: {}", source_, line, what));
  }

  void check_header(std::string_view line) const {
    if (line != kStateHeader) {
      fail(1, fmt::format("header is '{}'; expected exactly '{}'", line, kStateHeader));
    }
  }

  StateVector parse_row(std::string_view line, std::size_t line_number) const {
    const auto fields = split_fields(line);
    if (fields.size() != StateVector::size) {
      fail(line_number, fmt::format("expected {} comma-separated fields (s1..s14), found {}",
                                    StateVector::size, fields.size()));
    }
    std::array<double, StateVector::size> s{};
    for (std::size_t k = 0; k < s.size(); ++k) {
      s[k] = parse_field(fields[k], line_number, k + 1);
    }
    return StateVector::from_array(s);
  }

 private:
  double parse_field(std::string_view field, std::size_t line, std::size_t column) const {
    const std::string where = fmt::format("column {} (s{})", column, column);
    // from_chars takes no leading '+', which people write; a second sign stays an error.
    std::string_view digits = field;
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-') digits.remove_prefix(1);
    double value = 0.0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (error == std::errc::result_out_of_range) {
      fail(line, fmt::format("{}: '{}' is out of the range of a double", where, field));
    }
    if (error != std::errc{} || end != digits.data() + digits.size()) {
      fail(line, fmt::format("{}: expected a number, got '{}'", where, field));
    }
    if (!std::isfinite(value)) {
      fail(line, fmt::format("{}: expected a finite number, got '{}'", where, field));
    }
    return value;
  }

  const std::string& source_;
};

}  // namespace

std::vector<StateVector> read_state_csv(std::istream& in, const std::string& source) {
  const StateParser parser(source);
  std::string text;
  if (!std::getline(in, text)) parser.fail(1, fmt::format("empty; expected the header '{}'", kStateHeader));
  parser.check_header(without_carriage_return(text));
  std::vector<StateVector> states;
  for (std::size_t line_number = 2; std::getline(in, text); ++line_number) {
    states.push_back(parser.parse_row(without_carriage_return(text), line_number));
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", source));
  return states;
}

std::vector<StateVector> read_state_csv(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InputError(fmt::format("{}: is a folder; expected a CSV file", file.string()));
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open for reading", file.string()));
  return read_state_csv(in, file.string());
}

void write_command_csv(std::ostream& out, const std::vector<Command>& commands) {
  CsvWriter csv(out);
  csv.header({"cmd_yaw", "cmd_x", "cmd_y", "cmd_z", "cmd_pitch", "cmd_roll", "cmd_mode"});
  for (const Command& c : commands) {
    csv.command(c);
    csv.end_row();
  }
}

void write_command_csv(const std::filesystem::path& file, const std::vector<Command>& commands) {
  write_atomically(file, [&](std::ostream& out) { write_command_csv(out, commands); });
}

}  // namespace flatfloor::mainframe
