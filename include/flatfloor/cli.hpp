#pragma once
// Every program's command line through CLI11, with the project's exit codes: CLI11's own (105 for
// a file that does not exist, 104 a value outside its set, 106 and 108 for options that need or
// exclude others, ...) would each mean "bad command line" differently; the project says that
// with 2 alone, in every program.

#include <optional>

#include <CLI/CLI.hpp>

namespace flatfloor {

inline constexpr int exit_bad_command_line = 2;

// Parses; nullopt to go on, or the status to exit with: 0 after --help or --version (printed),
// 2 after any error (CLI11's message printed on stderr).
inline std::optional<int> parse_command_line(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : exit_bad_command_line;
  }
  return std::nullopt;
}

}  // namespace flatfloor
