// Motions: CSV round trip and errors, synchronised trapezoids within the limits, the paper's
// pick-and-place reaching its poses, an unreachable pose named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "robot/motion.h"
#include "robot/urdf_loader.h"

namespace cablepath {
namespace {

const std::string kViper = std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf";
constexpr double kDeg = M_PI / 180;

MotionLimits ViperLimits() {
  MotionLimits l;
  l.max_velocity.resize(6);
  l.max_velocity << 328, 300, 375, 375, 375, 600;
  l.max_velocity *= kDeg;
  l.max_acceleration = 2.0 * l.max_velocity;
  return l;
}

// The default study's initial pose (data/scenarios/viper850-pick-place.yaml).
Eigen::VectorXd Start() {
  Eigen::VectorXd s(6);
  s << 0, -90, 180, 0, 115, 180;
  return s;
}

std::string Temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + name)).string();
}

// Sec. 3.4-3.5 of the paper: at alpha = 45 deg L3 and L4 are not turned against each other at the
// place pose, and J4 turns further the lower the place yaw. With the model's end effector (grasp
// axis 45 deg off the flange axis, data/robots/viper850/README.md) the place pose's J4 is 0 at
// 45 deg and grows steadily to -90 deg; every step of the motion stays near the previous one
// (one IK branch, no flip).
TEST(Motion, PlacePoseTurnsJ4MoreAsTheYawFalls) {
  const RobotModel r = LoadUrdf(kViper);
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  const MotionLimits lim = ViperLimits();
  const int j4 = 3;
  double previous = -1.0;
  for (int yaw = 45; yaw >= -90; yaw -= 15) {
    const std::vector<TransitPose> poses = PickAndPlacePoses(Start(), yaw);
    ASSERT_EQ(poses.size(), 4u);  // initial -> pick -> place -> initial
    const Motion m = PlanMotion("yaw", r, tool, poses, Start() * kDeg, lim, 1e-3);
    // The place pose: where the tool is nearest (400, 400, 170) mm.
    double best = 1e9, j4_place = 0;
    for (const auto& q : m.q) {
      const double d = (r.ForwardKinematics(q)[tool.link].p - Vec3(0.4, 0.4, 0.17)).norm();
      if (d < best) best = d, j4_place = q[j4];
    }
    ASSERT_LT(best, 1e-6) << yaw;
    const double turn = std::abs(j4_place) / kDeg;
    if (yaw == 45) {
      EXPECT_LT(turn, 1e-6);
    } else {
      // Steadily: at least 5 deg more for every 15 deg of yaw.
      EXPECT_GT(turn, previous + 5.0) << "yaw " << yaw;
    }
    previous = turn;
    for (size_t k = 1; k < m.q.size(); ++k)
      ASSERT_LT((m.q[k] - m.q[k - 1]).cwiseAbs().maxCoeff(), 1.0 * kDeg) << "jump at sample " << k;
  }
  EXPECT_GT(previous, 60.0);  // at -90 deg
}

TEST(Motion, PickAndPlaceReachesPosesWithinLimits) {
  const RobotModel r = LoadUrdf(kViper);
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  const MotionLimits lim = ViperLimits();
  const Motion m = PlanMotion("yaw-45", r, tool, PickAndPlacePoses(Start(), -45), Start() * kDeg, lim, 1e-3);
  ASSERT_GT(m.q.size(), 1000u);
  // The tool passes through the pick and place positions (mm) with the place yaw.
  double best_pick = 1e9, best_place = 1e9;
  for (const auto& q : m.q) {
    const Pose X = r.ForwardKinematics(q)[tool.link];
    best_pick = std::min(best_pick, (X.p - Vec3(0.5, 0, 0.17)).norm());
    best_place = std::min(best_place, (X.p - Vec3(0.4, 0.4, 0.17)).norm());
  }
  EXPECT_LT(best_pick, 1e-6);
  EXPECT_LT(best_place, 1e-6);
  // Starts and ends at the start pose; velocities and accelerations within the limits.
  EXPECT_LT((m.q.front() - Start() * kDeg).norm(), 1e-12);
  EXPECT_LT((m.q.back() - Start() * kDeg).norm(), 1e-9);
  for (size_t k = 1; k + 1 < m.q.size(); ++k) {
    const Eigen::VectorXd v = (m.q[k + 1] - m.q[k - 1]) / (2 * m.dt);
    const Eigen::VectorXd a = (m.q[k + 1] - 2 * m.q[k] + m.q[k - 1]) / (m.dt * m.dt);
    for (int d = 0; d < 6; ++d) {
      ASSERT_LE(std::abs(v[d]), lim.max_velocity[d] * 1.001) << k << " " << d;
      // Finite differences straddle the acceleration jumps: allow one sample's smoothing.
      ASSERT_LE(std::abs(a[d]), lim.max_acceleration[d] * 1.001 + 1e-6) << k << " " << d;
    }
  }
}

TEST(Motion, UnreachablePoseIsNamed) {
  const RobotModel r = LoadUrdf(kViper);
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  std::vector<TransitPose> poses = PickAndPlacePoses(Start(), 0);
  poses[2].xyz_mm = Vec3(1400, 400, 170);
  try {
    PlanMotion("far", r, tool, poses, Start() * kDeg, ViperLimits(), 1e-3);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("pose 2 ('place'): unreachable"), std::string::npos) << e.what();
  }
}

TEST(Motion, CsvRoundTrip) {
  const RobotModel r = LoadUrdf(kViper);
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  const Motion m = PlanMotion("yaw0", r, tool, PickAndPlacePoses(Start(), 0), Start() * kDeg, ViperLimits(), 2e-3);
  const std::string path = Temp("motion.csv");
  SaveMotionCsv(path, r, m);
  const Motion back = LoadMotionCsv(path, r, 2e-3);
  std::filesystem::remove(path);
  ASSERT_EQ(back.q.size(), m.q.size());
  for (size_t k = 0; k < m.q.size(); ++k) ASSERT_LT((back.q[k] - m.q[k]).norm(), 1e-9) << k;
}

TEST(Motion, CsvResampledAtTheStepInRadiansOrDegrees) {
  const RobotModel r = LoadUrdf(kViper);
  const std::string path = Temp("rad.csv");
  std::ofstream(path) << "time_s,J1_rad,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n"
                         "0,0,-90,180,0,90,0\n"
                         "1,0.5,-90,180,0,90,10\n";
  const Motion m = LoadMotionCsv(path, r, 0.25);
  std::filesystem::remove(path);
  ASSERT_EQ(m.q.size(), 5u);
  EXPECT_NEAR(m.q[2][0], 0.25, 1e-12);      // linear in time, radians
  EXPECT_NEAR(m.q[2][5], 5 * kDeg, 1e-12);  // degrees converted
}

TEST(Motion, ACoarseStepStillEndsAtTheLastPoseOrRow) {
  // Sampled up to the first step at or after the end, which holds the last pose: a step that
  // does not divide the motion once cut it short (a last pose never reached, J1 1.6 deg off).
  const RobotModel r = LoadUrdf(kViper);
  const std::string path = Temp("coarse.csv");
  std::ofstream(path) << "time_s,J1_deg,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n"
                         "0,0,-90,180,0,90,0\n"
                         "0.25,20,-90,180,0,90,0\n";
  const Motion csv = LoadMotionCsv(path, r, 0.1);
  std::filesystem::remove(path);
  ASSERT_EQ(csv.q.size(), 4u);  // 0, 0.1, 0.2, 0.3 s
  EXPECT_NEAR(csv.q[2][0], 16 * kDeg, 1e-12);
  EXPECT_EQ(csv.q[3][0], 20 * kDeg);  // the last row itself
  // Transit poses: the same step ends at the planned motion's last pose, past its planned end.
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  const std::vector<TransitPose> poses = PickAndPlacePoses(Start(), 0);
  const Motion fine = PlanMotion("yaw0", r, tool, poses, Start() * kDeg, ViperLimits(), 1e-3);
  for (double dt : {0.07, 0.3}) {
    const Motion m = PlanMotion("yaw0", r, tool, poses, Start() * kDeg, ViperLimits(), dt);
    EXPECT_GE(m.duration(), fine.duration() - 1e-3) << dt;
    EXPECT_LT(m.duration(), fine.duration() + dt) << dt;
    EXPECT_LT((m.q.back() - fine.q.back()).norm(), 1e-12) << dt;
  }
  // A step longer than a move: each move takes at least one step (a 10 s step once sampled only
  // the start pose, twice, and the motion never moved).
  const Motion coarse = PlanMotion("yaw0", r, tool, poses, Start() * kDeg, ViperLimits(), 10.0);
  ASSERT_GE(coarse.q.size(), 4u);
  double farthest = 0.0;
  for (const Eigen::VectorXd& q : coarse.q) farthest = std::max(farthest, (q - coarse.q.front()).norm());
  EXPECT_GT(farthest, 0.5);  // it reaches out to pick and place (rad)
  EXPECT_LT((coarse.q.back() - fine.q.back()).norm(), 1e-12);
}

// The error LoadMotionCsv gives for a CSV with this text ("" if none).
std::string CsvError(const RobotModel& r, const std::string& text) {
  const std::string path = Temp("bad.csv");
  std::ofstream(path) << text;
  std::string e;
  try {
    LoadMotionCsv(path, r, 1e-3);
  } catch (const std::exception& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  return e;
}

TEST(Motion, CsvErrorsNameLineColumnAndValue) {
  const RobotModel r = LoadUrdf(kViper);
  std::string e = CsvError(r,
                           "time_s,J1_deg,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n"
                           "0,0,-90,180,0,90,0\n"
                           "0.1,0,-90,abc,0,90,0\n");
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("'J3_deg'"), std::string::npos) << e;
  EXPECT_NE(e.find("'abc'"), std::string::npos) << e;
  e = CsvError(r,
               "time_s,J1_deg,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n"
               "0,0,-90,180,0,90,0\n"
               "0.1,0,60,180,0,90,0\n");
  EXPECT_NE(e.find("joint 'J2' = 60 deg"), std::string::npos) << e;
  e = CsvError(r, "time_s,J1_deg,J9_deg\n0,0,0\n");
  EXPECT_NE(e.find("no joint 'J9'"), std::string::npos) << e;
  // A length for a revolute joint (once read as radians: 0.00282 m became 0.16 deg).
  e = CsvError(r, "time_s,J1_m,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n0,0,-90,180,0,90,0\n0.1,0.00282,-90,180,0,90,0\n");
  EXPECT_NE(e.find("column 'J1_m': unit 'm' for the revolute joint 'J1' (use deg or rad)"), std::string::npos) << e;
}

}  // namespace
}  // namespace cablepath
