// The paper's Eqs. 2-7 on hand-made PV records: conditions, the robustness filter with its
// border, the adjacency join and d* with its tie-break.
#include <gtest/gtest.h>

#include "optimize/pipeline.h"

namespace cablepath {
namespace {

RunRecord Record(double impulse, double stretch, double curvature) {
  RunRecord r;
  r.max_impulse.value = impulse;
  r.max_stretch.value = stretch;
  r.min_curvature.value = curvature;
  return r;
}

TEST(Conditions, Eq3WithThePapersThresholds) {
  const Thresholds t{0.0, 1.02, 0.048};
  std::string why;
  EXPECT_TRUE(MeetsConditions(Record(0.0, 1.019, 0.048), t, &why)) << why;  // impulse 0 passes
  EXPECT_FALSE(MeetsConditions(Record(1e-9, 1.0, 0.1), t, &why));
  EXPECT_EQ(why, "impulse");
  EXPECT_FALSE(MeetsConditions(Record(0.0, 1.02, 0.1), t, &why));  // Stretch_th > stretch, strict
  EXPECT_EQ(why, "stretch");
  EXPECT_FALSE(MeetsConditions(Record(0.0, 1.0, 0.0479), t, &why));
  EXPECT_EQ(why, "curvature");
  RunRecord d = Record(0.0, 1.0, 0.1);
  d.status = RunStatus::kDiverged;
  EXPECT_FALSE(MeetsConditions(d, t, &why));
  EXPECT_EQ(why, "diverged");
  // A cable shorter than its guides' distance fails even when chord / length < Stretch_th.
  RunRecord s = Record(0.0, 1.01, 0.1);
  s.status = RunStatus::kTooShort;
  EXPECT_FALSE(MeetsConditions(s, t, &why));
  EXPECT_EQ(why, "too_short");
}

TEST(StartStateCache, ASlotIsWrittenByOneRunAloneAndReadByMany) {
  StartStateCache cache;
  cache.segments.assign(2, std::vector<StartState>(3));
  cache.held.assign(2, std::vector<int>(3, 0));
  const Eigen::VectorXd q0 = Eigen::VectorXd::LinSpaced(6, 0.1, 0.6);
  Eigen::VectorXd other = q0;
  other[5] = 0.7;
  StartState* a = cache.Claim(1, 2, q0);  // not computed yet: to write, alone
  ASSERT_EQ(a, &cache.segments[1][2]);
  EXPECT_EQ(cache.held[1][2], -1);
  EXPECT_EQ(cache.Claim(1, 2, q0), nullptr);                // being written: the second run goes without
  EXPECT_EQ(cache.Claim(0, 2, q0), &cache.segments[0][2]);  // another slot is free
  a->valid = true;                                          // the writer's run computed it at q0
  a->q0 = q0;
  EXPECT_EQ(cache.Claim(1, 2, q0), nullptr);  // still written until released
  cache.Release(1, 2);
  EXPECT_EQ(cache.held[1][2], 0);
  // Computed at q0: runs at q0 read it side by side; a run at another Theta(0) would rewrite it,
  // so it goes without while others read, and writes alone once they are done.
  EXPECT_EQ(cache.Claim(1, 2, q0), a);
  EXPECT_EQ(cache.Claim(1, 2, q0), a);
  EXPECT_EQ(cache.held[1][2], 2);
  EXPECT_EQ(cache.Claim(1, 2, other), nullptr);
  cache.Release(1, 2);
  EXPECT_EQ(cache.Claim(1, 2, other), nullptr);
  cache.Release(1, 2);
  EXPECT_EQ(cache.Claim(1, 2, other), a);
  EXPECT_EQ(cache.held[1][2], -1);
  EXPECT_EQ(cache.Claim(1, 2, q0), nullptr);  // being rewritten: no reader
  cache.Release(1, 2);
  EXPECT_EQ(cache.Claim(1, 2, Eigen::VectorXd::Zero(3)), a);  // another size: computed anew
  cache.Release(1, 2);
  cache.Release(1, 2);  // released twice: still free, not taken for a writer
  EXPECT_EQ(cache.held[1][2], 0);
  EXPECT_EQ(cache.Claim(1, 2, Eigen::VectorXd::Zero(3)), a);
}

TEST(Robustness, Eqs4And5NeighboursAndBorder) {
  // One guide pair, I = 7 lengths, R = 2. D1 = {1, 2, 3, 4, 5} (0-based): only i = 3 has all of
  // i-2..i+2 in D1; i = 2 would need i = 0; borders i < 2 and i > 4 are never in D2.
  std::vector<bool> d1 = {false, true, true, true, true, true, false};
  std::vector<bool> d2 = RobustFilter(d1, 7, 1, 1, 2);
  EXPECT_EQ(d2, (std::vector<bool>{false, false, false, true, false, false, false}));
  // All in D1: the border still removes i = 0, 1, 5, 6 (Eq. 5: 1 <= i - R, i + R <= I).
  d2 = RobustFilter(std::vector<bool>(7, true), 7, 1, 1, 2);
  EXPECT_EQ(d2, (std::vector<bool>{false, false, true, true, true, false, false}));
  // R = 0: D2 = D1.
  EXPECT_EQ(RobustFilter(d1, 7, 1, 1, 0), d1);
}

TEST(Robustness, NeighboursKeepTheirGuideConfiguration) {
  // I = 3, two configurations of guide a, one of b, R = 1: configuration 0 is robust at i = 1,
  // configuration 1 fails at i = 2 only, so it is not.
  const int I = 3, Ja = 2, Jb = 1;
  std::vector<bool> d1(I * Ja * Jb, true);
  d1[(2 * Ja + 1) * Jb + 0] = false;
  const std::vector<bool> d2 = RobustFilter(d1, I, Ja, Jb, 1);
  EXPECT_TRUE(d2[(1 * Ja + 0) * Jb]);
  EXPECT_FALSE(d2[(1 * Ja + 1) * Jb]);
  EXPECT_EQ(std::count(d2.begin(), d2.end(), true), 1);
}

// Two segments through guides A (1 config), B (3 configs), C (1 config).
struct Fixture2 {
  Scenario sc;
  std::vector<SegmentResult> segs;
  std::vector<int> subs = {20, 24, 28, 40, 44};  // C1: 20, 24, 28; C2: 40, 44
  Fixture2() {
    sc.thresholds = Thresholds{0.0, 1.02, 0.048};
    SegmentResult a;
    a.name = "C1";
    a.num_s = 3;
    a.num_a = 1;
    a.num_b = 3;
    SegmentResult b;
    b.name = "C2";
    b.num_s = 2;
    b.num_a = 3;
    b.num_b = 1;
    for (SegmentResult* s : {&a, &b}) {
      s->pvs.resize(s->num_s * s->num_a * s->num_b);
      for (int i = 0; i < s->num_s; ++i)
        for (int j = 0; j < s->num_a; ++j)
          for (int k = 0; k < s->num_b; ++k) {
            PvRecord& p = s->pvs[s->Index(i, j, k)];
            p.s_index = i;
            p.config_a = j;
            p.config_b = k;
            p.run = Record(0.0, 1.0, 0.1);
          }
    }
    segs = {a, b};
  }
  PvRecord& At(int seg, int i, int j, int k) { return segs[seg].pvs[segs[seg].Index(i, j, k)]; }
};

TEST(Join, Eq6OnlySharedGuideConfigurationsCombineAndEq7TakesTheShortest) {
  Fixture2 f;
  // C1 robust with B = 0 at S = 24 and with B = 2 at S = 20; C2 robust from B = 1 and B = 2.
  f.At(0, 1, 0, 0).in_d2 = true;
  f.At(0, 0, 0, 2).in_d2 = true;
  f.At(1, 0, 1, 0).in_d2 = true;
  f.At(1, 1, 2, 0).in_d2 = true;
  long long d3 = 0;
  std::optional<Combination> best;
  JoinSegments(f.segs, f.subs, f.sc, &d3, &best);
  // Only (C1: B = 2, S = 20) + (C2: B = 2, S = 44) share B's configuration.
  EXPECT_EQ(d3, 1);
  ASSERT_TRUE(best.has_value());
  EXPECT_EQ(best->total_sub_segments, 64);
  EXPECT_EQ(best->config, (std::vector<int>{0, 2, 0}));
  EXPECT_EQ(best->s_index, (std::vector<int>{0, 1}));
}

TEST(Join, NoSharedConfigurationMeansNoApplicablePv) {
  Fixture2 f;
  f.At(0, 1, 0, 0).in_d2 = true;
  f.At(1, 0, 1, 0).in_d2 = true;
  long long d3 = -1;
  std::optional<Combination> best;
  JoinSegments(f.segs, f.subs, f.sc, &d3, &best);
  EXPECT_EQ(d3, 0);
  EXPECT_FALSE(best.has_value());
}

TEST(Join, TiesOnLengthBrokenByTheMarginsInPriorityOrder) {
  Fixture2 f;
  // Two combinations of 20 + 40 = 60 through B = 0 and B = 1; the one through B = 1 has the
  // larger curvature margin, the one through B = 0 the larger stretch margin.
  f.At(0, 0, 0, 0).in_d2 = true;
  f.At(1, 0, 0, 0).in_d2 = true;
  f.At(0, 0, 0, 1).in_d2 = true;
  f.At(1, 0, 1, 0).in_d2 = true;
  f.At(0, 0, 0, 0).run = Record(0.0, 1.001, 0.050);
  f.At(0, 0, 0, 1).run = Record(0.0, 1.010, 0.090);
  long long d3 = 0;
  std::optional<Combination> best;
  f.sc.tie_break = {Margin::kCurvature, Margin::kStretch, Margin::kImpulse};
  JoinSegments(f.segs, f.subs, f.sc, &d3, &best);
  EXPECT_EQ(d3, 2);
  ASSERT_TRUE(best);
  EXPECT_EQ(best->config[1], 1);
  f.sc.tie_break = {Margin::kStretch, Margin::kCurvature, Margin::kImpulse};
  JoinSegments(f.segs, f.subs, f.sc, &d3, &best);
  ASSERT_TRUE(best);
  EXPECT_EQ(best->config[1], 0);
  // The combination's margin is the worst over its segments.
  EXPECT_NEAR(best->margins.stretch, 1.02 - 1.001, 1e-15);
  EXPECT_NEAR(best->margins.curvature, 0.050 - 0.048, 1e-15);
}

}  // namespace
}  // namespace cablepath
