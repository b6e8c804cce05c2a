#include "csv_input.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include <fmt/format.h>

#include "flatfloor/mainframe/hand_controller.hpp"  // InputError

namespace flatfloor::mainframe::csv {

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

std::optional<double> parse_finite(std::string_view field, std::string& error) {
  // from_chars takes no leading '+'; a second sign stays an error.
  std::string_view digits = field;
  if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-') digits.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::result_out_of_range) {
    error = fmt::format("'{}' is out of the range of a double", field);
    return std::nullopt;
  }
  if (ec != std::errc{} || end != digits.data() + digits.size()) {
    error = fmt::format("expected a number, got '{}'", field);
    return std::nullopt;
  }
  if (!std::isfinite(value)) {
    error = fmt::format("expected a finite number, got '{}'", field);
    return std::nullopt;
  }
  return value;
}

std::ifstream open(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InputError(fmt::format("{}: is a folder; expected a CSV file", file.string()));
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open for reading", file.string()));
  return in;
}

}  // namespace flatfloor::mainframe::csv
