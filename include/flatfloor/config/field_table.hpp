#pragma once
// A config as a table of fields: where each value lives in the file, where it lives in the config
// struct and what a valid value is. A loader and its validate() walk the one table, so they cannot
// disagree about a field.

#include <cstddef>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "flatfloor/config/error.hpp"

namespace flatfloor::config {

// What a valid value is; `expected` is what the error message says was expected. NaN and infinity
// are rejected before `ok` is asked.
struct Check {
  std::string_view expected;
  bool (*ok)(double);
};

extern const Check finite;
extern const Check non_negative;
extern const Check positive;
extern const Check major_cycle_period;  // s

// Throws ConfigError "<where>: <component>: expected <check.expected>, got <value>" unless `value`
// is finite and passes `check`. `where` is "file:line", or the config's source.
void require_valid(const Check& check, const std::string& component, double value,
                   const std::string& where);

// One value of a Config, a scalar or an array. Integer fields are read and checked as doubles, so
// every field takes the same path.
template <typename Config>
struct Field {
  using RealSlot = double& (*)(Config&, std::size_t component);
  using IntegerSlot = int& (*)(Config&, std::size_t component);

  // A fixed number of components or, for an array whose length is a value read before it (DOF,
  // NTHRX), a function of the config; the table must then list that value first. A fixed 1 is a
  // scalar, named without an index.
  class Count {
   public:
    constexpr Count(std::size_t fixed) : fixed_(fixed) {}
    constexpr Count(std::size_t (*of_config)(const Config&)) : of_config_(of_config) {}

    std::size_t of(const Config& c) const {
      return of_config_ != nullptr ? of_config_(c) : fixed_;
    }
    bool is_array() const { return of_config_ != nullptr || fixed_ != 1; }

   private:
    std::size_t fixed_ = 0;
    std::size_t (*of_config_)(const Config&) = nullptr;
  };

  std::string_view section;  // TOML table
  std::string_view key;      // TOML key
  Count count;
  const Check* check;
  std::variant<RealSlot, IntegerSlot> slot;

  bool is_integer() const { return std::holds_alternative<IntegerSlot>(slot); }

  // "section.key"
  std::string name() const { return std::string(section) + "." + std::string(key); }

  // The name with "[component]" for an array.
  std::string component_name(std::size_t component) const {
    return count.is_array() ? name() + "[" + std::to_string(component) + "]" : name();
  }

  double get(Config& c, std::size_t component) const {
    return is_integer() ? std::get<IntegerSlot>(slot)(c, component)
                        : std::get<RealSlot>(slot)(c, component);
  }

  // Stores `value` if it passes the check, else throws as require_valid() does.
  void store(Config& c, std::size_t component, double value, const std::string& where) const {
    require_valid(*check, component_name(component), value, where);
    // The checks keep integer fields far inside int, so the conversion cannot wrap.
    if (is_integer())
      std::get<IntegerSlot>(slot)(c, component) = static_cast<int>(value);
    else
      std::get<RealSlot>(slot)(c, component) = value;
  }
};

// Throws ConfigError naming `source` for the first value in `config` that fails its field's check.
template <typename Config>
void validate_fields(const std::vector<Field<Config>>& fields, const Config& config,
                     const std::string& source) {
  // The slots give write access only.
  Config scratch = config;
  for (const auto& f : fields)
    for (std::size_t i = 0; i < f.count.of(scratch); ++i)
      require_valid(*f.check, f.component_name(i), f.get(scratch, i), source);
}

}  // namespace flatfloor::config
