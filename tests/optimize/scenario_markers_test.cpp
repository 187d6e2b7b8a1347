// The simulate section's markers, marker times and snapshot times (optimize/scenario.cpp,
// ParseSimulateMarkers, Scenario::MarkerTimes and CheckSnapshotTimes): defaults, explicit keys, and errors naming the key and the value.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "optimize/scenario.h"

namespace cablepath {
namespace {

const std::string kDefault = std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml";

// The default study's text with `from` replaced by `to`, written to tests/data (its robot path
// rewritten to resolve from there).
std::string Variant(const std::string& from, const std::string& to) {
  std::ifstream in(kDefault);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const size_t urdf = text.find("urdf: ../robots/");
  EXPECT_NE(urdf, std::string::npos);
  text.replace(urdf, 16, "urdf: ../../data/robots/");
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const std::string path = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/markers-variant-" +
                           std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& from, const std::string& to) {
  const std::string path = Variant(from, to);
  std::string e;
  try {
    const Scenario sc = LoadScenario(path);
    const Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex(sc.simulate.motion)]);
    sc.MarkerTimes(motion);
    sc.CheckSnapshotTimes(motion);
  } catch (const std::exception& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(e.find("markers-variant-"), std::string::npos) << "file not named: " << e;
  return e;
}

const std::string kTimes = "  snapshot_times_s: [0, 1.0, 2.0]";

TEST(ScenarioMarkers, DefaultsAreTheSegmentMiddlesAtPickHalfwayAndPlace) {
  const Scenario sc = LoadScenario(kDefault);
  const SimulateSpec& sim = sc.simulate;
  ASSERT_EQ(sim.markers.size(), 2u);
  EXPECT_EQ(sim.markers[0].name, "C3_mid");
  EXPECT_DOUBLE_EQ(sim.markers[0].arc, 0.5 * 32 * 0.005);
  EXPECT_EQ(sim.markers[1].name, "C4_mid");
  EXPECT_EQ(sim.markers[1].segment, 1);
  ASSERT_EQ(sim.marker_times.size(), 3u);
  EXPECT_EQ(sim.marker_times[0].label, "pick");
  EXPECT_EQ(sim.marker_times[1].label, "pick..place");
  EXPECT_EQ(sim.marker_times[2].label, "place");
  // At those times the arm is where the motion says: the tool at the pick and place positions
  // (Sec. 3.2), and halfway through the move between them in joint space (a symmetric trapezoid).
  const Motion m = sc.BuildMotion(sc.motions[sc.MotionIndex(sim.motion)]);
  const std::vector<double> t = sc.MarkerTimes(m);
  ASSERT_EQ(t.size(), 3u);
  const int tool = sc.robot->LinkIndex(sc.tool_link);
  auto sample = [&](double time) { return m.q[static_cast<size_t>(std::lround(time / m.dt))]; };
  const Vec3 pick = sc.robot->ForwardKinematics(sample(t[0]))[tool].p;
  const Vec3 place = sc.robot->ForwardKinematics(sample(t[2]))[tool].p;
  EXPECT_NEAR((pick - Vec3(0.5, 0, 0.17)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((place - Vec3(0.4, 0.4, 0.17)).norm(), 0.0, 1e-6);
  // The pick pose is held for its dwell (0.2 s): the marker time is its end, the move starts then.
  for (double before : {0.19, 0.1, 0.01}) EXPECT_NEAR((sample(t[0] - before) - sample(t[0])).norm(), 0.0, 1e-12);
  EXPECT_GT((sample(t[0] + 0.05) - sample(t[0])).norm(), 1e-3);
  const Eigen::VectorXd mid = 0.5 * (sample(t[0]) + sample(t[2] - 0.2));
  EXPECT_LT((sample(t[1]) - mid).norm(), 2e-3);  // rad, within one step's motion of the middle
}

TEST(ScenarioMarkers, ExplicitMarkersAndTimes) {
  const std::string path = Variant(kTimes, kTimes +
                                               "\n  markers:\n    - {segment: C4, arc_mm: 100}\n"
                                               "    - {name: end, segment: C4, arc_mm: 320}\n"
                                               "  marker_times: [0.5, pick, place..start]\n");
  const Scenario sc = LoadScenario(path);
  std::filesystem::remove(path);
  const SimulateSpec& sim = sc.simulate;
  ASSERT_EQ(sim.markers.size(), 2u);
  EXPECT_EQ(sim.markers[0].name, "C4_100mm");
  EXPECT_DOUBLE_EQ(sim.markers[0].arc, 0.1);
  EXPECT_EQ(sim.markers[1].name, "end");
  ASSERT_EQ(sim.marker_times.size(), 3u);
  EXPECT_EQ(sim.marker_times[0].label, "0.5s");
  EXPECT_DOUBLE_EQ(sim.marker_times[0].time, 0.5);
  EXPECT_EQ(sim.marker_times[1].pose, 1);
  EXPECT_EQ(sim.marker_times[2].pose, 2);
  EXPECT_EQ(sim.marker_times[2].pose_to, 3);
  const Motion m = sc.BuildMotion(sc.motions[sc.MotionIndex(sim.motion)]);
  const std::vector<double> t = sc.MarkerTimes(m);
  EXPECT_DOUBLE_EQ(t[0], 0.5);
  EXPECT_NEAR(t[1], m.visits[1].leave, m.dt);
  EXPECT_LE(t[1], m.visits[1].leave);
  EXPECT_DOUBLE_EQ(t[2], 0.5 * (m.visits[2].leave + m.visits[3].arrive));
}

TEST(ScenarioMarkers, BadKeysNamedWithTheirValues) {
  auto err = [&](const std::string& extra) { return ErrorOf(kTimes, kTimes + "\n" + extra); };
  EXPECT_NE(err("  markers: [{segment: C5, arc_mm: 10}]").find("simulate.markers[0].segment': no segment named 'C5'"),
            std::string::npos);
  EXPECT_NE(err("  markers: [{segment: C3, arc_mm: 200}]")
                .find("simulate.markers[0].arc_mm': must be in [0, 160] (the length of C3 here), got 200"),
            std::string::npos);
  EXPECT_NE(err("  markers: [{segment: C3, arc_mm: 10}, {segment: C3, arc_mm: 10}]")
                .find("simulate.markers[1].name': duplicate marker name 'C3_10mm'"),
            std::string::npos);
  EXPECT_NE(err("  markers: [{segment: C3, at_mm: 10}]").find("simulate.markers[0].at_mm': unknown key"),
            std::string::npos);
  EXPECT_NE(
      err("  marker_times: [lift]")
          .find(
              "simulate.marker_times[0]': no transit pose 'lift' in motion 'yaw0' (poses: start, pick, place, start)"),
      std::string::npos);
  EXPECT_NE(err("  marker_times: [start]").find("passes pose 'start' more than once"), std::string::npos);
  EXPECT_NE(err("  marker_times: [pick..start]")
                .find("simulate.marker_times[0]': motion 'yaw0' has no move from pose 'pick' to the next pose 'start'"),
            std::string::npos);
  EXPECT_NE(err("  marker_times: [-1]").find("simulate.marker_times[0]': must be >= 0, got -1"), std::string::npos);
  EXPECT_NE(err("  marker_times: [pick, pick]").find("'pick' given twice"), std::string::npos);
  EXPECT_NE(err("  marker_times: [1000]")
                .find("simulate.marker_times[0]': 1000s is at 1000 s, after the end of motion 'yaw0'"),
            std::string::npos);
  // Half a step past the end: its nearest step (rounding half away) is past the last one, so it
  // was never written; refused as after the end. Half a step before it is the last step's.
  const Scenario sc = LoadScenario(kDefault);
  const Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex(sc.simulate.motion)]);
  const double end = motion.duration();
  char late[64], last[64];
  std::snprintf(late, sizeof late, "  marker_times: [%.17g]", end + 0.5 * motion.dt);
  std::snprintf(last, sizeof last, "  marker_times: [%.17g]", end + 0.49 * motion.dt);
  EXPECT_NE(err(late).find("after the end of motion 'yaw0'"), std::string::npos) << late;
  const std::string ok_path = Variant(kTimes, kTimes + "\n" + last);
  const Scenario ok = LoadScenario(ok_path);
  std::filesystem::remove(ok_path);
  EXPECT_NO_THROW(ok.MarkerTimes(motion)) << last;
}

TEST(ScenarioMarkers, SnapshotTimesTwiceOrAfterTheMotionRefused) {
  // Once: [1.0, 1.0] wrote every row twice, [100] none, both silently.
  std::string e = ErrorOf(kTimes, "  snapshot_times_s: [0, 1.0, 1.0]");
  EXPECT_NE(e.find("key 'simulate.snapshot_times_s': 1 given twice"), std::string::npos) << e;
  e = ErrorOf(kTimes, "  snapshot_times_s: [0, 100]");
  EXPECT_NE(e.find("key 'simulate.snapshot_times_s[1]': 100 s is after the end of motion 'yaw0'"), std::string::npos)
      << e;
}

}  // namespace
}  // namespace cablepath
