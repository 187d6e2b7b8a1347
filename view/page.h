// cablepath view: self-contained HTML pages (docs/VIEW.md): the viewer script (three.js bundled at
// build time) and the motions' .glb files inlined, so a page opens from disk with no network.
#pragma once

#include <string>
#include <vector>

#include "optimize/pipeline.h"
#include "view/choice.h"

namespace cablepath {

// A candidate listed in the report's picker.
struct PageCandidate {
  int index = 0;  // as in pvs.csv
  int sub_segments = 0;
  std::string configs;  // "G3 #1, G4 #17"
  std::string set;      // "D2", "D1", "not in D1"
  double survived = 0;  // s
  std::string violated;
};

struct PageSegment {
  std::string name;
  long long d0 = 0, d1 = 0, d2 = 0;
  std::vector<std::pair<std::string, int>> reasons;  // why PVs left D1, most frequent first
  std::vector<PageCandidate> top;                    // the closest few
};

struct PageMotion {
  std::string name;
  std::string motion;              // the scenario motion it runs, for commands ("": name)
  std::string cable;               // the shown cable's label ("d*", "closest candidate", ...)
  std::vector<unsigned char> glb;  // from BuildGlb
  long long d3 = 0;
  bool has_best = false;
  std::vector<PageSegment> segments;  // empty outside a report
};

// The report's study: what the candidate picker's command names.
struct PageStudy {
  std::string binary = "cablepath";
  std::string scenario;
};

// Whether this build has the viewer script (npm was found when cablepath was built).
bool HaveViewer();
// Why not, for the user: what to install and rebuild.
std::string NoViewerMessage();

// The page. `study` null: a single-cable viewer page. Throws std::runtime_error when the build has
// no viewer (NoViewerMessage).
std::string ViewerHtml(const std::string& title, const std::string& subtitle, const std::vector<PageMotion>& motions,
                       const PageStudy* study);

// The report's entry for one optimized motion: counts, reasons, the `top` closest PVs per segment.
PageMotion StudyMotion(const Scenario& sc, const MotionResult& r, double duration, const std::string& cable,
                       std::vector<unsigned char> glb, int top = 5);

std::string Base64(const std::vector<unsigned char>& bytes);

}  // namespace cablepath
