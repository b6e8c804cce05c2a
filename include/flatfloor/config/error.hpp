#pragma once

#include <filesystem>
#include <stdexcept>

namespace flatfloor::config {

// Every config problem: the message names the file, the line or key, and what was expected.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws ConfigError unless `file` is a regular file that opens for reading (a folder opens too,
// then reads as empty, which would be reported as a missing table or too few records).
void require_readable_file(const std::filesystem::path& file);

}  // namespace flatfloor::config
