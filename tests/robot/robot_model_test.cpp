// The Viper 850 model's forward kinematics against the check values of the arm's facts sheet and
// against the standard DH chain computed independently here.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "robot/urdf_loader.h"

namespace cablepath {
namespace {

const std::string kViper = std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf";
constexpr double kDeg = M_PI / 180;

Eigen::VectorXd Deg(std::initializer_list<double> v) {
  Eigen::VectorXd q(v.size());
  int i = 0;
  for (double x : v) q[i++] = x * kDeg;
  return q;
}

// Standard DH (a, d, alpha, theta offset) of the Viper 850: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Matrix4d DhFlange(const Eigen::VectorXd& q) {
  const double a[6] = {0.075, 0.365, 0.090, 0, 0, 0};
  const double d[6] = {0.335, 0, 0, 0.405, 0, 0};
  const double alpha[6] = {-M_PI / 2, 0, -M_PI / 2, M_PI / 2, -M_PI / 2, 0};
  const double offset[6] = {0, 0, -M_PI, 0, 0, -M_PI};
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 6; ++i) {
    const double th = q[i] + offset[i];
    Eigen::Matrix4d A;
    A << std::cos(th), -std::sin(th) * std::cos(alpha[i]), std::sin(th) * std::sin(alpha[i]), a[i] * std::cos(th),
        std::sin(th), std::cos(th) * std::cos(alpha[i]), -std::cos(th) * std::sin(alpha[i]), a[i] * std::sin(th), 0,
        std::sin(alpha[i]), std::cos(alpha[i]), d[i], 0, 0, 0, 1;
    t = t * A;
  }
  Eigen::Matrix4d flange = Eigen::Matrix4d::Identity();
  flange(2, 3) = 0.080;  // d6
  return t * flange;
}

TEST(ViperFk, CheckValuesAtZeroPose) {
  const RobotModel r = LoadUrdf(kViper);
  ASSERT_EQ(r.num_dofs(), 6);
  const auto X = r.ForwardKinematics(Eigen::VectorXd::Zero(6));
  EXPECT_LT((X[r.LinkIndex("link5")].p - Vec3(0.350, 0, 0.740)).norm(), 1e-12);  // wrist centre
  EXPECT_NEAR(X[r.LinkIndex("link6")].p.z(), 0.820, 1e-12);                      // flange
  // The upper arm lies along +x and the forearm points up.
  EXPECT_GT(X[r.LinkIndex("link3")].p.x() - X[r.LinkIndex("link2")].p.x(), 0.36);
  EXPECT_NEAR(X[r.LinkIndex("link5")].p.z() - X[r.LinkIndex("link3")].p.z(), 0.405, 1e-12);
}

TEST(ViperFk, CheckValueWristCentreAtReadyPose) {
  const RobotModel r = LoadUrdf(kViper);
  const auto X = r.ForwardKinematics(Deg({0, -90, 180, 0, 0, 0}));
  EXPECT_LT((X[r.LinkIndex("link5")].p - Vec3(0.480, 0, 0.790)).norm(), 1e-12);
}

TEST(ViperFk, MatchesStandardDhPoseAndOrientationToRoundOff) {
  const RobotModel r = LoadUrdf(kViper);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int flange = r.LinkIndex("link6");
  Eigen::Matrix3d offset;  // constant rotation between the DH flange frame and the URDF's
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q(6);
    for (int i = 0; i < 6; ++i) q[i] = 2.5 * u(rng);
    const Eigen::Matrix4d dh = DhFlange(q);
    const Pose X = r.ForwardKinematics(q)[flange];
    EXPECT_LT((X.p - dh.block<3, 1>(0, 3)).norm(), 1e-12) << trial;
    const Eigen::Matrix3d rel = X.q.toRotationMatrix().transpose() * dh.block<3, 3>(0, 0);
    if (trial == 0) offset = rel;
    EXPECT_LT((rel - offset).norm(), 1e-12) << trial;
  }
  // The offset is a signed axis permutation (the DH frames differ from the URDF's by axes only).
  EXPECT_LT((offset.cwiseAbs() * Eigen::Vector3d::Ones() - Eigen::Vector3d::Ones()).norm(), 1e-12);
}

TEST(ViperLimits, OutsideLimitNamesJointAndValue) {
  const RobotModel r = LoadUrdf(kViper);
  try {
    r.CheckLimits(Deg({0, 50, 0, 0, 0, 0}), "test");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'J2' = 50 deg"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(r.CheckLimits(Deg({170, -190, 256, -190, 120, 360}), "test"));
}

}  // namespace
}  // namespace cablepath

namespace cablepath {
namespace {

// The paper's cell (Sec. 3.1, 3.3): at the initial pose the device attachment points on L3 and
// L4 are 100 mm apart (C3 from 100 mm); the end effector's receptacle is 241 mm from P4, not the
// paper's 200 mm (data/robots/viper850/README.md says why); each guide frame's x-axis runs along
// the cable toward the next guide, its z-axis is the outward normal (so that z candidates stand
// the guide off the surface).
TEST(ViperCell, AttachmentPointDistancesAtTheInitialPose) {
  const RobotModel r = LoadUrdf(kViper);
  const std::vector<Pose> X = r.ForwardKinematics(Deg({0, -90, 180, 0, 115, 180}));
  const Pose& p3 = X[r.LinkIndex("p3")];
  const Pose& p4 = X[r.LinkIndex("p4")];
  const Pose& g6 = X[r.LinkIndex("g6")];
  EXPECT_NEAR((p4.p - p3.p).norm(), 0.100, 0.005);
  EXPECT_NEAR((g6.p - p4.p).norm(), 0.241, 0.002);
  // Rigidly on L3, L4 and the end effector.
  auto parent = [&](const char* link) { return r.joints[r.links[r.LinkIndex(link)].parent_joint].parent_link; };
  EXPECT_EQ(parent("p3"), r.LinkIndex("link3"));
  EXPECT_EQ(parent("p4"), r.LinkIndex("link4"));
  EXPECT_EQ(parent("g6"), r.LinkIndex("gripper"));
  // x along the cable: from P3 toward P4 along the forearm, up (outward) z.
  const Vec3 chord = (p4.p - p3.p).normalized();
  EXPECT_GT((p3.q * Vec3::UnitX()).dot(chord), 0.99);
  EXPECT_GT((p4.q * Vec3::UnitX()).dot(chord), 0.99);
  EXPECT_GT((p3.q * Vec3::UnitZ()).z(), 0.99);
  EXPECT_GT((p4.q * Vec3::UnitZ()).z(), 0.99);
}

}  // namespace
}  // namespace cablepath
