// The CSV layout of docs/calibration.md: one row per instant, a run's rows together.

#include <array>
#include <charconv>
#include <fstream>
#include <map>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "flatfloor/calib/readers.hpp"

namespace flatfloor::calib {
namespace {

enum Column : std::size_t {
  run_column, t, gyro_column, accel_x_column, accel_y_column, nav_x, nav_y, nav_heading, fire_x,
  fire_y, fire_turn, column_count
};
constexpr std::array<std::string_view, column_count> names{
    "run", "t", "gyro", "accel_x", "accel_y", "nav_x", "nav_y", "nav_heading",
    "fire_x", "fire_y", "fire_turn"};

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    const auto length = comma == std::string_view::npos ? line.npos : comma - start;
    fields.push_back(line.substr(start, length));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

class Parser {
 public:
  explicit Parser(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(fmt::format("{}:{}: {}", source_, line, what));
  }

  void header(std::string_view line) {
    const auto fields = split(line);
    width_ = fields.size();
    at_.fill(width_);
    for (std::size_t k = 0; k < fields.size(); ++k)
      for (std::size_t c = 0; c < column_count; ++c)
        if (fields[k] == names[c]) {
          if (at_[c] != width_) fail(1, fmt::format("column '{}' appears twice", names[c]));
          at_[c] = k;
        }
    for (std::size_t c = 0; c < column_count; ++c)
      if (at_[c] == width_)
        fail(1, fmt::format("missing column '{}': expected a header naming run,t,gyro,accel_x,"
                            "accel_y,nav_x,nav_y,nav_heading,fire_x,fire_y,fire_turn",
                            names[c]));
  }

  void row(std::string_view line, std::size_t number, std::vector<Run>& runs) {
    const auto fields = split(line);
    if (fields.size() != width_)
      fail(number, fmt::format("{} fields; the header has {}", fields.size(), width_));
    const auto field = [&](Column c) { return fields[at_[c]]; };
    const std::string_view name = field(run_column);
    if (name.empty()) fail(number, "the run name is empty");
    if (runs.empty() || runs.back().name != name) {
      if (const auto seen = first_line_.find(std::string(name)); seen != first_line_.end())
        fail(number, fmt::format("run '{}' continues here after other runs (it began at line {}); "
                                 "a run's rows must be together",
                                 name, seen->second));
      first_line_.emplace(std::string(name), number);
      runs.push_back(Run{std::string(name), source_, "line", {}, {}, {}});
    }
    Run& run = runs.back();
    const double time = *number_of(field(t), number, t, false);

    const auto triple = [&](Column first) -> std::optional<std::array<double, 3>> {
      std::array<std::optional<double>, 3> v;
      for (std::size_t k = 0; k < 3; ++k)
        v[k] = number_of(field(static_cast<Column>(first + k)), number,
                         static_cast<Column>(first + k), true);
      if (!v[0] && !v[1] && !v[2]) return std::nullopt;
      for (std::size_t k = 0; k < 3; ++k)
        if (!v[k])
          fail(number, fmt::format("{} is empty while {}, {} and {} are not all empty; give all "
                                   "three or none",
                                   names[first + k], names[first], names[first + 1],
                                   names[first + 2]));
      return std::array<double, 3>{*v[0], *v[1], *v[2]};
    };
    if (const auto raw = triple(gyro_column)) run.inertial.push_back({time, *raw, number});
    if (const auto nav = triple(nav_x))
      run.navigation.push_back({time, (*nav)[0], (*nav)[1], (*nav)[2], number});
    const DriveStep step{time, *number_of(field(fire_x), number, fire_x, false),
                         *number_of(field(fire_y), number, fire_y, false),
                         *number_of(field(fire_turn), number, fire_turn, false), number};
    const bool changed = run.drive.empty()
                             ? (step.x != 0.0 || step.y != 0.0 || step.turn != 0.0)
                             : (step.x != run.drive.back().x || step.y != run.drive.back().y ||
                                step.turn != run.drive.back().turn);
    if (changed) run.drive.push_back(step);
  }

 private:
  // NaN and infinities parse, so that the run checks report them with the run and line.
  std::optional<double> number_of(std::string_view text, std::size_t line, Column c,
                                  bool may_be_empty) const {
    if (text.empty()) {
      if (may_be_empty) return std::nullopt;
      fail(line, fmt::format("{} is empty; expected a number", names[c]));
    }
    double value = 0.0;
    const auto* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc() || ptr != end)
      fail(line, fmt::format("{} is '{}'; expected a number (no spaces)", names[c], text));
    return value;
  }

  const std::string& source_;
  std::size_t width_ = 0;
  std::array<std::size_t, column_count> at_{};
  std::map<std::string, std::size_t> first_line_;
};

}  // namespace

std::vector<Run> read_csv(std::istream& in, const std::string& source) {
  Parser parser(source);
  std::string text;
  const auto line_of = [](std::string& s) -> std::string_view {
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return s;
  };
  if (!std::getline(in, text)) parser.fail(1, "empty; expected the header line");
  parser.header(line_of(text));
  std::vector<Run> runs;
  for (std::size_t number = 2; std::getline(in, text); ++number) {
    if (line_of(text).empty()) continue;
    parser.row(text, number, runs);
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", source));
  if (runs.empty()) throw InputError(fmt::format("{}: no rows after the header", source));
  return runs;
}

std::vector<Run> read_csv(const std::filesystem::path& file) {
  if (std::filesystem::is_directory(file))
    throw InputError(fmt::format("{}: is a folder; expected a CSV file", file.string()));
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot be opened for reading", file.string()));
  return read_csv(in, file.string());
}

}  // namespace flatfloor::calib
