#include "flatfloor/config/dat_records.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <string_view>

namespace flatfloor::config {

namespace {

std::optional<double> leading_number(std::string_view line) {
  const auto begin = line.find_first_not_of(" \t");
  if (begin == std::string_view::npos) return std::nullopt;
  const auto end = line.find_first_of(" \t\r", begin);
  std::string token(line.substr(begin, end == std::string_view::npos ? end : end - begin));
  std::replace_if(token.begin(), token.end(), [](char ch) { return ch == 'D' || ch == 'd'; },
                  'E');
  // FORTRAN's F format takes a leading '+'; from_chars does not.
  if (token.size() > 1 && token[0] == '+' && token[1] != '+' && token[1] != '-') token.erase(0, 1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size()) return std::nullopt;
  return value;
}

bool is_blank(const std::string& line) {
  return line.find_first_not_of(" \t\r") == std::string::npos;
}

}  // namespace

DatReader::DatReader(const std::filesystem::path& file) : file_(file) {
  require_readable_file(file);
  in_.open(file);
}

std::optional<double> DatReader::next_number(const std::string& component) {
  std::string line;
  if (!std::getline(in_, line)) return std::nullopt;
  ++line_;
  const auto value = leading_number(line);
  if (!value)
    throw ConfigError(fmt::format("{}: {}: expected a number first on the line, got \"{}\"",
                                  where(), component, line));
  return value;
}

std::optional<int> DatReader::line_of_extra_record() {
  std::string line;
  while (std::getline(in_, line)) {
    ++line_;
    if (!is_blank(line)) return line_;
  }
  return std::nullopt;
}

std::string DatReader::where() const { return fmt::format("{}:{}", file_.string(), line_); }

}  // namespace flatfloor::config
