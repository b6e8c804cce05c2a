#include "format.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace flatfloor::log::format {
namespace {

bool file_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '-';
}

// A CSV header cell "name [unit]" must split back unambiguously, without quoting.
bool header_char(char c) { return c >= 0x20 && c <= 0x7E && c != ',' && c != '"' && c != '[' && c != ']'; }

bool printable(char c) { return c >= 0x20 && c <= 0x7E; }

}  // namespace

std::string name_problem(std::string_view kind, std::string_view text) {
  const bool stream = kind == "stream name";
  const bool unit = kind == "unit";
  if (text.size() > max_name_bytes)
    return fmt::format("{} of {} bytes is too long: expected at most {}", kind, text.size(), max_name_bytes);
  if (text.empty()) return unit ? std::string() : fmt::format("{} is empty", kind);
  const auto allowed = stream ? file_name_char : kind == "producer" ? printable : header_char;
  const auto bad = std::find_if_not(text.begin(), text.end(), allowed);
  if (bad != text.end()) {
    const char* expected = stream ? "letters, digits, '.', '_' or '-'"
                           : kind == "producer"
                               ? "printable ASCII"
                               : "printable ASCII without ',', '\"', '[' or ']'";
    return fmt::format("{} {:?} has byte 0x{:02x} at {}: expected {}", kind, text,
                       static_cast<unsigned char>(*bad), bad - text.begin(), expected);
  }
  if (stream && text.front() == '.')
    return fmt::format("{} {:?} starts with '.': it names a file, which must not be hidden", kind, text);
  if (!stream && (text.front() == ' ' || text.back() == ' '))
    return fmt::format("{} {:?} starts or ends with a space", kind, text);
  if (kind == "column name" && (text == "t" || text == "bytes"))
    return fmt::format("column name {:?} is reserved for the CSV's own column", text);
  return {};
}

std::string spec_problem(const StreamSpec& spec) {
  if (auto problem = name_problem("stream name", spec.name); !problem.empty()) return problem;
  if (spec.columns.empty())
    return fmt::format("stream {:?} has no columns: expected 1..{}", spec.name, max_columns);
  if (spec.columns.size() > max_columns)
    return fmt::format("stream {:?} has {} columns: expected 1..{}", spec.name, spec.columns.size(),
                       max_columns);
  for (std::size_t i = 0; i < spec.columns.size(); ++i) {
    const Column& column = spec.columns[i];
    using Named = std::pair<std::string_view, std::string_view>;
    for (const auto& [kind, text] : {Named{"column name", column.name}, Named{"unit", column.unit}}) {
      if (auto problem = name_problem(kind, text); !problem.empty())
        return fmt::format("stream {:?} column {}: {}", spec.name, i + 1, problem);
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (spec.columns[j].name == column.name)
        return fmt::format("stream {:?} has column {:?} twice (columns {} and {})", spec.name, column.name,
                           j + 1, i + 1);
    }
  }
  return {};
}

}  // namespace flatfloor::log::format
