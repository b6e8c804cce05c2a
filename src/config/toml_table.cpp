#include "flatfloor/config/toml_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <fstream>

namespace flatfloor::config {

toml::table parse_toml_file(const std::filesystem::path& file) {
  require_readable_file(file);  // our message for a file that is not there, not toml++'s
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(
        fmt::format("{}:{}: {}", file.string(), e.source().begin.line, e.description()));
  }
}

std::string at(const std::filesystem::path& file, const toml::node& node) {
  return fmt::format("{}:{}", file.string(), node.source().begin.line);
}

std::string_view type_name(const toml::node& node) {
  return toml::impl::node_type_friendly_names[static_cast<int>(node.type())];
}

const toml::table& section(const std::filesystem::path& file, const toml::table& root,
                           std::string_view name) {
  const auto* node = root.get(name);
  if (node == nullptr)
    throw ConfigError(fmt::format("{}: missing table [{}]", file.string(), name));
  const auto* table = node->as_table();
  if (table == nullptr)
    throw ConfigError(fmt::format("{}: '{}' must be a table", at(file, *node), name));
  return *table;
}

const toml::node& require_key(const std::filesystem::path& file, const toml::table& table,
                              std::string_view section, std::string_view key) {
  const auto* node = table.get(key);
  if (node == nullptr)
    throw ConfigError(fmt::format("{}:{}: missing key '{}' in [{}]", file.string(),
                                  table.source().begin.line, key, section));
  return *node;
}

void reject_unknown_keys(const std::filesystem::path& file, const toml::table& table,
                         std::string_view section, const std::vector<std::string_view>& known) {
  for (const auto& [key, node] : table)
    if (std::find(known.begin(), known.end(), key.str()) == known.end())
      throw ConfigError(fmt::format("{}: unknown key '{}{}{}'", at(file, node), section,
                                    section.empty() ? "" : ".", key.str()));
}

double toml_number(const std::filesystem::path& file, const toml::node& node,
                   const std::string& component, bool integer) {
  if (integer) {
    if (!node.is_integer())
      throw ConfigError(fmt::format("{}: {}: expected an integer, got a {}", at(file, node),
                                    component, type_name(node)));
    return static_cast<double>(*node.value<std::int64_t>());
  }
  if (!node.is_number())
    throw ConfigError(fmt::format("{}: {}: expected a number, got a {}", at(file, node),
                                  component, type_name(node)));
  return *node.value<double>();
}

const toml::array& toml_array(const std::filesystem::path& file, const toml::node& node,
                              const std::string& name, std::size_t length, bool integers) {
  const auto* array = node.as_array();
  if (array == nullptr || array->size() != length)
    throw ConfigError(fmt::format("{}: {}: expected an array of {} {}", at(file, node), name,
                                  length, integers ? "integers" : "numbers"));
  return *array;
}

}  // namespace flatfloor::config
