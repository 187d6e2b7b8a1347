// A run whose contact queries failed is not trusted: a failed query gives no impulse, so such a
// record would pass Condition 1 by default (status contact_query_failed, and not in D1).
#include <gtest/gtest.h>

#include "optimize/pipeline.h"
#include "tests/sim/same_record.h"

namespace cablepath {
namespace {

TEST(CableRun, FailedContactQueriesFailTheRun) {
  const Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml");
  const Motion motion = sc.BuildMotion(sc.motions.front());
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  // C4 (G4 to G6) over the arm, which its sub-segments query (against link p5 and the tool).
  const SegmentSpec& seg = sc.segments[1];
  const std::vector<GuideFrame> guides{{sc.guides[1].name, sc.guides[1].link_index,
                                        sc.guides[1].candidates[0].ToPose()},
                                       {sc.guides[2].name, sc.guides[2].link_index,
                                        sc.guides[2].candidates[0].ToPose()}};
  RunOptions opt = sc.run;
  const RunRecord clean = RunCable(*sc.robot, world, sc.cable, guides, {seg.sub_segments[1]}, motion, opt);
  EXPECT_EQ(clean.failed_contact_queries, 0);
  opt.contact.inject_query_failures = true;
  const RunRecord faulty = RunCable(*sc.robot, world, sc.cable, guides, {seg.sub_segments[1]}, motion, opt);
  EXPECT_GT(faulty.failed_contact_queries, 0);
  EXPECT_EQ(faulty.status, RunStatus::kContactQueryFailed);
  EXPECT_STREQ(RunStatusName(faulty.status), "contact_query_failed");
  std::string violated;
  EXPECT_FALSE(MeetsConditions(faulty, sc.thresholds, &violated));
  EXPECT_NE(violated.find("contact_query_failed"), std::string::npos) << violated;
}

// A run that starts from a reused start state (StartState, as the optimizer's start cache does for
// every motion after the first) keeps the settle's failed queries: its record is the one the run
// that settled gives (docs/DETERMINISM.md, "the same records alone or after others").
TEST(CableRun, ReusedStartStateKeepsItsFailedQueries) {
  const Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml");
  const Motion motion = sc.BuildMotion(sc.motions.front());
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  const std::vector<GuideFrame> guides{{sc.guides[1].name, sc.guides[1].link_index,
                                        sc.guides[1].candidates[0].ToPose()},
                                       {sc.guides[2].name, sc.guides[2].link_index,
                                        sc.guides[2].candidates[0].ToPose()}};
  RunOptions opt = sc.run;
  opt.contact.inject_query_failures = true;
  const std::vector<int> subs{sc.segments[1].sub_segments[1]};
  StartState start;
  const RunRecord first = RunCable(*sc.robot, world, sc.cable, guides, subs, motion, opt, {}, nullptr, &start);
  ASSERT_TRUE(start.valid);
  EXPECT_GT(start.failed_contact_queries, 0);  // the settle queried, and every query failed
  const RunRecord again = RunCable(*sc.robot, world, sc.cable, guides, subs, motion, opt, {}, nullptr, &start);
  ExpectSameRecord(again, first, "reused start state");
}

TEST(CableRun, StatusNamesRoundTrip) {
  for (RunStatus s : {RunStatus::kOk, RunStatus::kDiverged, RunStatus::kFailed, RunStatus::kTooShort,
                      RunStatus::kNotSettled, RunStatus::kContactQueryFailed, RunStatus::kCrashed}) {
    RunStatus back = RunStatus::kOk;
    ASSERT_TRUE(ParseRunStatus(RunStatusName(s), &back));
    EXPECT_EQ(back, s);
  }
  RunStatus x;
  EXPECT_FALSE(ParseRunStatus("5", &x));
}

}  // namespace
}  // namespace cablepath
