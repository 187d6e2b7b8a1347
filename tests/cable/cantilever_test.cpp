// The Appendix experiment against analytic cantilevers: small deflection (closed form) and large
// deflection (elastica by shooting, computed in the test). Tolerance: tip position within 0.5% of L.
#include <gtest/gtest.h>

#include <cmath>

#include "cable/cantilever.h"
#include "cable/cable.h"
#include "tests/cable/elastica_reference.h"
#include "engine/settle.h"

namespace cablepath {
namespace {

constexpr double kL = 0.1;      // m
constexpr double kMass = 0.08;  // kg/m
constexpr double kG = 9.8;      // m/s^2

// Properties whose joint bending stiffness gives EI for the pitch; rotational damping scaled with
// the stiffness so that the creep time zeta/kappa stays 0.5 s (the equilibrium does not depend
// on damping; this only keeps the settling time short for the softest cases).
CableProperties WithRigidity(double ei, double pitch = 0.005) {
  CableProperties p;
  p.pitch = pitch;
  p.cylinder_length = 0.7 * pitch;
  p.mass_per_length = kMass;
  p.stiffness_bend = ei / pitch;
  p.damping_rot = 0.5 * p.stiffness_bend;
  return p;
}

CantileverResult RunCase(const CableProperties& p, double tip_load, double gravity,
                         StepOptions step = StepOptions{2e-3, 1, 2}) {
  CantileverRun run;
  run.length = kL;
  run.tip_load = tip_load;
  run.gravity = gravity;
  run.max_time = 60.0;
  run.speed_tol = 1e-6;
  run.step = step;
  return RunCantilever(p, run);
}

class SelfWeight : public ::testing::TestWithParam<double> {};

TEST_P(SelfWeight, TipWithinHalfPercentOfLengthOfElastica) {
  const double alpha = GetParam();  // w L^3 / EI
  const double w = kMass * kG;
  const double ei = w * kL * kL * kL / alpha;
  const CantileverResult r = RunCase(WithRigidity(ei), 0.0, kG);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_TRUE(r.settled);
  double ref_drop, ref_reach;
  if (alpha <= 0.1) {
    ref_drop = w * std::pow(kL, 4) / (8 * ei);  // closed form, small deflection
    ref_reach = kL;
  } else {
    const auto ref = testing::ElasticaByBackwardShooting(kL, ei, w, 0.0);
    ref_drop = ref.drop;
    ref_reach = ref.reach;
  }
  EXPECT_NEAR(r.tip_drop, ref_drop, 0.005 * kL);
  EXPECT_NEAR(r.tip_reach, ref_reach, 0.005 * kL);
}
INSTANTIATE_TEST_SUITE_P(Cantilever, SelfWeight, ::testing::Values(0.1, 1.0, 5.0, 20.0));

class TipLoad : public ::testing::TestWithParam<double> {};

TEST_P(TipLoad, TipWithinHalfPercentOfLengthOfElastica) {
  const double beta = GetParam();  // P L^2 / EI
  const double ei = 3.55e-4;
  const double p = beta * ei / (kL * kL);
  const CantileverResult r = RunCase(WithRigidity(ei), p, 0.0);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_TRUE(r.settled);
  double ref_drop, ref_reach;
  if (beta <= 0.1) {
    ref_drop = p * kL * kL * kL / (3 * ei);
    ref_reach = kL;
  } else {
    const auto ref = testing::ElasticaByBackwardShooting(kL, ei, 0.0, p);
    ref_drop = ref.drop;
    ref_reach = ref.reach;
  }
  EXPECT_NEAR(r.tip_drop, ref_drop, 0.005 * kL);
  EXPECT_NEAR(r.tip_reach, ref_reach, 0.005 * kL);
}
INSTANTIATE_TEST_SUITE_P(Cantilever, TipLoad, ::testing::Values(0.1, 1.0, 5.0, 20.0));

// Settled shape of a cantilever with the given solver options.
std::vector<Vec3> SettledShape(const StepOptions& opt) {
  const double w = kMass * kG;
  const CableProperties p = WithRigidity(w * kL * kL * kL / 5.0);
  const Cable seg = Cable::Cantilever(p, 20, Vec3(0, 0, -kG));
  ChainState s = ChainState::AtRest(seg.StraightPoses(Pose{}));
  ChainWorkspace ws(seg.model());
  EXPECT_TRUE(Settle(seg.model(), s, opt, ws, 60.0, 1e-6));
  return s.p;
}

double MaxDistance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

TEST(Convergence, SettledShapeIndependentOfStepSubstepsIterations) {
  const StepOptions base{2e-3, 2, 4};
  const auto ref = SettledShape(base);
  EXPECT_LT(MaxDistance(ref, SettledShape(StepOptions{1e-3, 2, 4})), 1e-3 * kL) << "dt halved";
  EXPECT_LT(MaxDistance(ref, SettledShape(StepOptions{2e-3, 1, 4})), 1e-3 * kL) << "substeps halved";
  EXPECT_LT(MaxDistance(ref, SettledShape(StepOptions{2e-3, 2, 2})), 1e-3 * kL) << "iterations halved";
}

TEST(Convergence, ErrorAgainstElasticaFallsAsOneOverNSquared) {
  const double w = kMass * kG;
  const double ei = w * kL * kL * kL / 5.0;
  const auto ref = testing::ElasticaByBackwardShooting(kL, ei, w, 0.0);
  std::vector<double> err;
  for (double pitch : {0.01, 0.005, 0.0025}) {
    const CantileverResult r = RunCase(WithRigidity(ei, pitch), 0.0, kG);
    ASSERT_TRUE(r.settled);
    err.push_back(std::hypot(r.tip_drop - ref.drop, r.tip_reach - ref.reach));
  }
  // Second order: halving the pitch divides the error by about 4 (order > 1.7 accepted).
  EXPECT_GT(std::log2(err[0] / err[1]), 1.7) << err[0] << " " << err[1];
  EXPECT_GT(std::log2(err[1] / err[2]), 1.7) << err[1] << " " << err[2];
}

TEST(Cantilever, RejectsLengthNotMultipleOfPitch) {
  CantileverRun run;
  run.length = 0.1012;
  try {
    RunCantilever(CableProperties{}, run);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("length [m] = 0.1012"), std::string::npos) << e.what();
  }
  // 10^6 km of cable: refused before any of it is allocated (it once grew by 200 MB/s).
  run.length = 1e6;
  try {
    RunCantilever(CableProperties{}, run);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at most 10 000 sub-segment pitches"), std::string::npos) << e.what();
  }
  run.length = 10000 * CableProperties{}.pitch;  // the bound itself is valid
  EXPECT_NO_THROW(run.Validate(CableProperties{}));
  // Steps bounded: 10^6 s at 1 us once ran without end.
  run.length = 0.1;
  run.step.dt = 1e-6;
  run.max_time = 1e6;
  EXPECT_THROW(run.Validate(CableProperties{}), std::invalid_argument);
}

TEST(Cantilever, ATinyStepDoesNotSettleBeforeTheCableSags) {
  // Calm is counted over 40 ms, not 20 steps: at dt = 1e-8 s twenty steps are 0.2 us, and the
  // cable, still straight, was reported settled with no drop (the elastica: 26 mm).
  CantileverRun run;
  run.step.dt = 1e-8;
  run.max_time = 1e-3;
  const CantileverResult r = RunCantilever(CableProperties{}, run);
  EXPECT_FALSE(r.settled);
  EXPECT_TRUE(r.status.ok());
}

}  // namespace
}  // namespace cablepath
