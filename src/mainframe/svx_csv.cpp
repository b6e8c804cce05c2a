#include "flatfloor/mainframe/svx_csv.hpp"

#include "csv_input.hpp"
#include "csv_output.hpp"
#include "flatfloor/log/output.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

namespace flatfloor::mainframe {
namespace {

constexpr double max_quaternion_error = 1e-3;
constexpr std::string_view kStateHeader = "s1,s2,s3,s4,s5,s6,s7,s8,s9,s10,s11,s12,s13,s14";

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
    const auto fields = csv::split_fields(line);
    if (fields.size() != StateVector::size) {
      fail(line_number, fmt::format("expected {} comma-separated fields (s1..s14), found {}",
                                    StateVector::size, fields.size()));
    }
    std::array<double, StateVector::size> s{};
    for (std::size_t k = 0; k < s.size(); ++k) {
      s[k] = parse_field(fields[k], line_number, k + 1);
    }
    // SVX takes the attitude from q = S(10..13) as it comes (OMM never normalises it, and keeps
    // it within rounding of 1): a zero q would give yaw 0 and a huge one nonsense, without a word.
    const double norm = std::hypot(std::hypot(s[9], s[10]), std::hypot(s[11], s[12]));
    if (!(std::abs(norm - 1.0) <= max_quaternion_error))
      fail(line_number, fmt::format("the quaternion s10..s13 has norm {:g}; expected a unit "
                                    "quaternion (norm within {:g} of 1)",
                                    norm, max_quaternion_error));
    return StateVector::from_array(s);
  }

 private:
  double parse_field(std::string_view field, std::size_t line, std::size_t column) const {
    std::string error;
    const auto value = csv::parse_finite(field, error);
    if (!value) fail(line, fmt::format("column {} (s{}): {}", column, column, error));
    return *value;
  }

  const std::string& source_;
};

}  // namespace

std::vector<StateVector> read_state_csv(std::istream& in, const std::string& source) {
  const StateParser parser(source);
  std::string text;
  if (!std::getline(in, text)) parser.fail(1, fmt::format("empty; expected the header '{}'", kStateHeader));
  parser.check_header(csv::without_carriage_return(text));
  std::vector<StateVector> states;
  for (std::size_t line_number = 2; std::getline(in, text); ++line_number) {
    states.push_back(parser.parse_row(csv::without_carriage_return(text), line_number));
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", source));
  return states;
}

std::vector<StateVector> read_state_csv(const std::filesystem::path& file) {
  std::ifstream in = csv::open(file);
  return read_state_csv(in, file.string());
}

void write_command_csv(std::ostream& out, const std::vector<Command>& commands) {
  CsvWriter csv(out);
  csv.header({"cmd_yaw", "cmd_x", "cmd_y", "cmd_z", "cmd_pitch", "cmd_roll", "cmd_mode"});
  for (const Command& c : commands) {
    csv.command(c);
    csv.end_row();
  }
  csv.flush();
}

void write_command_csv(const std::filesystem::path& file, const std::vector<Command>& commands) {
  log::write_output(file, [&](std::ostream& out) { write_command_csv(out, commands); });
}

}  // namespace flatfloor::mainframe
