#pragma once

#include <stdexcept>

namespace flatfloor::config {

// Every config problem: the message names the file, the line or key, and what was expected.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace flatfloor::config
