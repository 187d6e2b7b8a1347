// `cablepath optimize SCENARIO.yaml [--motion NAME | --program NAME] [--threads N] [--whole-cable] --out DIR`.
// Besides result.json, pvs.csv and programs.csv: DIR/view/<motion>.glb (the d*, or the closest
// candidate), DIR/view/<program>@<motion>.glb (a program's d* over each of its motions) and
// DIR/report.html (docs/VIEW.md).
#include <algorithm>
#include <filesystem>
#include <map>
#include <iostream>

#include "cli/commands.h"
#include "cli/parse.h"
#include "optimize/checkpoint.h"
#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "optimize/scenario.h"
#include "optimize/study.h"
#include "optimize/supervisor.h"
#include "view/choice.h"
#include "view/gltf.h"
#include "view/page.h"

namespace cablepath::cli {
namespace {

int Study(const Scenario& sc, const StudyPlan& plan, const std::string& scenario_path, const std::string& out,
          bool no_view, const OptimizeOptions& opt);

}  // namespace

int Optimize(const std::vector<std::string>& argv) {
  const std::string usage =
      "usage: cablepath optimize SCENARIO.yaml [--motion NAME | --program NAME] [--threads N] [--lanes N] "
      "[--whole-cable] [--exhaustive] [--pv-timeout S] [--restart-stale] --out DIR";
  CLI::App app(
      "The shortest robust cable path (D0 -> D1 -> D2 -> D3 -> d*) for each motion of a scenario, and for "
      "each of its programs (one path for a set of motions). Writes DIR/result.json, DIR/pvs.csv, "
      "DIR/programs.csv, DIR/view/*.glb and DIR/report.html; resumes from DIR/checkpoint/.\n" +
          usage,
      "cablepath optimize");
  std::vector<std::string> positional;
  std::string motion_name, program_name, threads_text, lanes_text, out, pv_timeout_text;
  bool whole_cable = false, quiet = false, no_view = false, no_supervisor = false, exhaustive = false,
       restart_stale = false;
  app.add_option("scenario", positional, "the scenario (YAML)");
  app.add_option("--motion", motion_name, "only this motion (default: every motion, then every program)");
  app.add_option("--program", program_name,
                 "only this program: one path for all its motions, a PV failing in one motion simulated in no "
                 "other (the motions' own optima are not computed)");
  app.add_option("--threads", threads_text, "worker threads (default 0: OpenMP's default)");
  app.add_option("--lanes", lanes_text,
                 "PVs of one cable build each thread steps together, one per SIMD lane: 1 (each alone) or " +
                     std::to_string(kBatchLanes) + " (the default); every result is the same either way");
  app.add_option("--out", out, "the output folder (required)");
  app.add_flag("--whole-cable", whole_cable, "simulate whole cables instead of segments (Sec. 5.2)");
  app.add_flag("--exhaustive", exhaustive,
               "simulate every PV of D0 (default: skip the PVs whose every D2 window already holds a failure; "
               "D2, D3 and d* are the same)");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  app.add_flag("--no-view", no_view, "write neither the .glb files nor report.html");
  app.add_option("--pv-timeout", pv_timeout_text,
                 "s one PV may run before it is taken as hung and recorded as crashed (default 600; 0: never)");
  app.add_flag("--restart-stale", restart_stale,
               "a checkpoint in DIR written for other inputs or another build is renamed "
               "(checkpoint/NAME.ckpt.FINGERPRINT.stale) and its PVs simulated again (default: an error)");
  app.add_flag("--no-supervisor", no_supervisor,
               "run the study in this process (a crashing candidate then ends it; docs/RELIABILITY.md)");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1 || out.empty()) throw std::invalid_argument(usage);
  CheckValue("--out", out);
  CheckValue("--motion", motion_name);
  CheckValue("--program", program_name);
  SuperviseOptions so;
  so.pv_timeout = NumberOr("--pv-timeout", pv_timeout_text, so.pv_timeout);
  if (so.pv_timeout < 0 || so.pv_timeout > SuperviseOptions::kMaxPvTimeout)
    throw std::invalid_argument("option --pv-timeout: expected 0 to " +
                                std::to_string(static_cast<long long>(SuperviseOptions::kMaxPvTimeout)) + " s, got " +
                                pv_timeout_text);
  if (no_supervisor && !pv_timeout_text.empty())
    throw std::invalid_argument("option --pv-timeout: the supervisor watches for hangs, and --no-supervisor runs none");
  const Scenario sc = LoadScenario(positional[0]);
  OptimizeOptions opt;
  opt.threads = Threads(threads_text);
  const double lanes = NumberOr("--lanes", lanes_text, kBatchLanes);
  if (lanes != 1 && lanes != kBatchLanes)
    throw std::invalid_argument("option --lanes: expected 1 or " + std::to_string(kBatchLanes) + ", got " + lanes_text);
  opt.lanes = static_cast<int>(lanes);
  opt.progress = !quiet;
  opt.exhaustive = exhaustive;
  // What runs: one motion; one program; or every motion, then every program (from the motions'
  // records, each program also checking the motions' own optima over its other motions).
  const StudyPlan plan = PlanStudy(sc, motion_name, program_name, whole_cable);
  if (whole_cable && motion_name.empty() && !sc.programs.empty())
    std::cout << "programs are not optimised with --whole-cable (they are by segments)\n";
  // Every motion to simulate is built before the folder is made (and again by the study: a few
  // milliseconds each): a pose out of reach or a bad CSV row is refused with nothing written.
  for (const MotionSpec* m : plan.Simulated(sc)) (void)sc.BuildMotion(*m);
  // The outputs never overwrite an input; one run at a time per folder.
  PrepareStudyFolder(sc, plan, out, "--out");
  const DirectoryLock lock(out);
  opt.checkpoint_dir = out + "/checkpoint";
  if (restart_stale)
    for (const MotionSpec* m : plan.Simulated(sc))
      for (const CheckpointId& id : StudyCheckpoints(sc, m->name, whole_cable))
        if (const std::string stale = Checkpoint::SetAsideStale(opt.checkpoint_dir, id.name, id.fingerprint);
            !stale.empty())
          std::cerr << "cablepath optimize: " << Checkpoint::PathOf(opt.checkpoint_dir, id.name)
                    << " was written for other inputs or another build: set aside as " << stale << "\n";
  auto study = [&](const std::set<PvKey>& isolate) {
    OptimizeOptions o = opt;
    o.isolate = isolate;
    return Study(sc, plan, positional[0], out, no_view, o);
  };
  if (no_supervisor) return study({});
  // The study in a worker process: a candidate that crashes it is recorded as crashed and the
  // study goes on (optimize/supervisor.h).
  so.checkpoint_dir = opt.checkpoint_dir;
  for (const MotionSpec* m : plan.Simulated(sc))
    for (const CheckpointId& id : StudyCheckpoints(sc, m->name, whole_cable)) so.checkpoints.push_back(id);
  return RunSupervised(study, so);
}

namespace {

int Study(const Scenario& sc, const StudyPlan& plan, const std::string& scenario_path, const std::string& out,
          bool no_view, const OptimizeOptions& opt) {
  // The study and its three result files (pvs.csv formed and written beside the programs).
  const StudyOutput study_output = RunStudyAndWrite(sc, plan, opt, out);
  const StudyResult& study_result = study_output.result;
  const std::vector<MotionSpec const*>& motions = plan.motions;
  const std::vector<ProgramSpec const*>& programs = plan.programs;
  const std::vector<MotionResult>& results = study_result.motions;
  const std::vector<ProgramResult>& program_results = study_result.programs;
  auto motion = [&](const MotionSpec* spec) -> const Motion& {
    return study_result.built.at(static_cast<int>(spec - sc.motions.data()));
  };
  PrintSummary(std::cout, sc, results, program_results);
  std::cout << "wrote " << out << "/result.json, " << out << "/pvs.csv and " << out << "/programs.csv\n";
  if (no_view) return 0;

  // The view: per motion its d* (or the closest candidate) over the whole motion; per program its
  // d* (or closest candidate) over each of its motions; then the report. The cables are recorded
  // on the study's threads, one view per thread (each view's bytes are the same at any count).
  struct View {
    const MotionResult* result;
    const MotionSpec* spec;
    std::string program;
  };
  std::vector<View> views;
  std::vector<ViewJob> jobs;
  for (size_t k = 0; k < motions.size(); ++k) {
    const Motion& m = motion(motions[k]);
    views.push_back({&results[k], motions[k], ""});
    jobs.push_back({motions[k], &m, ChoiceFromMotionResult(sc, results[k], m.duration())});
  }
  for (size_t k = 0; k < programs.size(); ++k) {
    // One dress pack for the program: the same choice over each of its motions.
    double duration = 0;
    for (int m : programs[k]->motions) duration = std::max(duration, motion(&sc.motions[m]).duration());
    CableChoice choice = ChoiceFromMotionResult(sc, program_results[k].combined, duration);
    choice.label = "program " + programs[k]->name + ": " + choice.label;
    for (int m : programs[k]->motions) {
      const Motion& mm = motion(&sc.motions[m]);
      views.push_back({&program_results[k].combined, &sc.motions[m], programs[k]->name});
      jobs.push_back({&sc.motions[m], &mm, choice});
    }
  }
  std::vector<ViewGlb> glbs = BuildViewGlbs(sc, jobs, opt.threads);
  std::filesystem::create_directories(out + "/view");
  std::vector<PageMotion> pages;
  for (size_t v = 0; v < views.size(); ++v) {  // in order, up to the first that failed
    if (glbs[v].error) std::rethrow_exception(glbs[v].error);
    const View& view = views[v];
    std::vector<unsigned char>& glb = glbs[v].bytes;
    const std::string file = StudyViewFile(out, view.spec->name, view.program);
    WriteBinaryFile(file, glb);
    std::cout << "wrote " << file << " (" << jobs[v].choice.label << ", " << glb.size() / 1024 << " KiB)\n";
    PageMotion page = StudyMotion(sc, *view.result, jobs[v].motion->duration(), jobs[v].choice.label, std::move(glb));
    page.name = view.program.empty() ? view.spec->name : view.program + "@" + view.spec->name;
    page.motion = view.spec->name;
    pages.push_back(std::move(page));
  }
  if (!HaveViewer()) {
    std::cout << "report.html not written: " << NoViewerMessage() << "\n";
    return 0;
  }
  PageStudy study;
  study.scenario = scenario_path;
  const std::string html =
      ViewerHtml("cablepath report: " + sc.file,
                 std::to_string(results.size()) + " motion(s), " + std::to_string(programs.size()) +
                     " program(s); the shown cable per motion is its d*, or with none the closest candidate; per "
                     "program its d* (or closest candidate) over each of its motions (docs/VIEW.md)",
                 pages, &study);
  WriteFileAtomically(out + "/report.html", html);
  std::cout << "wrote " << out << "/report.html (" << html.size() / 1024 << " KiB)\n";
  return 0;
}

}  // namespace

}  // namespace cablepath::cli
