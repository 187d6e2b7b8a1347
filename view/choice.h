// cablepath view: which cable to show. A PV of one segment as in pvs.csv, the d* of a motion in
// result.json, or, when a motion has no d*, the candidate that came closest (docs/VIEW.md).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "optimize/pipeline.h"
#include "view/recording.h"

namespace cablepath {

// `SEGMENT:INDEX`, INDEX as in pvs.csv ((i * J_a + j) * J_b + k): that segment alone between its
// two guides, as the optimizer simulated it. Throws std::invalid_argument naming the value.
CableChoice PvChoice(const Scenario& sc, const std::string& segment_colon_index);

// The record of one PV as the closest-candidate rule needs it (from a MotionResult or pvs.csv).
struct PvSummary {
  int index = 0;  // as in pvs.csv
  int s_index = 0, config_a = 0, config_b = 0;
  bool ok = false;  // status ok (simulated, not diverged/failed/too short)
  bool in_d1 = false, in_d2 = false;
  int violated = 0;                                            // how many conditions and failures it violated
  double survived = 0;                                         // s of the motion simulated before its first violation
  double min_curvature = 0, max_stretch = 0, max_impulse = 0;  // m, ratio, N s
};

// The closest-candidate order: true when `a` ranks before (closer than) `b` (see ClosestChoice).
bool Closer(const PvSummary& a, const PvSummary& b);

// Per segment, its PVs' summaries (from an optimizer run of one motion).
std::vector<std::vector<PvSummary>> Summaries(const Scenario& sc, const MotionResult& r, double duration);

// Reads the summaries of motion `motion` from a pvs.csv. Throws std::runtime_error naming the
// file, line and column that is malformed.
std::vector<std::vector<PvSummary>> ReadPvsCsv(const Scenario& sc, const std::string& path, const std::string& motion,
                                               double duration);

// The candidate that came closest: per segment, PVs ranked by (in D2, in D1, ok; longest
// survived; fewest violations; largest curvature radius; smallest stretch; smallest impulse;
// smallest index); the whole cable is the guide configurations whose worst segment ranks best
// (ties: the smaller configuration indices), each segment taking its best PV on them.
CableChoice ClosestChoice(const Scenario& sc, const std::vector<std::vector<PvSummary>>& pvs);

// d* of a combination (result.json's best, or a MotionResult's).
CableChoice BestChoice(const Scenario& sc, const Combination& c);

// From a result.json: the motion's d*, or with none the closest candidate from the pvs.csv beside
// it. Throws std::runtime_error naming the file and what is missing.
CableChoice ChoiceFromResult(const Scenario& sc, const std::string& result_json, const std::string& motion,
                             double duration);

// From an optimizer run: its d* or the closest candidate.
CableChoice ChoiceFromMotionResult(const Scenario& sc, const MotionResult& r, double duration);

}  // namespace cablepath
