// cablepath optimize as a library call: what a study runs (one motion, one program, or every
// motion then every program), its output folder prepared and checked, and the run itself. The
// command line (cli/cmd_optimize.cpp) and the Python module (python/) both call these, so that
// they write the same files byte for byte.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "optimize/pipeline.h"
#include "optimize/report.h"

namespace cablepath {

struct StudyPlan {
  std::vector<const MotionSpec*> motions;    // optimised each on its own
  std::vector<const ProgramSpec*> programs;  // then these, from the motions' records where they ran
  bool whole_cable = false;                  // motions by whole cables (Sec. 5.2); no programs then
  // Every motion a checkpoint may be written for (the motions and the programs' motions).
  std::vector<const MotionSpec*> Simulated(const Scenario& sc) const;
};

// `motion` and `program` ("" for none, at most one given): that motion; that program alone; or
// every motion, then every program (none with whole_cable). Throws std::invalid_argument naming
// the option (`option_prefix` + "motion", ...) for a bad combination, std::runtime_error for an
// unknown name.
StudyPlan PlanStudy(const Scenario& sc, const std::string& motion, const std::string& program, bool whole_cable,
                    const std::string& option_prefix = "--");

// Checks that no output of the plan in folder `out` is, or lies inside, an input of the scenario,
// and that `out` is a folder or does not exist, then creates it. `option` names the option in
// errors (std::invalid_argument).
void PrepareStudyFolder(const Scenario& sc, const StudyPlan& plan, const std::string& out, const std::string& option);

// The view file of a motion (DIR/view/<motion>.glb), or of a program over one of its motions
// (DIR/view/<program>@<motion>.glb); the names made FileSafe, with a digest where that changed
// them, so that two names never share a file.
std::string StudyViewFile(const std::string& out, const std::string& motion, const std::string& program = "");

struct StudyResult {
  std::vector<MotionResult> motions;    // as plan.motions
  std::vector<ProgramResult> programs;  // as plan.programs
  std::map<int, Motion> built;          // every motion the study built, by index into Scenario::motions
};

// Runs the plan (opt.start_cache is set here: motions that start at the same Theta(0) settle each
// PV once; and opt.setups: the programs use the motions' runners and open checkpoints).
StudyResult RunStudy(const Scenario& sc, const StudyPlan& plan, OptimizeOptions opt);

// RunStudy and its result files (report.h, ResultFiles' texts), and where `dir` is not empty the
// three files written there as one set (StagedFiles: all new, or all as they were). With two threads or
// more, pvs.csv, which holds the motions alone, is formed and its temporary written on a thread of
// its own while the programs run, else after them (the texts and files are the same either way).
struct StudyOutput {
  StudyResult result;
  ResultTexts texts;
};
StudyOutput RunStudyAndWrite(const Scenario& sc, const StudyPlan& plan, const OptimizeOptions& opt,
                             const std::string& dir);

// `cablepath simulate`'s set-up: the scenario's fixed cable (its `simulate` section) with its
// motion, the collision world and the guides' frames at their configurations. Throws
// std::invalid_argument if the scenario has no `simulate` section.
struct FixedCable {
  Motion motion;
  std::shared_ptr<const CollisionWorld> world;
  std::vector<GuideFrame> guides;
};
FixedCable SimulateSetup(const Scenario& sc);

}  // namespace cablepath
