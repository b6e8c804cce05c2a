#pragma once
// Reading a field table from one of the project's TOML files. Every error names file:line.
// toml++ is used header-only (src/config/CMakeLists.txt says why).

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "flatfloor/config/field_table.hpp"

namespace flatfloor::config {

// A file that cannot be opened or does not parse is a ConfigError naming it (and the line).
toml::table parse_toml_file(const std::filesystem::path& file);

// "file:line" of `node`.
std::string at(const std::filesystem::path& file, const toml::node& node);

// toml++'s name for the node's type: "string", "integer", ...
std::string_view type_name(const toml::node& node);

// Table `name` of `root`; missing, or not a table, is a ConfigError.
const toml::table& section(const std::filesystem::path& file, const toml::table& root,
                           std::string_view name);

// `key` of `table`, which is [section]; missing is a ConfigError.
const toml::node& require_key(const std::filesystem::path& file, const toml::table& table,
                              std::string_view section, std::string_view key);

// A key of `table` not in `known` is a ConfigError; `section` is empty for the root table.
void reject_unknown_keys(const std::filesystem::path& file, const toml::table& table,
                         std::string_view section, const std::vector<std::string_view>& known);

// The node's value: any number, or an integer only if `integer`; another type is a ConfigError
// naming `component`.
double toml_number(const std::filesystem::path& file, const toml::node& node,
                   const std::string& component, bool integer);

// The node as an array of `length` elements; anything else is a ConfigError naming `name`.
const toml::array& toml_array(const std::filesystem::path& file, const toml::node& node,
                              const std::string& name, std::size_t length, bool integers);

// Reads every field of [section] into `c`, in table order, and returns their keys for
// reject_unknown_keys(), to which the caller adds the keys it reads itself.
template <typename Config>
std::vector<std::string_view> read_toml_fields(const std::filesystem::path& file,
                                               const toml::table& table, std::string_view section,
                                               const std::vector<Field<Config>>& fields,
                                               Config& c) {
  std::vector<std::string_view> keys;
  for (const auto& f : fields) {
    if (f.section != section) continue;
    keys.push_back(f.key);
    const auto& node = require_key(file, table, section, f.key);
    if (!f.count.is_array()) {
      f.store(c, 0, toml_number(file, node, f.name(), f.is_integer()), at(file, node));
      continue;
    }
    const auto& array = toml_array(file, node, f.name(), f.count.of(c), f.is_integer());
    for (std::size_t i = 0; i < array.size(); ++i) {
      const auto& element = *array.get(i);
      f.store(c, i, toml_number(file, element, f.component_name(i), f.is_integer()),
              at(file, element));
    }
  }
  return keys;
}

}  // namespace flatfloor::config
