// cablepath optimize: what a run writes: DIR/pvs.csv (every PV of every motion and its record),
// DIR/programs.csv (every PV of every program: its worst record or the motion that rejected it),
// DIR/result.json (counts and d* per motion and per program), written as one, atomically, and the
// human summary with the paper's difficulty table (Fig. 6: applicable PVs per motion).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "optimize/files.h"
#include "optimize/pipeline.h"

namespace cablepath {

void WritePvsCsv(const std::string& path, const Scenario& sc, const std::vector<MotionResult>& results);
std::string PvsCsv(const Scenario& sc, const std::vector<MotionResult>& results);
std::string ProgramsCsv(const Scenario& sc, const std::vector<ProgramResult>& programs);
// The texts of result.json, pvs.csv and programs.csv (a study writes them as one set:
// optimize/study.h, RunStudyAndWrite).
struct ResultTexts {
  std::string result_json, pvs_csv, programs_csv;
};
ResultTexts ResultFiles(const Scenario& sc, const std::vector<MotionResult>& results,
                        const std::vector<ProgramResult>& programs);
// Written to a temporary file in the same folder and renamed: never a half-written file.
void WriteResultJson(const std::string& path, const Scenario& sc, const std::vector<MotionResult>& results);
std::string ResultJson(const Scenario& sc, const std::vector<MotionResult>& results,
                       const std::vector<ProgramResult>& programs = {});
void PrintSummary(std::ostream& out, const Scenario& sc, const std::vector<MotionResult>& results,
                  const std::vector<ProgramResult>& programs = {});

}  // namespace cablepath
