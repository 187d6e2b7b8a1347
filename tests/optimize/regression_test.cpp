// Candidates of the paper's study that once went wrong, each run on its own.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>

#include "optimize/pipeline.h"

namespace cablepath {
namespace {

// Runs PV `index` of segment C4 of the paper's study over `motion`, through the whole motion (the
// study's settings without its stops). `chord_ratio`: the guides' largest distance over the
// motion divided by the segment's length.
RunRecord RunStudyC4(const std::string& motion_name, int index, int* sub_segments, double* chord_ratio) {
  const Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml");
  const Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex(motion_name)]);
  const SegmentSpec& c4 = sc.segments[1];
  const int num_a = static_cast<int>(sc.guides[c4.from].candidates.size());
  const int num_b = static_cast<int>(sc.guides[c4.to].candidates.size());
  const int s_index = index / (num_a * num_b), config_a = (index / num_b) % num_a, config_b = index % num_b;
  *sub_segments = c4.sub_segments[s_index];
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  const GuideSpec& ga = sc.guides[c4.from];
  const GuideSpec& gb = sc.guides[c4.to];
  const std::vector<GuideFrame> guides{{ga.name, ga.link_index, ga.candidates[config_a].ToPose()},
                                       {gb.name, gb.link_index, gb.candidates[config_b].ToPose()}};
  *chord_ratio = 0.0;
  for (const Eigen::VectorXd& q : motion.q) {
    const std::vector<Pose> x = sc.robot->ForwardKinematics(q);
    const Vec3 d = (x[ga.link_index] * guides[0].X_LG).p - (x[gb.link_index] * guides[1].X_LG).p;
    *chord_ratio = std::max(*chord_ratio, d.norm() / (*sub_segments * sc.cable.pitch));
  }
  return RunCable(*sc.robot, world, sc.cable, guides, {*sub_segments}, motion, sc.run);
}

// yaw0, C4 index 443 (S4 = 64, G4 configuration 11) was reported diverging at step 200 ("body 18:
// speed 51.6 m/s"), and the study's yaw-90 C4 index 237 (S4 = 52, G4 configuration 21, lying on
// the arm at Theta(0)) diverged while settling its start state ("diverged at step 0, body 20:
// speed 50.8 m/s"; fixed by the friction bound shared by a substep's contact iterations, and the
// static solve's shorter steps near the minimum). yaw-90 C4:241 (S4 = 52, G4 configuration 25)
// settled but diverged at 1.39 s ("body 28: speed 50.0 m/s"): the motion pulls its guides 314 mm
// apart, 21 % beyond its 260 mm, and the taut cable's sub-segments overshot their turning (fixed
// by the joints' tension in the rotational inertia, engine/solver.cpp; Tension.* in
// tests/engine). Inputs that are physical: each must stay finite and bounded, and where it
// finishes its stretch must stay physical: the stiff joints hold (below 105 %), or, for a cable
// its guides pull taut, stay within 0.5 % of their largest distance over its length.
TEST(Regression, StudyPvsOnceDivergingStayBounded) {
  for (const auto& [motion, index] : {std::pair<std::string, int>{"yaw0", 443}, {"yaw-90", 237}, {"yaw-90", 241}}) {
    int s = 0;
    double chord = 0.0;
    const RunRecord r = RunStudyC4(motion, index, &s, &chord);
    const std::string what = motion + " C4:" + std::to_string(index) + " (S4 = " + std::to_string(s) + ")";
    EXPECT_NE(r.status, RunStatus::kDiverged) << what << ": " << r.message;
    EXPECT_NE(r.status, RunStatus::kFailed) << what << ": " << r.message;
    if (r.status == RunStatus::kOk) {
      EXPECT_LT(r.max_stretch.value, std::max(1.05, 1.005 * chord)) << what << ", guides " << chord << " x its length";
    }
  }
}

}  // namespace
}  // namespace cablepath
