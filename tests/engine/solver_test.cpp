// The solver against closed forms: a damped rotational oscillator (frequency and decay), plus
// determinism and divergence reporting.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "engine/chain.h"
#include "engine/solver.h"

namespace cablepath {
namespace {

// One rod of mass m and length l pinned at its end to a fixed body by a 6-DoF joint: the bending
// spring kappa and damper zeta about y give I_p theta'' + zeta theta' + kappa theta = 0 with
// I_p = m l^2 / 3 (the stiff translational springs keep the pivot fixed).
struct Oscillator {
  double m = 0.01, l = 0.05, kappa = 1.0, zeta = 0.0;
  ChainModel Model() const {
    BodySpec fixed;
    fixed.kinematic = true;
    BodySpec rod;
    rod.mass = m;
    rod.inertia = Vec3(1e-7, m * l * l / 12, m * l * l / 12);
    JointSpec j;
    j.anchor_b = Vec3(-0.5 * l, 0, 0);
    j.stiffness << 1e9, 1e9, 1e9, kappa, kappa, kappa;
    j.damping << 0, 0, 0, zeta, zeta, zeta;
    return ChainModel({fixed, rod}, {j}, Vec3::Zero());
  }
  ChainState Initial(double theta0) const {
    const Quat q(Eigen::AngleAxisd(theta0, Vec3::UnitY()));
    return ChainState::AtRest({Pose{}, Pose{q * Vec3(0.5 * l, 0, 0), q}});
  }
};

double PitchAngle(const ChainState& s) {
  const Vec3 x = s.q[1] * Vec3::UnitX();
  return std::atan2(-x.z(), x.x());
}

// Simulates and returns the times of upward zero crossings and the successive peak values.
void Record(const Oscillator& osc, double dt, double t_end, std::vector<double>* crossings,
            std::vector<double>* peaks) {
  const ChainModel model = osc.Model();
  ChainState s = osc.Initial(0.01);
  ChainWorkspace ws(model);
  StepOptions opt;
  opt.dt = dt;
  opt.iterations = 2;
  double prev = PitchAngle(s), prev2 = prev;
  while (s.time < t_end) {
    Step(model, s, opt, ws);
    ASSERT_TRUE(s.status.ok()) << s.status.message;
    const double th = PitchAngle(s);
    if (prev < 0.0 && th >= 0.0) crossings->push_back(s.time - dt * th / (th - prev));
    if (prev > prev2 && prev >= th && prev > 0) peaks->push_back(prev);
    prev2 = prev;
    prev = th;
  }
}

TEST(Dynamics, UndampedFrequencyMatchesClosedFormWithin1Percent) {
  Oscillator osc;
  const double inertia = osc.m * osc.l * osc.l / 3.0;
  const double omega = std::sqrt(osc.kappa / inertia);  // closed form, rad/s
  std::vector<double> cross, peaks;
  Record(osc, 2e-6, 6 * 2 * M_PI / omega, &cross, &peaks);
  ASSERT_GE(cross.size(), 4u);
  const double period = (cross.back() - cross.front()) / (cross.size() - 1);
  EXPECT_NEAR(2 * M_PI / period, omega, 0.01 * omega);
}

TEST(Dynamics, DampedFrequencyAndDecayMatchClosedFormWithin1Percent) {
  Oscillator osc;
  const double inertia = osc.m * osc.l * osc.l / 3.0;
  const double omega0 = std::sqrt(osc.kappa / inertia);
  const double beta = 0.05 * omega0;  // decay rate 1/s, light damping
  osc.zeta = 2 * inertia * beta;
  const double omega_d = std::sqrt(omega0 * omega0 - beta * beta);
  std::vector<double> cross, peaks;
  Record(osc, 1e-6, 5 * 2 * M_PI / omega_d, &cross, &peaks);
  ASSERT_GE(cross.size(), 4u);
  ASSERT_GE(peaks.size(), 4u);
  const double period = (cross.back() - cross.front()) / (cross.size() - 1);
  EXPECT_NEAR(2 * M_PI / period, omega_d, 0.01 * omega_d);
  // Logarithmic decrement over successive peaks: ln(a_k / a_{k+n}) = beta n T_d.
  const int n = static_cast<int>(peaks.size()) - 2;
  const double measured_beta = std::log(peaks[1] / peaks[1 + n]) / (n * period);
  EXPECT_NEAR(measured_beta, beta, 0.01 * beta);
}

ChainModel Rope(int n, const Vec3& tip_force) {
  std::vector<BodySpec> bodies(n + 1);
  bodies[0].kinematic = true;
  for (int i = 1; i <= n; ++i) {
    bodies[i].mass = 4e-4;
    bodies[i].inertia = Vec3(3e-9, 1e-8, 1e-8);
  }
  bodies[n].force = tip_force;
  std::vector<JointSpec> joints(n);
  for (auto& j : joints) {
    j.anchor_a = Vec3(0.0025, 0, 0);
    j.anchor_b = Vec3(-0.0025, 0, 0);
    j.stiffness << 1e7, 1e7, 1e7, 1.5, 7.1e-2, 7.1e-2;
    j.damping << 5e2, 5e2, 5e2, 5e-2, 5e-2, 5e-2;
  }
  joints[0].anchor_a = Vec3::Zero();
  return ChainModel(bodies, joints, Vec3(0, 0, -9.8));
}

ChainState Straight(int n) {
  std::vector<Pose> poses(n + 1);
  for (int i = 1; i <= n; ++i) poses[i].p = Vec3(0.005 * (i - 0.5), 0, 0);
  return ChainState::AtRest(poses);
}

TEST(Determinism, SameRunTwiceIsBitIdentical) {
  const ChainModel model = Rope(30, Vec3::Zero());
  StepOptions opt;
  ChainState a = Straight(30), b = Straight(30);
  ChainWorkspace wa(model), wb(model);
  for (int k = 0; k < 500; ++k) {
    Step(model, a, opt, wa);
    Step(model, b, opt, wb);
  }
  ASSERT_TRUE(a.status.ok());
  for (int i = 0; i <= 30; ++i) {
    EXPECT_EQ(0, std::memcmp(a.p[i].data(), b.p[i].data(), sizeof(double) * 3)) << i;
    EXPECT_EQ(0, std::memcmp(a.q[i].coeffs().data(), b.q[i].coeffs().data(), sizeof(double) * 4));
    EXPECT_EQ(0, std::memcmp(a.v[i].data(), b.v[i].data(), sizeof(double) * 3));
  }
}

TEST(Divergence, RunawayBodyStopsWithStatusNamingStepAndBody) {
  // A huge tip force drives the last body past max_speed within a few steps.
  const ChainModel model = Rope(10, Vec3(0, 0, 1e5));
  ChainState s = Straight(10);
  ChainWorkspace ws(model);
  StepOptions opt;
  int steps = 0;
  while (s.status.ok() && steps < 100) {
    Step(model, s, opt, ws);
    ++steps;
  }
  ASSERT_EQ(s.status.code, SimCode::kDiverged);
  EXPECT_GE(s.status.body, 1);
  EXPECT_EQ(s.status.step, steps - 1);
  EXPECT_NE(s.status.message.find("step " + std::to_string(s.status.step)), std::string::npos);
  // A stopped simulation stays stopped.
  const Vec3 p = s.p[5];
  Step(model, s, opt, ws);
  EXPECT_EQ(p, s.p[5]);
}

TEST(Divergence, NonFiniteStateReported) {
  const ChainModel model = Rope(5, Vec3::Zero());
  ChainState s = Straight(5);
  s.v[3].x() = std::numeric_limits<double>::quiet_NaN();
  ChainWorkspace ws(model);
  Step(model, s, StepOptions{}, ws);
  EXPECT_EQ(s.status.code, SimCode::kNonFinite);
  EXPECT_GE(s.status.body, 1);
}

}  // namespace
}  // namespace cablepath
