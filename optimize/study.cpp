#include "optimize/study.h"

#include <algorithm>
#include <filesystem>
#include <exception>
#include <functional>
#include <stdexcept>
#include <thread>
#include <utility>

#include "optimize/files.h"

namespace cablepath {

std::vector<const MotionSpec*> StudyPlan::Simulated(const Scenario& sc) const {
  std::vector<const MotionSpec*> out = motions;
  for (const ProgramSpec* p : programs)
    for (int m : p->motions)
      if (std::find(out.begin(), out.end(), &sc.motions[m]) == out.end()) out.push_back(&sc.motions[m]);
  return out;
}

StudyPlan PlanStudy(const Scenario& sc, const std::string& motion, const std::string& program, bool whole_cable,
                    const std::string& option_prefix) {
  if (!motion.empty() && !program.empty())
    throw std::invalid_argument("options " + option_prefix + "motion and " + option_prefix +
                                "program exclude each other (a program names its motions)");
  if (whole_cable && !program.empty())
    throw std::invalid_argument("option " + option_prefix + "program: programs are optimised by segments; " +
                                option_prefix + "whole-cable is for motions");
  StudyPlan plan;
  plan.whole_cable = whole_cable;
  if (!motion.empty()) {
    plan.motions.push_back(&sc.motions[sc.MotionIndex(motion)]);
  } else if (!program.empty()) {
    plan.programs.push_back(&sc.programs[sc.ProgramIndex(program)]);
  } else {
    for (const MotionSpec& m : sc.motions) plan.motions.push_back(&m);
    if (!whole_cable)
      for (const ProgramSpec& p : sc.programs) plan.programs.push_back(&p);
  }
  return plan;
}

void PrepareStudyFolder(const Scenario& sc, const StudyPlan& plan, const std::string& out, const std::string& option) {
  if (out.empty()) throw std::invalid_argument("option " + option + ": an empty folder name");
  const std::vector<std::string> inputs = sc.Inputs();
  CheckOutputPath(option, out, inputs);
  for (const char* f : {"result.json", "pvs.csv", "programs.csv", "report.html", "checkpoint", "view"})
    CheckOutputPath(option, out + "/" + f, inputs);
  // The files the study writes at its end, checked before it runs.
  for (const char* f : {"result.json", "pvs.csv", "programs.csv", "report.html"})
    CheckOutputFile(option, out + "/" + f);
  for (const MotionSpec* m : plan.motions) {
    CheckOutputPath(option, StudyViewFile(out, m->name), inputs);
    CheckOutputFile(option, StudyViewFile(out, m->name));
  }
  for (const ProgramSpec* p : plan.programs)
    for (int m : p->motions) {
      CheckOutputPath(option, StudyViewFile(out, sc.motions[m].name, p->name), inputs);
      CheckOutputFile(option, StudyViewFile(out, sc.motions[m].name, p->name));
    }
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw std::invalid_argument("option " + option + ": '" + out + "' exists and is not a folder");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw std::invalid_argument("option " + option + ": cannot make the folder '" + out + "': " + ec.message());
}

std::string StudyViewFile(const std::string& out, const std::string& motion, const std::string& program) {
  const std::string name = program.empty() ? FileSafePair("", "", motion) : FileSafePair(program, "@", motion);
  return out + "/view/" + name + ".glb";
}

namespace {

// RunStudy, with beside_programs(motions) called once the motions are done: on a thread of its own
// while the programs run where the study has two threads or more and programs to run, else after
// the programs (not at all if one throws). Its exception, if any, is rethrown once the programs
// are done (theirs first).
StudyResult RunStudyWith(const Scenario& sc, const StudyPlan& plan, OptimizeOptions opt,
                         const std::function<void(const std::vector<MotionResult>&)>& beside_programs) {
  StartStateCache start_cache;
  opt.start_cache = &start_cache;
  MotionSetups setups;  // the motions' runners, for the programs after them
  opt.setups = &setups;
  StudyResult res;
  auto motion = [&](const MotionSpec* spec) -> const Motion& {
    const int m = static_cast<int>(spec - sc.motions.data());
    auto it = res.built.find(m);
    if (it == res.built.end()) it = res.built.emplace(m, sc.BuildMotion(*spec)).first;
    return it->second;
  };
  if (plan.whole_cable) {
    for (const MotionSpec* spec : plan.motions) res.motions.push_back(OptimizeWholeCable(sc, motion(spec), opt));
  } else {
    std::vector<const Motion*> built;
    for (const MotionSpec* spec : plan.motions) built.push_back(&motion(spec));
    res.motions = OptimizeMotions(sc, built, opt);  // the motions' PVs in one pool
  }
  std::exception_ptr beside_error;
  std::thread beside;
  if (beside_programs && ThreadsOf(opt) > 1 && !plan.programs.empty())
    beside = std::thread([&] {
      try {
        beside_programs(res.motions);
      } catch (...) {
        beside_error = std::current_exception();
      }
    });
  // The thread reads res.motions alone; the programs below add to res.programs and res.built.
  struct Join {
    std::thread& t;
    ~Join() {
      if (t.joinable()) t.join();
    }
  } join{beside};
  for (const ProgramSpec* p : plan.programs) {
    std::vector<Motion> members;
    std::vector<const MotionResult*> own;
    for (int m : p->motions) {
      members.push_back(motion(&sc.motions[m]));
      const MotionResult* r = nullptr;
      for (size_t k = 0; k < plan.motions.size(); ++k)
        if (plan.motions[k] == &sc.motions[m]) r = &res.motions[k];
      own.push_back(r);
    }
    if (plan.motions.empty()) own.clear();
    res.programs.push_back(OptimizeProgram(sc, *p, members, opt, own));
  }
  if (beside.joinable())
    beside.join();
  else if (beside_programs)
    beside_programs(res.motions);
  if (beside_error) std::rethrow_exception(beside_error);
  return res;
}

}  // namespace

StudyResult RunStudy(const Scenario& sc, const StudyPlan& plan, OptimizeOptions opt) {
  return RunStudyWith(sc, plan, std::move(opt), nullptr);
}

StudyOutput RunStudyAndWrite(const Scenario& sc, const StudyPlan& plan, const OptimizeOptions& opt,
                             const std::string& dir) {
  StagedFiles files;  // removes what it staged unless committed
  StudyOutput out;
  out.result = RunStudyWith(sc, plan, opt, [&](const std::vector<MotionResult>& motions) {
    out.texts.pvs_csv = PvsCsv(sc, motions);
    if (!dir.empty()) files.Stage(dir + "/pvs.csv", out.texts.pvs_csv);
  });
  out.texts.programs_csv = ProgramsCsv(sc, out.result.programs);
  out.texts.result_json = ResultJson(sc, out.result.motions, out.result.programs);
  if (dir.empty()) return out;
  files.Stage(dir + "/programs.csv", out.texts.programs_csv);
  files.Stage(dir + "/result.json", out.texts.result_json);
  files.Commit();
  return out;
}

FixedCable SimulateSetup(const Scenario& sc) {
  if (!sc.simulate.present)
    throw std::invalid_argument("scenario '" + sc.file + "': key 'simulate': missing (the fixed cable to simulate)");
  FixedCable f{sc.BuildMotion(sc.motions[sc.MotionIndex(sc.simulate.motion)]),
               std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures),
               {}};
  for (size_t g = 0; g < sc.guides.size(); ++g)
    f.guides.push_back({sc.guides[g].name, sc.guides[g].link_index, sc.simulate.guides[g].ToPose()});
  return f;
}

}  // namespace cablepath
