// Candidates of the paper's study that once went wrong, each run on its own.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "optimize/pipeline.h"

namespace cablepath {
namespace {

// yaw0, C4 index 443 (S4 = 64, G4 configuration 11, G6 fixed): its implicit solve diverged at
// step 200 ("body 18: speed 51.6 m/s") on an input that is physical. Run through the whole motion
// (no stop at the first violation), it must stay finite and bounded, and its stretch must stay
// physical (the stiff joints hold: below 105 %).
TEST(Regression, StudyPvYaw0C4Index443StaysBounded) {
  const Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml");
  const Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex("yaw0")]);
  const SegmentSpec& c4 = sc.segments[1];
  ASSERT_EQ(c4.name, "C4");
  const int num_a = static_cast<int>(sc.guides[c4.from].candidates.size());
  const int num_b = static_cast<int>(sc.guides[c4.to].candidates.size());
  const int index = 443, s_index = index / (num_a * num_b), config_a = (index / num_b) % num_a;
  ASSERT_EQ(c4.sub_segments[s_index], 64);
  ASSERT_EQ(config_a, 11);
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  const GuideSpec& ga = sc.guides[c4.from];
  const GuideSpec& gb = sc.guides[c4.to];
  const std::vector<GuideFrame> guides{{ga.name, ga.link_index, ga.candidates[config_a].ToPose()},
                                       {gb.name, gb.link_index, gb.candidates[0].ToPose()}};
  RunOptions opt = sc.run;  // the study's settings, without its stops
  const RunRecord r = RunCable(*sc.robot, world, sc.cable, guides, {64}, motion, opt);
  EXPECT_NE(r.status, RunStatus::kDiverged) << r.message;
  EXPECT_NE(r.status, RunStatus::kFailed) << r.message;
  EXPECT_FALSE(r.stopped_early) << r.message;
  EXPECT_LT(r.max_stretch.value, 1.05);
}

}  // namespace
}  // namespace cablepath
