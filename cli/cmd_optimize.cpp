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
#include "optimize/supervisor.h"
#include "view/choice.h"
#include "view/gltf.h"
#include "view/page.h"

namespace cablepath::cli {
namespace {

int Study(const Scenario& sc, const std::vector<const MotionSpec*>& motions, const std::string& scenario_path,
          const std::string& out, bool whole_cable, bool no_view, OptimizeOptions opt);

}  // namespace

int Optimize(const std::vector<std::string>& argv) {
  const std::string usage =
      "usage: cablepath optimize SCENARIO.yaml [--motion NAME] [--threads N] [--whole-cable] [--exhaustive] --out DIR";
  CLI::App app(
      "The shortest robust cable path (D0 -> D1 -> D2 -> D3 -> d*) for each motion of a scenario. "
      "Writes DIR/result.json, DIR/pvs.csv, DIR/view/<motion>.glb and DIR/report.html; resumes from "
      "DIR/checkpoint/.\n" +
          usage,
      "cablepath optimize");
  std::vector<std::string> positional;
  std::string motion_name, threads_text, out;
  bool whole_cable = false, quiet = false, no_view = false, no_supervisor = false, exhaustive = false;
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
  app.add_flag("--no-supervisor", no_supervisor,
               "run the study in this process (a crashing candidate then ends it; docs/RELIABILITY.md)");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1 || out.empty()) throw std::invalid_argument(usage);
  CheckValue("--out", out);
  CheckValue("--motion", motion_name);
  const Scenario sc = LoadScenario(positional[0]);
  OptimizeOptions opt;
  opt.threads = Threads(threads_text);
  opt.progress = !quiet;
  opt.exhaustive = exhaustive;
  std::vector<const MotionSpec*> motions;
  if (!motion_name.empty()) {
    motions.push_back(&sc.motions[sc.MotionIndex(motion_name)]);
  } else {
    for (const MotionSpec& m : sc.motions) motions.push_back(&m);
  }
  // The outputs never overwrite an input; one run at a time per folder.
  std::vector<std::string> inputs = sc.input_files;
  inputs.insert(inputs.end(), sc.input_folders.begin(), sc.input_folders.end());
  CheckOutputPath("--out", out, inputs);
  for (const char* f : {"result.json", "pvs.csv", "report.html", "checkpoint", "view"})
    CheckOutputPath("--out", out + "/" + f, inputs);
  for (const MotionSpec* m : motions) CheckOutputPath("--out", out + "/view/" + m->name + ".glb", inputs);
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw std::invalid_argument("option --out: '" + out + "' exists and is not a folder");
  std::filesystem::create_directories(out);
  const DirectoryLock lock(out);
  opt.checkpoint_dir = out + "/checkpoint";
  auto study = [&](const std::set<PvKey>& isolate) {
    OptimizeOptions o = opt;
    o.isolate = isolate;
    return Study(sc, motions, positional[0], out, whole_cable, no_view, o);
  };
  if (no_supervisor) return study({});
  // The study in a worker process: a candidate that crashes it is recorded as crashed and the
  // study goes on (optimize/supervisor.h).
  SuperviseOptions so;
  so.checkpoint_dir = opt.checkpoint_dir;
  for (const MotionSpec* m : motions)
    for (const CheckpointId& id : StudyCheckpoints(sc, m->name, whole_cable)) so.checkpoints.push_back(id);
  return RunSupervised(study, so);
}

namespace {

int Study(const Scenario& sc, const std::vector<const MotionSpec*>& motions, const std::string& scenario_path,
          const std::string& out, bool whole_cable, bool no_view, OptimizeOptions opt) {
  // Every motion starts from its own Theta(0); where two share it, each PV settles once.
  StartStateCache start_cache;
  opt.start_cache = &start_cache;
  std::vector<MotionResult> results;
  std::vector<Motion> built;
  for (const MotionSpec* spec : motions) {
    built.push_back(sc.BuildMotion(*spec));
    results.push_back(whole_cable ? OptimizeWholeCable(sc, built.back(), opt) : OptimizeMotion(sc, built.back(), opt));
  }
  WriteResults(out, sc, results);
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
  study.scenario = scenario_path;
  const std::string html = ViewerHtml("cablepath report: " + sc.file,
                                      std::to_string(results.size()) +
                                          " motion(s); the shown cable per motion is its "
                                          "d*, or with none the closest candidate (docs/VIEW.md)",
                                      pages, &study);
  WriteFileAtomically(out + "/report.html", html);
  std::cout << "wrote " << out << "/report.html (" << html.size() / 1024 << " KiB)\n";
  return 0;
}

}  // namespace

}  // namespace cablepath::cli
