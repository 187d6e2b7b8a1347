// `cablepath optimize SCENARIO.yaml [--motion NAME] [--threads N] [--whole-cable] --out DIR`.
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "optimize/scenario.h"

namespace cablepath::cli {

int Optimize(const std::vector<std::string>& argv) {
  const Args a(argv, {"--motion", "--threads", "--out"}, {"--whole-cable", "--quiet"});
  if (a.positional().size() != 1 || !a.Has("--out"))
    throw std::invalid_argument(
        "usage: cablepath optimize SCENARIO.yaml [--motion NAME] [--threads N] [--whole-cable] --out DIR");
  const Scenario sc = LoadScenario(a.positional()[0]);
  OptimizeOptions opt;
  const double threads = a.Number("--threads", 0);
  if (threads < 0 || threads != static_cast<int>(threads))
    throw std::invalid_argument("option --threads: expected a whole number >= 0, got " + a.String("--threads"));
  opt.threads = static_cast<int>(threads);
  opt.progress = !a.Flag("--quiet");
  const std::string out = a.String("--out");
  std::filesystem::create_directories(out);
  opt.checkpoint_dir = out + "/checkpoint";
  std::vector<const MotionSpec*> motions;
  if (a.Has("--motion")) {
    motions.push_back(&sc.motions[sc.MotionIndex(a.String("--motion"))]);
  } else {
    for (const MotionSpec& m : sc.motions) motions.push_back(&m);
  }
  std::vector<MotionResult> results;
  for (const MotionSpec* spec : motions) {
    const Motion motion = sc.BuildMotion(*spec);
    results.push_back(a.Flag("--whole-cable") ? OptimizeWholeCable(sc, motion, opt) : OptimizeMotion(sc, motion, opt));
  }
  WritePvsCsv(out + "/pvs.csv", sc, results);
  WriteResultJson(out + "/result.json", sc, results);
  PrintSummary(std::cout, sc, results);
  std::cout << "wrote " << out << "/result.json and " << out << "/pvs.csv\n";
  return 0;
}

}  // namespace cablepath::cli
