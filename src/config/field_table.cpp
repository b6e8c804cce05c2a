#include "flatfloor/config/field_table.hpp"

#include <fmt/format.h>

#include <cmath>

namespace flatfloor::config {

const Check finite{"a finite number", [](double) { return true; }};
const Check non_negative{"a finite number >= 0", [](double v) { return v >= 0.0; }};
const Check positive{"a finite number > 0", [](double v) { return v > 0.0; }};
const Check major_cycle_period{"a period in s, > 0 and <= 60",
                               [](double v) { return v > 0.0 && v <= 60.0; }};

void require_valid(const Check& check, const std::string& component, double value,
                   const std::string& where) {
  if (!std::isfinite(value) || !check.ok(value))
    throw ConfigError(
        fmt::format("{}: {}: expected {}, got {}", where, component, check.expected, value));
}

}  // namespace flatfloor::config
