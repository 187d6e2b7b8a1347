// Inverse kinematics round trips over many random reachable poses, and a rejected unreachable one.
#include <gtest/gtest.h>

#include <random>

#include "robot/kinematics.h"
#include "robot/urdf_loader.h"

namespace cablepath {
namespace {

const std::string kViper = std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf";

TEST(Ik, RoundTripOverRandomReachablePoses) {
  const RobotModel r = LoadUrdf(kViper);
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int solved = 0;
  const int trials = 100;
  for (int t = 0; t < trials; ++t) {
    // A random configuration inside the limits gives a reachable target; the seed is a nearby
    // configuration (as the previous pose of a motion is).
    Eigen::VectorXd q(6), seed(6);
    for (int d = 0; d < 6; ++d) {
      const RobotJoint& j = r.joints[r.dof_joints[d]];
      const double mid = 0.5 * (j.lower + j.upper), half = 0.4 * (j.upper - j.lower);
      q[d] = std::clamp(mid + half * u(rng), j.lower + 0.2, j.upper - 0.2);
      seed[d] = std::clamp(q[d] + 0.15 * u(rng), j.lower, j.upper);
    }
    const Pose target = r.ForwardKinematics(q)[tool.link];
    Eigen::VectorXd sol;
    if (!SolveIk(r, tool, target, seed, &sol)) continue;
    ++solved;
    const Pose got = r.ForwardKinematics(sol)[tool.link];
    EXPECT_LT((got.p - target.p).norm(), 1e-6) << t;
    EXPECT_LT(LogMap(got.q * target.q.conjugate()).norm(), 1e-6) << t;
    EXPECT_NO_THROW(r.CheckLimits(sol, "ik"));
  }
  EXPECT_GE(solved, 98);
}

TEST(Ik, UnreachablePoseRejected) {
  const RobotModel r = LoadUrdf(kViper);
  const LinkFrame tool{r.LinkIndex("tcp"), Pose{}};
  Eigen::VectorXd sol;
  const Pose far{Vec3(1.5, 0, 0.4), Quat::Identity()};  // beyond the 0.855 m wrist reach
  EXPECT_FALSE(SolveIk(r, tool, far, Eigen::VectorXd::Zero(6), &sol));
}

TEST(Rpy, RoundTrip) {
  const Vec3 rpy(0.3, -0.7, 2.1);
  EXPECT_LT((RpyFromQuat(QuatFromRpy(rpy.x(), rpy.y(), rpy.z())) - rpy).norm(), 1e-12);
}

}  // namespace
}  // namespace cablepath
