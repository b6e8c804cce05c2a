#include "flatfloor/config/error.hpp"

#include <fmt/format.h>

#include <fstream>
#include <system_error>

namespace flatfloor::config {

void require_readable_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw ConfigError(fmt::format("{}: is a folder; expected a file", file.string()));
  if (!std::ifstream(file))
    throw ConfigError(fmt::format("{}: cannot open the file for reading", file.string()));
}

}  // namespace flatfloor::config
