// Exact pruning (OptimizeMotion without opt.exhaustive) against the exhaustive run: D2, D3, d*
// and every record of a simulated PV must be identical, and it must simulate fewer PVs where
// candidates fail. On the cut-down scenario and on one motion of the default study.
#include <gtest/gtest.h>

#include <string>

#include "optimize/pipeline.h"
#include "tests/optimize/same_choice.h"

namespace cablepath {
namespace {

void ExpectSameDecisions(const MotionResult& pruned, const MotionResult& full) {
  ASSERT_EQ(pruned.segments.size(), full.segments.size());
  ExpectSameChoice(pruned, full);
  for (size_t n = 0; n < full.segments.size(); ++n) {
    const SegmentResult& p = pruned.segments[n];
    const SegmentResult& f = full.segments[n];
    EXPECT_EQ(p.d0, f.d0);
    EXPECT_EQ(p.d2, f.d2) << f.name;
    EXPECT_EQ(f.simulated, f.d0);
    EXPECT_LE(p.simulated, f.simulated);
    int skipped = 0;
    for (size_t i = 0; i < f.pvs.size(); ++i) {
      EXPECT_EQ(p.pvs[i].in_d2, f.pvs[i].in_d2) << f.name << " PV " << i;
      if (!p.pvs[i].done) {
        ++skipped;
        EXPECT_FALSE(p.pvs[i].in_d1);
        EXPECT_EQ(p.pvs[i].violated, "not_simulated");
        // Skipped only if every D2 window holding it has a failure: it is in no D2 window.
        EXPECT_FALSE(f.pvs[i].in_d2);
        continue;
      }
      // A simulated PV's record is the exhaustive run's, bit for bit.
      const RunRecord& a = p.pvs[i].run;
      const RunRecord& b = f.pvs[i].run;
      EXPECT_EQ(a.status, b.status) << f.name << " PV " << i;
      EXPECT_EQ(a.max_impulse.value, b.max_impulse.value);
      EXPECT_EQ(a.max_stretch.value, b.max_stretch.value);
      EXPECT_EQ(a.min_curvature.value, b.min_curvature.value);
      EXPECT_EQ(p.pvs[i].in_d1, f.pvs[i].in_d1);
    }
    EXPECT_EQ(skipped, p.d0 - p.simulated);
  }
}

OptimizeOptions Options(bool exhaustive, StartStateCache* cache) {
  OptimizeOptions opt;
  opt.threads = 2;
  opt.progress = false;
  opt.exhaustive = exhaustive;
  opt.start_cache = cache;
  return opt;
}

TEST(Pruning, CutDownScenarioDecidesAsTheExhaustiveRun) {
  const Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml");
  const Motion motion = sc.BuildMotion(sc.motions.front());
  const MotionResult full = OptimizeMotion(sc, motion, Options(true, nullptr));
  const MotionResult pruned = OptimizeMotion(sc, motion, Options(false, nullptr));
  ExpectSameDecisions(pruned, full);
  ASSERT_TRUE(full.best.has_value());  // the comparison covers a found d*
}

TEST(Pruning, ADefaultStudyMotionDecidesAsTheExhaustiveRun) {
  // The paper's study, motion yaw45 (the one with the most C3 candidates in D1): its cell, motion,
  // thresholds, R and S grids, with G4's 72 configurations cut to 6 spread over the grid (one of
  // every 12, each at another pitch/yaw) to keep the test short. Both runs share the start states
  // (bit-identical to settling each PV alone: EndToEnd.SharedStartStatesChangeNoResult).
  Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml");
  GuideSpec& g4 = sc.guides[1];
  ASSERT_EQ(g4.name, "G4");
  ASSERT_EQ(g4.candidates.size(), 72u);
  std::vector<GuideConfig> some;
  for (int i = 0; i < 6; ++i) some.push_back(g4.candidates[12 * i + i % 6]);
  g4.candidates = some;
  const Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex("yaw45")]);
  StartStateCache cache;
  const MotionResult full = OptimizeMotion(sc, motion, Options(true, &cache));
  const MotionResult pruned = OptimizeMotion(sc, motion, Options(false, &cache));
  ExpectSameDecisions(pruned, full);
  // Most windows hold an early failure: pruning must save most of the work here.
  EXPECT_GT(full.segments[0].d1, 0);
  EXPECT_LT(pruned.segments[0].simulated + pruned.segments[1].simulated,
            (full.segments[0].d0 + full.segments[1].d0) / 2);
}

}  // namespace
}  // namespace cablepath
