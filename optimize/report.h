// cablepath optimize: what a run writes: DIR/pvs.csv (every PV and its record), DIR/result.json
// (counts and d* per motion, written atomically), and the human summary with the paper's
// difficulty table (Fig. 6: applicable PVs per motion).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "optimize/files.h"
#include "optimize/pipeline.h"

namespace cablepath {

void WritePvsCsv(const std::string& path, const Scenario& sc, const std::vector<MotionResult>& results);
std::string PvsCsv(const Scenario& sc, const std::vector<MotionResult>& results);
// result.json and pvs.csv written as one (optimize/files.h, WriteFilesAtomically): both new or both old.
void WriteResults(const std::string& dir, const Scenario& sc, const std::vector<MotionResult>& results);
// Written to a temporary file in the same folder and renamed: never a half-written file.
void WriteResultJson(const std::string& path, const Scenario& sc, const std::vector<MotionResult>& results);
std::string ResultJson(const Scenario& sc, const std::vector<MotionResult>& results);
void PrintSummary(std::ostream& out, const Scenario& sc, const std::vector<MotionResult>& results);

}  // namespace cablepath
