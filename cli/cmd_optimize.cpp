// `cablepath optimize SCENARIO.yaml [--motion NAME] [--threads N] [--whole-cable] --out DIR`.
// Besides result.json and pvs.csv: DIR/view/<motion>.glb (the d*, or the closest candidate) and
// DIR/report.html (docs/VIEW.md).
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/parse.h"
#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "optimize/scenario.h"
#include "view/choice.h"
#include "view/gltf.h"
#include "view/page.h"

namespace cablepath::cli {

int Optimize(const std::vector<std::string>& argv) {
  const std::string usage =
      "usage: cablepath optimize SCENARIO.yaml [--motion NAME] [--threads N] [--whole-cable] [--exhaustive] --out DIR";
  CLI::App app("The shortest robust cable path (D0 -> D1 -> D2 -> D3 -> d*) for each motion of a scenario. "
               "Writes DIR/result.json, DIR/pvs.csv, DIR/view/<motion>.glb and DIR/report.html; resumes from "
               "DIR/checkpoint/.\n" + usage, "cablepath optimize");
  std::vector<std::string> positional;
  std::string motion_name, threads_text, out;
  bool whole_cable = false, quiet = false, no_view = false, exhaustive = false;
  app.add_option("scenario", positional, "the scenario (YAML)");
  app.add_option("--motion", motion_name, "only this motion (default: every motion)");
  app.add_option("--threads", threads_text, "worker threads (default 0: OpenMP's default)");
  app.add_option("--out", out, "the output folder (required)");
  app.add_flag("--whole-cable", whole_cable, "simulate whole cables instead of segments (Sec. 5.2)");
  app.add_flag("--exhaustive", exhaustive,
               "simulate every PV of D0 (default: skip the PVs whose every D2 window already holds a failure; "
               "D2, D3 and d* are the same)");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  app.add_flag("--no-view", no_view, "write neither the .glb files nor report.html");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1 || out.empty()) throw std::invalid_argument(usage);
  const Scenario sc = LoadScenario(positional[0]);
  OptimizeOptions opt;
  const double threads = NumberOr("--threads", threads_text, 0);
  if (threads < 0 || threads != static_cast<int>(threads))
    throw std::invalid_argument("option --threads: expected a whole number >= 0, got " + threads_text);
  opt.threads = static_cast<int>(threads);
  opt.progress = !quiet;
  opt.exhaustive = exhaustive;
  std::filesystem::create_directories(out);
  opt.checkpoint_dir = out + "/checkpoint";
  // Every motion starts from its own Theta(0); where two share it, each PV settles once.
  StartStateCache start_cache;
  opt.start_cache = &start_cache;
  std::vector<const MotionSpec*> motions;
  if (!motion_name.empty()) {
    motions.push_back(&sc.motions[sc.MotionIndex(motion_name)]);
  } else {
    for (const MotionSpec& m : sc.motions) motions.push_back(&m);
  }
  std::vector<MotionResult> results;
  std::vector<Motion> built;
  for (const MotionSpec* spec : motions) {
    built.push_back(sc.BuildMotion(*spec));
    results.push_back(whole_cable ? OptimizeWholeCable(sc, built.back(), opt) : OptimizeMotion(sc, built.back(), opt));
  }
  WritePvsCsv(out + "/pvs.csv", sc, results);
  WriteResultJson(out + "/result.json", sc, results);
  PrintSummary(std::cout, sc, results);
  std::cout << "wrote " << out << "/result.json and " << out << "/pvs.csv\n";
  if (no_view) return 0;

  // The view: per motion its d* (or the closest candidate) over the whole motion, then the report.
  std::filesystem::create_directories(out + "/view");
  std::vector<PageMotion> pages;
  for (size_t m = 0; m < motions.size(); ++m) {
    const CableChoice choice = ChoiceFromMotionResult(sc, results[m], built[m].duration());
    const Recording rec = RecordCable(sc, built[m], choice);
    std::vector<unsigned char> glb = BuildGlb(sc, *motions[m], built[m], rec);
    const std::string file = out + "/view/" + motions[m]->name + ".glb";
    WriteBinaryFile(file, glb);
    std::cout << "wrote " << file << " (" << choice.label << ", " << glb.size() / 1024 << " KiB)\n";
    pages.push_back(StudyMotion(sc, results[m], built[m].duration(), choice.label, std::move(glb)));
  }
  if (!HaveViewer()) {
    std::cout << "report.html not written: " << NoViewerMessage() << "\n";
    return 0;
  }
  PageStudy study;
  study.scenario = positional[0];
  const std::string html = ViewerHtml("cablepath report: " + sc.file,
                                      std::to_string(results.size()) + " motion(s); the shown cable per motion is its "
                                      "d*, or with none the closest candidate (docs/VIEW.md)",
                                      pages, &study);
  WriteFileAtomically(out + "/report.html", html);
  std::cout << "wrote " << out << "/report.html (" << html.size() / 1024 << " KiB)\n";
  return 0;
}

}  // namespace cablepath::cli
