// kappa_phi from a twist test (calibrate/twist.h): a line of known slope comes back exactly (to
// rounding), and N is the chain's L / l_ss (the Appendix: 2.57e-2 N m/rad over 300 mm at 5 mm).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "calibrate/twist.h"

namespace cablepath {
namespace {

TwistTable Line(double slope, double offset) {
  TwistTable t;
  t.file = "twist.csv";
  int line = 2;
  for (double deg = -90; deg <= 180; deg += 30)
    t.rows.push_back({deg * M_PI / 180.0, slope * deg * M_PI / 180.0 + offset, line++});
  return t;
}

TEST(Twist, LineOfKnownSlopeGivesKappaPhiExactly) {
  const TwistResult r = IdentifyTwistStiffness(Line(2.57e-2, 0.0), 0.3, 0.005);
  EXPECT_EQ(r.joints, 60);
  EXPECT_NEAR(r.whole_cable, 2.57e-2, 1e-15);
  EXPECT_NEAR(r.joint, 1.542, 1e-13);  // 2.57e-2 x 60: the paper's "1.5 N m/rad", to two digits
  EXPECT_NEAR(r.offset, 0.0, 1e-16);
  EXPECT_LT(r.rms, 1e-16);
}

TEST(Twist, GaugeOffsetGoesToTheInterceptNotTheSlope) {
  const TwistResult r = IdentifyTwistStiffness(Line(4e-2, 3e-3), 0.2, 0.004);
  EXPECT_EQ(r.joints, 50);
  EXPECT_NEAR(r.whole_cable, 4e-2, 1e-15);
  EXPECT_NEAR(r.offset, 3e-3, 1e-16);
  EXPECT_NEAR(r.joint, 2.0, 1e-13);
}

TEST(Twist, JointCountIsLengthOverPitch) {
  EXPECT_EQ(TwistJointCount(0.3, 0.005), 60);
  EXPECT_EQ(TwistJointCount(0.1, 0.0025), 40);
  EXPECT_THROW(TwistJointCount(0.302, 0.005), std::invalid_argument);
  EXPECT_THROW(TwistJointCount(0.005, 0.005), std::invalid_argument);
  // 10^12 mm once overflowed N (-1863462912 joints, a negative kappa_phi): bounded as a segment.
  EXPECT_EQ(TwistJointCount(50.0, 0.005), 10000);
  EXPECT_THROW(TwistJointCount(1e9, 0.005), std::invalid_argument);
  EXPECT_THROW(TwistJointCount(50.005, 0.005), std::invalid_argument);
}

TEST(Twist, FallingMomentIsAnErrorNamingTheFile) {
  try {
    IdentifyTwistStiffness(Line(-1e-2, 0.0), 0.3, 0.005);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("file 'twist.csv': the moment does not grow"), std::string::npos) << e.what();
  }
}

std::string TwistError(const std::string& text) {
  const std::string path = std::filesystem::temp_directory_path() / ("twist-" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << text;
  std::string e;
  try {
    ReadTwistCsv(path);
  } catch (const std::exception& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(e.find(path), std::string::npos) << "file not named: " << e;
  return e;
}

TEST(TwistCsv, BadTablesNamed) {
  EXPECT_NE(TwistError("angle_deg,moment_nm\n0,0\n90,x1\n").find("line 3, column moment_nm: not a finite number: 'x1'"),
            std::string::npos);
  EXPECT_NE(TwistError("angle_deg,moment_nm\n90,0.04\n").find("1 rows, at least 2"), std::string::npos);
  EXPECT_NE(TwistError("angle_deg,moment_nm\n90,0.04\n90,0.041\n").find("every row has the same angle_deg"),
            std::string::npos);
  EXPECT_NE(TwistError("angle_rad,moment_nm\n1,0.04\n2,0.08\n").find("no column 'angle_deg'"), std::string::npos);
}

TEST(TwistCsv, DegreesAreReadAsRadians) {
  const std::string path = std::filesystem::temp_directory_path() / ("twist-ok-" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << "angle_deg,moment_nm\n-180,-0.08\n180,0.08\n";
  const TwistTable t = ReadTwistCsv(path);
  std::filesystem::remove(path);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t.rows[1].angle, M_PI);
  EXPECT_NEAR(IdentifyTwistStiffness(t, 0.3, 0.005).whole_cable, 0.08 / M_PI, 1e-15);
}

}  // namespace
}  // namespace cablepath
