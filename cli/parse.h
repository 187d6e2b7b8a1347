// cablepath cli: command lines parsed with CLI11. Each command builds its own CLI::App, so that
// `cablepath COMMAND --help` prints that command's usage; numbers are read strictly (robot/parse.h)
// and every error names the option and the offending value.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "optimize/scenario.h"
#include "robot/parse.h"

namespace cablepath::cli {

// Parses `argv` (the arguments after the command name) into `app`. Returns -1 to go on, or the
// exit code to return now (0 after --help, which prints the usage on stdout). A malformed command
// line throws std::invalid_argument with CLI11's message and the command's usage line.
inline int Parse(CLI::App& app, const std::vector<std::string>& argv, const std::string& usage) {
  std::vector<std::string> reversed(argv.rbegin(), argv.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(std::string(e.what()) + "\n" + usage + "\n(see --help)");
  }
  return -1;
}

// A finite number given to `option`. Throws std::invalid_argument naming both.
inline double Number(const std::string& option, const std::string& text) {
  double v = 0;
  if (!ParseWholeDouble(text, &v) || !std::isfinite(v))
    throw std::invalid_argument("option " + option + ": not a finite number: '" + text + "'");
  return v;
}

// As Number, or `fallback` when the option was not given (empty text).
inline double NumberOr(const std::string& option, const std::string& text, double fallback) {
  return text.empty() ? fallback : Number(option, text);
}

// A value that is another option (`--out --quiet`: CLI11 took "--quiet" as the folder) is refused.
inline void CheckValue(const std::string& option, const std::string& value) {
  if (value.rfind("-", 0) == 0)
    throw std::invalid_argument("option " + option + ": expected a value, got the option '" + value + "'");
}

// The most worker threads --threads accepts (docs/RELIABILITY.md, "Limits").
constexpr int kMaxThreads = ScenarioLimits::kMaxThreads;

// --threads: a whole number in [0, kMaxThreads] (0: OpenMP's default).
inline int Threads(const std::string& text) {
  const double threads = NumberOr("--threads", text, 0);
  if (threads < 0 || threads > kMaxThreads || threads != static_cast<int>(threads))
    throw std::invalid_argument("option --threads: expected a whole number from 0 to " + std::to_string(kMaxThreads) +
                                ", got " + text);
  return static_cast<int>(threads);
}

}  // namespace cablepath::cli
