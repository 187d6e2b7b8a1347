// cablepath: command-line entry point. Dispatches to one sub-command; `cablepath COMMAND --help`
// prints that command's usage, `cablepath --version` the version.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace {

constexpr const char* kUsage =
    "usage: cablepath <command> [options]   (cablepath <command> --help for its options)\n"
    "commands:\n"
    "  cantilever --length-mm L --mass-per-m M --bend-stiffness K [--segment-mm 5]\n"
    "             [--tip-load-n P] [--json]   clamped cable settling under gravity\n"
    "  calibrate --sag-csv SAG.csv --mass-per-m M [--segment-mm 5] [--twist-csv TWIST.csv --length-mm L]\n"
    "             [--json]   joint stiffnesses from sag and twist measurements (docs/CALIBRATION.md)\n"
    "  compare-markers SIMULATED.csv MEASURED.csv [--json]   marker position errors per pose\n"
    "  fk ROBOT.urdf --joints-deg q1,...,qn [--json]   forward kinematics of every link\n"
    "  motion SCENARIO.yaml --motion NAME --out FILE.csv   a scenario's motion as CSV\n"
    "  simulate SCENARIO.yaml [--out DIR]   the scenario's fixed cable over one motion (metrics, markers)\n"
    "  optimize SCENARIO.yaml [--motion NAME] [--threads N] [--whole-cable] --out DIR\n"
    "             the shortest robust cable path (D0 -> D1 -> D2 -> D3 -> d*), its .glb views and report.html\n"
    "  view SCENARIO.yaml [--motion NAME] [--pv SEGMENT:INDEX | --best RESULT.json] [--out FILE.glb]\n"
    "             [--html FILE.html]   one cable over one motion as glTF and a viewer page\n"
    "  --version  the version\n";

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
    if (cmd == "calibrate") return cablepath::cli::Calibrate(args);
    if (cmd == "compare-markers") return cablepath::cli::CompareMarkers(args);
    if (cmd == "fk") return cablepath::cli::Fk(args);
    if (cmd == "motion") return cablepath::cli::MotionCsv(args);
    if (cmd == "simulate") return cablepath::cli::Simulate(args);
    if (cmd == "optimize") return cablepath::cli::Optimize(args);
    if (cmd == "view") return cablepath::cli::View(args);
    if (cmd == "--version" || cmd == "version") {
      std::cout << "cablepath " << CABLEPATH_VERSION << "\n";
      return 0;
    }
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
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
