// cablepath: command-line entry point. Dispatches to one sub-command.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace {

constexpr const char* kUsage =
    "usage: cablepath <command> [options]\n"
    "commands:\n"
    "  cantilever --length-mm L --mass-per-m M --bend-stiffness K [--segment-mm 5]\n"
    "             [--tip-load-n P] [--json]   clamped cable settling under gravity\n";

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (cmd == "cantilever") return cablepath::cli::Cantilever(args);
    if (cmd == "--help" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    std::cerr << "cablepath: unknown command '" << cmd << "'\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "cablepath " << cmd << ": error: " << e.what() << "\n";
    return 2;
  }
}
