// Bad input to the chain model and step options: an error naming the parameter and the value.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "engine/chain.h"
#include "engine/solver.h"

namespace cablepath {
namespace {

std::vector<BodySpec> TwoBodies() {
  BodySpec k;
  k.kinematic = true;
  BodySpec b;
  b.mass = 0.01;
  b.inertia = Vec3(1e-6, 1e-6, 1e-6);
  return {k, b};
}

JointSpec OneJoint() {
  JointSpec j;
  j.stiffness = Vec6::Constant(1.0);
  j.damping = Vec6::Zero();
  return j;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ChainModel, RejectsNonPositiveMassNamingBodyAndValue) {
  auto bodies = TwoBodies();
  bodies[1].mass = -2.0;
  const std::string e = ErrorOf([&] { ChainModel(bodies, {OneJoint()}, Vec3::Zero()); });
  EXPECT_NE(e.find("body[1].mass"), std::string::npos) << e;
  EXPECT_NE(e.find("-2"), std::string::npos) << e;
}

TEST(ChainModel, RejectsNaNInertiaAndStiffness) {
  auto bodies = TwoBodies();
  bodies[1].inertia.y() = std::numeric_limits<double>::quiet_NaN();
  std::string e = ErrorOf([&] { ChainModel(bodies, {OneJoint()}, Vec3::Zero()); });
  EXPECT_NE(e.find("body[1].inertia[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("nan"), std::string::npos) << e;
  JointSpec j = OneJoint();
  j.stiffness[4] = 0.0;
  e = ErrorOf([&] { ChainModel(TwoBodies(), {j}, Vec3::Zero()); });
  EXPECT_NE(e.find("joint[0].stiffness[4]"), std::string::npos) << e;
}

TEST(ChainModel, RejectsWrongJointCount) {
  const std::string e = ErrorOf([&] { ChainModel(TwoBodies(), {}, Vec3::Zero()); });
  EXPECT_NE(e.find("number of joints"), std::string::npos) << e;
}

TEST(StepOptions, RejectsBadStepNamingField) {
  StepOptions o;
  o.dt = 0.0;
  std::string e = ErrorOf([&] { o.Validate(); });
  EXPECT_NE(e.find("dt [s] = 0"), std::string::npos) << e;
  o.dt = std::numeric_limits<double>::quiet_NaN();
  e = ErrorOf([&] { o.Validate(); });
  EXPECT_NE(e.find("dt [s] = nan"), std::string::npos) << e;
  o = StepOptions{};
  o.iterations = 0;
  e = ErrorOf([&] { o.Validate(); });
  EXPECT_NE(e.find("iterations (1 to 1000) = 0"), std::string::npos) << e;
  o.iterations = 1;
  o.substeps = 1001;
  e = ErrorOf([&] { o.Validate(); });
  EXPECT_NE(e.find("substeps (1 to 1000) = 1001"), std::string::npos) << e;
}

}  // namespace
}  // namespace cablepath
