// The command line of palpate's programs (CLI11, header-only): one way to parse and to stop.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>

namespace palpate {

/// Parses `argv` into `app`'s options. Returns the exit status when the program should stop
/// now: 0 after --help, 2 after a bad command line (CLI11 has printed which option and why).
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

}  // namespace palpate
