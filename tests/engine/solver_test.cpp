// The solver against closed forms and independent references: a damped rotational oscillator
// (frequency and decay), the direct joint solve against a dense solve of the same system, Coulomb
// friction on an incline; determinism (with and without contacts) and divergence reporting.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <random>

#include "engine/chain.h"
#include "engine/solver.h"
#include "engine/scratch.h"
#include "engine/stages.h"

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

// Every free body within `margin` of the plane {x : n . x = 0} gets a contact there (at its
// centre: no lever arm), as a speculative contact source does.
class PlaneContacts final : public ContactSource {
 public:
  PlaneContacts(const Vec3& normal, double friction, double margin)
      : n_(normal.normalized()), friction_(friction), margin_(margin) {}
  void Detect(const ChainModel& model, const ChainState& state, std::vector<ContactPlane>& out) override {
    for (int i = 0; i < model.num_bodies(); ++i) {
      if (model.kinematic(i) || n_.dot(state.p[i]) > margin_) continue;
      ContactPlane c;
      c.body = i;
      c.point = state.p[i] - n_.dot(state.p[i]) * n_;
      c.normal = n_;
      c.friction = friction_;
      out.push_back(c);
    }
  }

 private:
  Vec3 n_;
  double friction_, margin_;
};

TEST(Determinism, SameRunWithContactsAndFrictionTwiceIsBitIdentical) {
  // The rope falls onto a plane 20 mm below its clamp and slides on it with friction: contact
  // planes, friction clamping and the extra joint solves all run.
  const ChainModel model = Rope(30, Vec3::Zero());
  StepOptions opt;
  ChainState a = Straight(30), b = Straight(30);
  ChainWorkspace wa(model), wb(model);
  const Vec3 n = Vec3(0.2, 0, 1).normalized();
  std::vector<std::vector<double>> last;  // the last step's impulses of each run
  auto run = [&](ChainState& s, ChainWorkspace& ws) {
    PlaneContacts plane(n, 0.3, 0.002);
    for (auto& p : s.p) p -= 0.02 * n;  // the plane through the origin, the rope 20 mm above it
    for (auto& t : s.kinematic_target) t.p -= 0.02 * n;
    double impulse = 0;
    StepResult out;
    for (int k = 0; k < 500; ++k) {
      Step(model, s, opt, ws, out, &plane);
      for (double i : out.impulse) impulse += i;
    }
    last.push_back(out.impulse);
    return impulse;
  };
  const double ia = run(a, wa), ib = run(b, wb);
  ASSERT_TRUE(a.status.ok()) << a.status.message;
  EXPECT_GT(ia, 0.0);  // it did touch
  EXPECT_EQ(0, std::memcmp(&ia, &ib, sizeof ia));
  for (int i = 0; i <= 30; ++i) {
    EXPECT_EQ(0, std::memcmp(a.p[i].data(), b.p[i].data(), sizeof(double) * 3)) << i;
    EXPECT_EQ(0, std::memcmp(a.q[i].coeffs().data(), b.q[i].coeffs().data(), sizeof(double) * 4));
    EXPECT_EQ(0, std::memcmp(a.v[i].data(), b.v[i].data(), sizeof(double) * 3));
    EXPECT_EQ(0, std::memcmp(&last[0][i], &last[1][i], sizeof(double)));
  }
}

TEST(Contact, PlanesNoBodyReachesLeaveTheStepAFreeOne) {
  // Every free body gets a contact plane at every step (a margin of 10 m), but the plane lies
  // 1 m below the swinging rope, which never reaches it: the run must be bit-identical to the
  // same run without contacts (no contact iterations, no last joint solve: nothing pushed).
  const ChainModel model = Rope(30, Vec3::Zero());
  StepOptions opt;
  ChainState free_run = Straight(30), with_planes = Straight(30);
  ChainWorkspace wf(model), wp(model);
  PlaneContacts plane(Vec3::UnitZ(), 0.3, 10.0);
  for (auto& p : with_planes.p) p.z() += 1.0;  // the plane z = 0, the rope 1 m above it
  for (auto& t : with_planes.kinematic_target) t.p.z() += 1.0;
  for (auto& p : free_run.p) p.z() += 1.0;
  for (auto& t : free_run.kinematic_target) t.p.z() += 1.0;
  StepResult out;
  size_t planes_seen = 0;
  for (int k = 0; k < 500; ++k) {
    Step(model, free_run, opt, wf);
    Step(model, with_planes, opt, wp, out, &plane);
    planes_seen += out.contacts.size();
  }
  ASSERT_TRUE(with_planes.status.ok()) << with_planes.status.message;
  EXPECT_EQ(planes_seen, 500u * 30u);
  for (double i : out.impulse) EXPECT_EQ(i, 0.0);
  for (int i = 0; i <= 30; ++i) {
    EXPECT_EQ(0, std::memcmp(free_run.p[i].data(), with_planes.p[i].data(), sizeof(double) * 3)) << i;
    EXPECT_EQ(0, std::memcmp(free_run.q[i].coeffs().data(), with_planes.q[i].coeffs().data(), sizeof(double) * 4));
    EXPECT_EQ(0, std::memcmp(free_run.v[i].data(), with_planes.v[i].data(), sizeof(double) * 3));
  }
}

// --- Coulomb friction against the closed form ----------------------------------------------
// A sled (two bodies side by side, joined across the slope) released at rest on an incline of
// angle theta with friction mu: it sticks while tan(theta) < mu; above, it slides down with
// a = g (sin(theta) - mu cos(theta)) (e.g. Halliday, Resnick, Walker, "Fundamentals of Physics",
// Ch. 6). Returns the speed along the slope after `seconds` and the largest distance slid.
struct Slide {
  double speed = 0, distance = 0;
};

Slide SlideOnIncline(double theta, double mu, double seconds, const StepOptions& opt) {
  const double g = 9.8;
  std::vector<BodySpec> bodies(2);
  for (auto& b : bodies) {
    b.mass = 0.01;
    b.inertia = Vec3(2e-7, 2e-7, 2e-7);
  }
  JointSpec j;
  j.anchor_a = Vec3(0, 0.01, 0);
  j.anchor_b = Vec3(0, -0.01, 0);
  j.stiffness << 1e7, 1e7, 1e7, 1.0, 1.0, 1.0;
  j.damping << 5e2, 5e2, 5e2, 5e-2, 5e-2, 5e-2;
  const ChainModel model(bodies, {j}, Vec3(0, 0, -g));
  // The incline rises along +x: normal (-sin, 0, cos), downhill tangent (-cos, 0, -sin).
  const Vec3 n(-std::sin(theta), 0, std::cos(theta));
  const Vec3 down(-std::cos(theta), 0, -std::sin(theta));
  ChainState s = ChainState::AtRest(
      {Pose{Vec3(0, -0.01, 0), Quat::Identity()}, Pose{Vec3(0, 0.01, 0), Quat::Identity()}});
  ChainWorkspace ws(model);
  PlaneContacts plane(n, mu, 0.002);
  const int steps = static_cast<int>(std::lround(seconds / opt.dt));
  Slide out;
  for (int k = 0; k < steps; ++k) {
    Step(model, s, opt, ws, &plane);
    EXPECT_TRUE(s.status.ok()) << s.status.message;
    out.distance = std::max(out.distance, std::abs(0.5 * (s.p[0] + s.p[1]).dot(down)));
  }
  out.speed = 0.5 * (s.v[0] + s.v[1]).dot(down);
  return out;
}

TEST(Friction, InclineSticksBelowTanThetaAndSlidesAboveAtClosedFormAcceleration) {
  const double g = 9.8, seconds = 0.5;
  for (const double theta_deg : {10.0, 30.0, 50.0}) {
    const double theta = theta_deg * M_PI / 180;
    for (const double ratio : {0.0, 0.5, 0.9, 1.1, 2.0}) {  // mu / tan(theta)
      const double mu = ratio * std::tan(theta);
      for (const int contact_iterations : {1, 4}) {
        StepOptions opt;
        opt.iterations = 1;
        opt.contact_iterations = contact_iterations;
        const Slide r = SlideOnIncline(theta, mu, seconds, opt);
        SCOPED_TRACE("theta " + std::to_string(theta_deg) + " deg, mu/tan(theta) " + std::to_string(ratio) +
                     ", contact_iterations " + std::to_string(contact_iterations));
        if (ratio > 1.0) {
          // Sticks: not a micrometre in half a second.
          EXPECT_LT(r.distance, 1e-6);
          EXPECT_LT(std::abs(r.speed), 1e-6);
        } else {
          const double a = g * (std::sin(theta) - mu * std::cos(theta));  // closed form
          EXPECT_NEAR(r.speed / seconds, a, 0.01 * a);
        }
      }
    }
  }
}

// --- The direct joint solve against a dense reference -----------------------------------------
// SolveJoints solves, for every joint row at once, XPBD's linearised system (Macklin et al. 2016,
// Eq. 26, each row divided by its 1 + gamma to keep it symmetric; docs/MODEL.md "The step"):
//   (J W J^T + diag(alpha~ / (1 + gamma))) dlambda = (-C - alpha~ lambda - gamma J dx) / (1 + gamma),
// alpha~ = 1 / (kappa h^2), gamma = zeta / (kappa h), with C = (R_a^T (x_b - x_a), 2 vec(q_rest^* q_a^*
// q_b)) (Eq. 1's relative configuration) and J its exact Jacobian in world-frame (dp, dtheta)
// columns. For joints with equal translational springs the solver takes the translation rows in the
// world frame: rows R_a C_pos, R_a J_pos (an orthogonal change of rows). Here the whole system is
// assembled as one dense matrix and solved by Eigen's LDLT.
// Eq. 1's C of joint j in body a's frame (translation) and the rest frame (rotation).
Vec6 RelativeConfiguration(const ChainModel& m, const std::vector<Vec3>& p, const std::vector<Quat>& q, int j) {
  const int a = j, b = j + 1;
  const Vec3 d = (p[b] + q[b] * m.anchor_b(j)) - (p[a] + q[a] * m.anchor_a(j));
  Quat rel = m.rest_rotation_conj(j) * q[a].conjugate() * q[b];
  if (rel.w() < 0) rel.coeffs() = -rel.coeffs();
  Vec6 c;
  c.head<3>() = q[a].conjugate() * d;
  c.tail<3>() = 2.0 * rel.vec();
  return c;
}

// Its Jacobian: 6 rows, columns (dp_a, dtheta_a, dp_b, dtheta_b), world frame, left perturbations
// q <- exp(dtheta) q. Derived by hand:
//   d C_pos = R_a^T (dp_b - dp_a) + R_a^T [x_b - p_a]x dtheta_a - R_a^T [R_b anchor_b]x dtheta_b,
//   d C_rot = G (dtheta_b - dtheta_a),  G = (w I - [v]x) R(q_rest^*) R_a^T,  (w, v) = q_rest^* q_a^* q_b.
Eigen::Matrix<double, 6, 12> RelativeJacobian(const ChainModel& m, const ChainState& s, int j) {
  const int a = j, b = j + 1;
  const Mat3 rat = s.q[a].toRotationMatrix().transpose();
  const Vec3 arm_b = s.q[b] * m.anchor_b(j);
  const Vec3 xb = s.p[b] + arm_b;
  Quat rel = m.rest_rotation_conj(j) * s.q[a].conjugate() * s.q[b];
  if (rel.w() < 0) rel.coeffs() = -rel.coeffs();
  const Mat3 g = (rel.w() * Mat3::Identity() - Skew(rel.vec())) * m.rest_rotation_conj(j).toRotationMatrix() * rat;
  Eigen::Matrix<double, 6, 12> jac = Eigen::Matrix<double, 6, 12>::Zero();
  jac.block<3, 3>(0, 0) = -rat;
  jac.block<3, 3>(0, 3) = rat * Skew(xb - s.p[a]);
  jac.block<3, 3>(0, 6) = rat;
  jac.block<3, 3>(0, 9) = -rat * Skew(arm_b);
  jac.block<3, 3>(3, 3) = -g;
  jac.block<3, 3>(3, 9) = g;
  return jac;
}

// The solver's rows of joint j: for equal x, y, z springs the translation rows are taken in the
// world frame, C_w = R_a C_pos = x_b - x_a, whose Jacobian is R_a times the one above plus the
// turn of frame a itself, d(R_a) C_pos = dtheta_a x C_w: the theta_a columns become [R_a anchor_a]x.
Eigen::Matrix<double, 6, 12> SolverJacobian(const ChainModel& m, const ChainState& s, int j) {
  Eigen::Matrix<double, 6, 12> jac = RelativeJacobian(m, s, j);
  if (!m.isotropic_translation(j)) return jac;
  const Mat3 ra = s.q[j].toRotationMatrix();
  const Vec3 c_w = ra * Vec3(RelativeConfiguration(m, s.p, s.q, j).head<3>());
  for (int col = 0; col < 12; col += 3) jac.block<3, 3>(0, col) = ra * jac.block<3, 3>(0, col);
  jac.block<3, 3>(0, 3) -= Skew(c_w);
  return jac;
}

// q <- exp(theta) q (exact), the perturbation the Jacobian's columns stand for.
Quat Rotated(const Quat& q, const Vec3& theta) {
  const double angle = theta.norm();
  if (angle == 0) return q;
  return (Quat(Eigen::AngleAxisd(angle, theta / angle)) * q).normalized();
}

struct DenseCase {
  ChainModel model;
  ChainState state;
  std::vector<Vec3> p_prev;
  std::vector<Quat> q_prev;
  std::vector<Vec6> lambda;
  double h;
};

// A chain K F F K F F K (K kinematic, F free) with random masses, inertias, anchors, stiffnesses
// (isotropic translation on some joints), damping and rest rotations; random poses about the
// rest configuration, random poses at the substep's start, random accumulated multipliers.
DenseCase RandomCase(unsigned seed) {
  std::mt19937 rng(seed);
  auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto rvec = [&](double r) { return Vec3(u(-r, r), u(-r, r), u(-r, r)); };
  const std::vector<bool> kin{true, false, false, true, false, false, true};
  const int nb = static_cast<int>(kin.size());
  std::vector<BodySpec> bodies(nb);
  for (int i = 0; i < nb; ++i) {
    bodies[i].kinematic = kin[i];
    bodies[i].mass = u(1e-4, 1e-2);
    bodies[i].inertia = Vec3(u(1e-9, 1e-6), u(1e-9, 1e-6), u(1e-9, 1e-6));
  }
  std::vector<JointSpec> joints(nb - 1);
  for (int j = 0; j < nb - 1; ++j) {
    JointSpec& js = joints[j];
    js.anchor_a = Vec3(u(0.001, 0.005), 0, 0) + rvec(0.001);
    js.anchor_b = Vec3(-u(0.001, 0.005), 0, 0) + rvec(0.001);
    const bool iso = j % 2 == 0;
    const double kt = std::pow(10.0, u(3, 7)), zt = std::pow(10.0, u(0, 3));
    for (int k = 0; k < 3; ++k) {
      js.stiffness[k] = iso ? kt : std::pow(10.0, u(3, 7));
      js.damping[k] = iso ? zt : std::pow(10.0, u(0, 3));
      js.stiffness[3 + k] = std::pow(10.0, u(-2, 1));
      js.damping[3 + k] = std::pow(10.0, u(-3, -1));
    }
    if (j % 3 != 1) js.rest_rotation = Rotated(Quat::Identity(), rvec(0.3));
  }
  const ChainModel model(bodies, joints, Vec3(0, 0, -9.8));
  // Rest configuration along the chain, then perturbed.
  std::vector<Pose> rest(nb);
  rest[0].q = Rotated(Quat::Identity(), rvec(1.0));
  for (int j = 0; j < nb - 1; ++j) {
    rest[j + 1].q = (rest[j].q * joints[j].rest_rotation).normalized();
    rest[j + 1].p = rest[j].p + rest[j].q * joints[j].anchor_a - rest[j + 1].q * joints[j].anchor_b;
  }
  std::vector<Pose> now(nb);
  DenseCase c{model, ChainState{}, std::vector<Vec3>(nb), std::vector<Quat>(nb), std::vector<Vec6>(nb - 1), 0};
  for (int i = 0; i < nb; ++i) {
    now[i] = Pose{rest[i].p + rvec(1e-3), Rotated(rest[i].q, rvec(0.1))};
    c.p_prev[i] = now[i].p + rvec(2e-4);
    c.q_prev[i] = Rotated(now[i].q, rvec(0.02));
  }
  c.state = ChainState::AtRest(now);
  for (auto& l : c.lambda)
    for (int k = 0; k < 6; ++k) l[k] = u(-1e-6, 1e-6);
  c.h = u(2e-4, 2e-3);
  return c;
}

// The dense reference's dlambda (stacked per joint), in the solver's rows.
Eigen::VectorXd DenseSolve(const DenseCase& c, bool damped, const std::vector<Mat6>* inv_mass,
                           const std::vector<Vec6>* external_move) {
  const ChainModel& m = c.model;
  const ChainState& s = c.state;
  const int nb = m.num_bodies(), nj = m.num_joints();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6 * nj, 6 * nb);
  Eigen::VectorXd C(6 * nj), dx(6 * nb), alpha_t(6 * nj), gamma(6 * nj), lambda(6 * nj);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(6 * nb, 6 * nb);
  for (int i = 0; i < nb; ++i) {
    if (!m.kinematic(i) && inv_mass) {
      W.block<6, 6>(6 * i, 6 * i) = (*inv_mass)[i];  // the static solve's full 6x6 W
    } else if (!m.kinematic(i)) {
      const Mat3 r = s.q[i].toRotationMatrix();
      W.block<3, 3>(6 * i, 6 * i) = Mat3::Identity() * m.inv_mass(i);
      W.block<3, 3>(6 * i + 3, 6 * i + 3) = r * m.inv_inertia(i).asDiagonal() * r.transpose();
      // The dynamic step's rotational inverse mass (I + h^2 K)^-1, K the tension of the body's
      // joints with equal translational springs in the poses at the substep's start: the force
      // f = -kappa (x_b - x_a) on b (-f on a) at the arm r from the centre, where f . r > 0, gives
      // (f . r) (I - r r^T / |r|^2).
      if (!external_move) {
        Mat3 k = Mat3::Zero();
        for (int j : {i - 1, i}) {
          if (j < 0 || j >= nj || !m.isotropic_translation(j)) continue;
          const Vec3 arm_a = c.q_prev[j] * m.anchor_a(j), arm_b = c.q_prev[j + 1] * m.anchor_b(j);
          const Vec3 f_b = -((c.p_prev[j + 1] + arm_b) - (c.p_prev[j] + arm_a)) / m.compliance(j)[0];
          const Vec3 arm = j == i ? arm_a : arm_b;
          const Vec3 f = j == i ? Vec3(-f_b) : f_b;
          const double t = f.dot(arm);
          if (t > 0) k += t * (Mat3::Identity() - arm * arm.transpose() / arm.squaredNorm());
        }
        const Mat3 inertia = r * m.inv_inertia(i).cwiseInverse().asDiagonal() * r.transpose();
        W.block<3, 3>(6 * i + 3, 6 * i + 3) = (inertia + c.h * c.h * k).inverse();
      }
    }
    if (external_move) {
      dx.segment<6>(6 * i) = (*external_move)[i];
    } else {
      Quat d = s.q[i] * c.q_prev[i].conjugate();  // 2 vec(q q_prev^*), short way
      if (d.w() < 0) d.coeffs() = -d.coeffs();
      dx.segment<3>(6 * i) = s.p[i] - c.p_prev[i];
      dx.segment<3>(6 * i + 3) = 2.0 * d.vec();
    }
  }
  for (int j = 0; j < nj; ++j) {
    Mat6 rows = Mat6::Identity();  // the solver's rows: world-frame translation where isotropic
    if (m.isotropic_translation(j)) rows.topLeftCorner<3, 3>() = s.q[j].toRotationMatrix();
    J.block<6, 12>(6 * j, 6 * j) = SolverJacobian(m, s, j);
    C.segment<6>(6 * j) = rows * RelativeConfiguration(m, s.p, s.q, j);
    const Vec6 alpha = m.compliance(j);
    alpha_t.segment<6>(6 * j) = alpha / (c.h * c.h);
    gamma.segment<6>(6 * j) = external_move ? Vec6::Ones()
                              : damped      ? Vec6(alpha.cwiseProduct(m.damping(j)) / c.h)
                                            : Vec6::Zero();
    lambda.segment<6>(6 * j) = c.lambda[j];
  }
  // The static solve (an external move) weighs its rows by one: no (1 + gamma) scaling.
  const Eigen::VectorXd scale = external_move ? Eigen::VectorXd::Ones(6 * nj)
                                              : Eigen::VectorXd((1.0 + gamma.array()).inverse());
  Eigen::MatrixXd A = J * W * J.transpose();
  A.diagonal() += alpha_t.cwiseProduct(scale);
  const Eigen::VectorXd rhs = (-C - alpha_t.cwiseProduct(lambda) - gamma.cwiseProduct(J * dx)).cwiseProduct(scale);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  EXPECT_EQ(ldlt.info(), Eigen::Success);
  return ldlt.solve(rhs);
}

Eigen::VectorXd SolverDlambda(const DenseCase& c, bool damped, const stages::StaticTerms* statics) {
  ChainState s = c.state;
  ChainWorkspace work(c.model);
  internal::Scratch& ws = internal::ScratchOf(work);
  ws.p_prev = c.p_prev;
  ws.q_prev = c.q_prev;
  ws.lambda = c.lambda;
  ws.substep_h = c.h;  // the dynamic solve forms the joints' tension from the poses at the substep's start
  stages::SolveJoints(c.model, s, ws, c.h, damped, statics);
  // The dynamic solve's multipliers are in its core's arrays (engine/joint_core.h), the static's in ws.
  Eigen::VectorXd out(6 * c.model.num_joints());
  for (int j = 0; j < c.model.num_joints(); ++j)
    for (int k = 0; k < 6; ++k) out[6 * j + k] = statics == nullptr ? ws.core.dlambda[j][k] : ws.dlambda[j][k];
  return out;
}

TEST(DirectSolve, TestJacobianIsTheDerivativeOfTheJointConfiguration) {
  // The reference's C agrees with the solver's EvaluateJoint, and its Jacobian with central
  // differences of C (step 1e-6 m / rad: truncation ~1e-12 relative, rounding ~1e-10).
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const DenseCase c = RandomCase(seed);
    const ChainModel& m = c.model;
    for (int j = 0; j < m.num_joints(); ++j) {
      Vec6 solver_c;
      EvaluateJoint(m, c.state, j, solver_c);
      Vec6 ref = RelativeConfiguration(m, c.state.p, c.state.q, j);
      if (m.isotropic_translation(j)) ref.head<3>() = c.state.q[j] * Vec3(ref.head<3>());
      EXPECT_LT((solver_c - ref).norm(), 1e-15) << "seed " << seed << " joint " << j;
      const Eigen::Matrix<double, 6, 12> jac = RelativeJacobian(m, c.state, j);
      for (int col = 0; col < 12; ++col) {
        const int body = j + col / 6;
        const double eps = 1e-6;
        std::vector<Vec3> pp = c.state.p, pm = c.state.p;
        std::vector<Quat> qp = c.state.q, qm = c.state.q;
        Vec3 e = Vec3::Zero();
        e[col % 3] = eps;
        if (col % 6 < 3) {
          pp[body] += e;
          pm[body] -= e;
        } else {
          qp[body] = Rotated(qp[body], e);
          qm[body] = Rotated(qm[body], -e);
        }
        const Vec6 fd = (RelativeConfiguration(m, pp, qp, j) - RelativeConfiguration(m, pm, qm, j)) / (2 * eps);
        EXPECT_LT((fd - jac.col(col)).norm(), 1e-7 * (1.0 + jac.col(col).norm()))
            << "seed " << seed << " joint " << j << " column " << col;
        // The solver's rows (world-frame translation where isotropic) against differences of
        // the solver's own C.
        ChainState sp = c.state, sm = c.state;
        sp.p = pp, sp.q = qp, sm.p = pm, sm.q = qm;
        Vec6 cp, cm;
        EvaluateJoint(m, sp, j, cp);
        EvaluateJoint(m, sm, j, cm);
        const Vec6 solver_col = SolverJacobian(m, c.state, j).col(col);
        EXPECT_LT(((cp - cm) / (2 * eps) - solver_col).norm(), 1e-7 * (1.0 + solver_col.norm()))
            << "seed " << seed << " joint " << j << " column " << col << " (solver rows)";
      }
    }
  }
}

TEST(DirectSolve, BlockTridiagonalSolveEqualsDenseLdltWithin1e9) {
  // Relative to the largest multiplier of its kind (translation rows, rotation rows): the
  // rows' scales differ by the ratio of the springs (up to 1e9).
  auto compare = [](const Eigen::VectorXd& got, const Eigen::VectorXd& ref, const std::string& what) {
    for (int kind = 0; kind < 2; ++kind) {
      double scale = 0, err = 0;
      for (int r = 0; r < ref.size(); ++r)
        if ((r % 6 < 3) == (kind == 0)) {
          scale = std::max(scale, std::abs(ref[r]));
          err = std::max(err, std::abs(got[r] - ref[r]));
        }
      ASSERT_GT(scale, 0.0) << what;
      EXPECT_LT(err, 1e-9 * scale) << what << (kind == 0 ? " translation" : " rotation") << " rows";
    }
  };
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const DenseCase c = RandomCase(seed);
    const std::string what = "seed " + std::to_string(seed);
    compare(SolverDlambda(c, true, nullptr), DenseSolve(c, true, nullptr, nullptr), what + " damped");
    compare(SolverDlambda(c, false, nullptr), DenseSolve(c, false, nullptr, nullptr), what + " undamped");
    // The static solve's terms: a full 6x6 inverse mass on bodies 1 and 4 (SPD, translation and
    // rotation coupled as contacts at a lever arm couple them), diag(w I, I^-1) on bodies 2 and 5
    // (the solver's structured blocks; I^-1 an SPD matrix, as with the joints' tension), and an
    // external move. Of the chain K F F K F F K, joints 1 and 4 then join a dense body to a
    // structured one, joints 2 and 5 a structured one to a guide, and the couplings E_1 and E_4
    // go through structured bodies, E_0 and E_3 through dense ones.
    std::mt19937 rng(seed);
    auto u = [&] { return std::uniform_real_distribution<double>(-1, 1)(rng); };
    std::vector<Mat6> inv_mass(c.model.num_bodies(), Mat6::Zero());
    std::vector<Vec6> move(c.model.num_bodies(), Vec6::Zero());
    std::vector<char> dense(c.model.num_bodies(), 0);
    for (int i = 0; i < c.model.num_bodies(); ++i) {
      if (c.model.kinematic(i)) continue;
      dense[i] = i % 3 == 1;
      const Mat3 r = c.state.q[i].toRotationMatrix();
      Mat6 base = Mat6::Zero(), a;
      base.topLeftCorner<3, 3>() = Mat3::Identity() * c.model.inv_mass(i);
      base.bottomRightCorner<3, 3>() = r * c.model.inv_inertia(i).asDiagonal() * r.transpose();
      for (int k = 0; k < 36; ++k) a(k / 6, k % 6) = u();
      // W^1/2 (I + 0.5 A A^T) W^1/2 of the diagonal W: SPD, with off-diagonal blocks at its scale.
      const Mat6 half = base.llt().matrixL();
      inv_mass[i] = half * (Mat6::Identity() + 0.5 * a * a.transpose()) * half.transpose();
      if (!dense[i]) {
        inv_mass[i].topRightCorner<3, 3>().setZero();
        inv_mass[i].bottomLeftCorner<3, 3>().setZero();
        inv_mass[i].topLeftCorner<3, 3>() = Mat3::Identity() * c.model.inv_mass(i);
      }
      for (int k = 0; k < 6; ++k) move[i][k] = 1e-4 * u();
    }
    stages::StaticTerms statics{&move, &inv_mass, &dense};
    compare(SolverDlambda(c, false, &statics), DenseSolve(c, false, &inv_mass, &move), what + " static");
  }
}

// A straight cable (the paper's sub-segment: 5 mm, 0.4 g, kappa_x = 1e7 N/m) between two guides
// pulled apart to `over` beyond its length: S sub-segments in series, the clamp joints twice as
// stiff, so the tension is T = kappa Delta / S and each internal joint opens by Delta / S (each
// clamp joint by Delta / (2 S)), Delta = (chord - S l). XPBD's Gauss-Newton step (no geometric
// stiffness of the tension, and the world rows' Jacobian taken from frame a) overshot the
// sub-segments' turning at such tensions (T l h^2 / I ~ 1e4): 10 % diverged in 0.13 s, and at
// 1 % the joints stayed open 10 % short of Delta / S, the cable shaking at 1.6 m/s.
struct TautCable {
  int s = 32;
  double l = 0.005, k = 1e7;
  ChainModel Model() const {
    const double m = 0.08 * l, r = 0.004;
    BodySpec guide;
    guide.kinematic = true;
    BodySpec sub;
    sub.mass = m;
    sub.inertia = Vec3(m * r * r / 2, m * (3 * r * r + l * l) / 12, m * (3 * r * r + l * l) / 12);
    std::vector<BodySpec> bodies(s + 2, sub);
    bodies.front() = bodies.back() = guide;
    std::vector<JointSpec> joints(s + 1);
    for (int j = 0; j <= s; ++j) {
      const double f = (j == 0 || j == s) ? 2.0 : 1.0;  // clamp joints: half a pitch
      joints[j].anchor_a = j == 0 ? Vec3::Zero() : Vec3(0.5 * l, 0, 0);
      joints[j].anchor_b = j == s ? Vec3::Zero() : Vec3(-0.5 * l, 0, 0);
      joints[j].stiffness << f * k, f * k, f * k, f * 1.5, f * 7.1e-2, f * 7.1e-2;
      joints[j].damping << f * 5e2, f * 5e2, f * 5e2, f * 5e-2, f * 5e-2, f * 5e-2;
    }
    return ChainModel(bodies, joints, Vec3(0, 0, -9.8));
  }
};

TEST(Tension, CablePulledTautBetweenGuidesOpensEachJointByDeltaOverSWithin1e3) {
  const TautCable tc;
  const ChainModel model = tc.Model();
  const double length = tc.s * tc.l;
  for (double over : {0.01, 0.1, 0.3}) {
    std::vector<Pose> poses(tc.s + 2);
    for (int i = 1; i <= tc.s; ++i) poses[i].p = Vec3((i - 0.5) * tc.l, 0, 0);
    poses.back().p = Vec3(length, 0, 0);
    ChainState s = ChainState::AtRest(poses);
    ChainWorkspace ws(model);
    const StepOptions opt;
    // Guide B leaves at 0.1 m/s until the chord is (1 + over) times the length, then holds for 0.5 s.
    const double ramp = over * length / 0.1;
    double vmax = 0.0;
    while (s.time < ramp + 0.5) {
      const double t = std::min(s.time + opt.dt, ramp);
      s.kinematic_target.back().p = Vec3(length * (1.0 + over * t / ramp), 0, 0);
      ASSERT_TRUE(Step(model, s, opt, ws).ok()) << "over " << over << ": " << s.status.message;
      for (int i = 1; i <= tc.s; ++i) vmax = std::max(vmax, s.v[i].norm());
    }
    // Bodies move with the guide (at most 0.1 m/s) and the cable's transverse sag oscillation.
    EXPECT_LT(vmax, 0.5) << "over " << over;
    const double delta = over * length;
    for (int j = 0; j <= tc.s; ++j) {
      Vec6 c;
      EvaluateJoint(model, s, j, c);
      const double ref = (j == 0 || j == tc.s) ? delta / (2 * tc.s) : delta / tc.s;
      EXPECT_NEAR(c.head<3>().norm(), ref, 1e-3 * ref) << "over " << over << " joint " << j;
    }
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

// --- The API's guards and outputs -------------------------------------------------------------
// The message of the std::invalid_argument `f` throws ("" if it throws none).
template <typename F>
std::string InvalidArgument(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Api, WorkspaceOfAnotherModelIsRefusedNamingBoth) {
  const ChainModel a = Rope(10, Vec3::Zero());
  const ChainModel b = Rope(10, Vec3::Zero());  // the same springs, another model
  const ChainModel a_copy = a;                  // a copy is the same model
  ASSERT_NE(a.id(), b.id());
  EXPECT_EQ(a.id(), a_copy.id());
  ChainWorkspace ws(a);
  ChainState s = Straight(10);
  const StepOptions opt;
  EXPECT_TRUE(Step(a_copy, s, opt, ws).ok());
  const std::string msg = InvalidArgument([&] { Step(b, s, opt, ws); });
  EXPECT_NE(msg.find("built for model #" + std::to_string(a.id())), std::string::npos) << msg;
  EXPECT_NE(msg.find("used with model #" + std::to_string(b.id())), std::string::npos) << msg;
  EXPECT_EQ(s.step, 1);  // refused before it moved anything
  ChainWorkspace none;
  EXPECT_NE(InvalidArgument([&] { Step(a, s, opt, none); }).find("built for no model"), std::string::npos);
}

TEST(Api, StateOfAnotherSizeIsRefusedNamingTheSizes) {
  const ChainModel model = Rope(10, Vec3::Zero());
  ChainWorkspace ws(model);
  ChainState s = Straight(9);
  const std::string msg = InvalidArgument([&] { Step(model, s, StepOptions{}, ws); });
  EXPECT_NE(msg.find("10 positions"), std::string::npos) << msg;
  EXPECT_NE(msg.find("model of 11 bodies"), std::string::npos) << msg;
}

// A contact source that puts a plane on a body of its choice.
class OneContact final : public ContactSource {
 public:
  explicit OneContact(int body) : body_(body) {}
  void Detect(const ChainModel&, const ChainState& state, std::vector<ContactPlane>& out) override {
    ContactPlane c;
    c.body = body_;
    c.point = body_ >= 0 && body_ < static_cast<int>(state.p.size()) ? state.p[body_] : Vec3::Zero();
    out.push_back(c);
  }

 private:
  int body_;
};

TEST(Api, ContactOnABodyTheStepCannotMoveIsRefusedNamingIt) {
  const ChainModel model = Rope(10, Vec3::Zero());
  ChainWorkspace ws(model);
  ChainState s = Straight(10);
  for (int body : {0, 11, -1}) {  // the kinematic clamp, past the end, none
    OneContact source(body);
    const std::string msg = InvalidArgument([&] { Step(model, s, StepOptions{}, ws, &source); });
    EXPECT_NE(msg.find("contact 0 is on body " + std::to_string(body) + ", not a dynamic body"), std::string::npos)
        << msg;
  }
  OneContact fine(5);
  EXPECT_TRUE(Step(model, s, StepOptions{}, ws, &fine).ok());
}

TEST(Api, StepResultLeavesTheStepBitIdenticalAndItsImpulsesAddUp) {
  // The rope falling onto an inclined plane with friction (as in Determinism above), stepped with
  // and without a StepResult: the same states bit for bit. With one substep and one plane per
  // body, a body's impulse is its plane's normal impulse exactly. (Friction is bounded by mu times
  // the largest normal multiplier of the iterations, not the last: only its sign is checked.)
  const ChainModel model = Rope(30, Vec3::Zero());
  const Vec3 n = Vec3(0.2, 0, 1).normalized();
  const double mu = 0.3;
  StepOptions opt;
  ChainState a = Straight(30), b = Straight(30);
  for (ChainState* s : {&a, &b}) {
    for (auto& p : s->p) p -= 0.02 * n;
    for (auto& t : s->kinematic_target) t.p -= 0.02 * n;
  }
  ChainWorkspace wa(model), wb(model);
  PlaneContacts pa(n, mu, 0.002), pb(n, mu, 0.002);
  StepResult out;
  int touching_steps = 0;
  double friction = 0.0;
  for (int k = 0; k < 500; ++k) {
    Step(model, a, opt, wa, &pa);
    Step(model, b, opt, wb, out, &pb);
    ASSERT_TRUE(out.status.ok()) << out.status.message;
    ASSERT_EQ(out.impulse.size(), 31u);
    ASSERT_EQ(out.joint_force.size(), 30u);
    ASSERT_EQ(out.contact_impulse.size(), out.contacts.size());
    std::vector<double> from_contacts(31, 0.0);
    for (size_t c = 0; c < out.contacts.size(); ++c) {
      from_contacts[out.contacts[c].body] += out.contact_impulse[c].normal;
      EXPECT_GE(out.contact_impulse[c].normal, 0.0);
      EXPECT_GE(out.contact_impulse[c].friction, 0.0);
      friction += out.contact_impulse[c].friction;
    }
    for (int i = 0; i <= 30; ++i) EXPECT_EQ(out.impulse[i], from_contacts[i]) << "step " << k << ", body " << i;
    touching_steps += !out.contacts.empty();
  }
  EXPECT_GT(touching_steps, 100);
  EXPECT_GT(friction, 0.0);  // it slid on the incline
  for (int i = 0; i <= 30; ++i) {
    EXPECT_EQ(0, std::memcmp(a.p[i].data(), b.p[i].data(), sizeof(double) * 3)) << i;
    EXPECT_EQ(0, std::memcmp(a.q[i].coeffs().data(), b.q[i].coeffs().data(), sizeof(double) * 4)) << i;
    EXPECT_EQ(0, std::memcmp(a.v[i].data(), b.v[i].data(), sizeof(double) * 3)) << i;
  }
}

// A rope clamped at both ends and in its middle, the far clamp moving on a circle; translational
// springs unequal (rows in body a's frame) and a twisted rest rotation: the core's other branches
// (uncoupled joints at the middle clamp).
ChainModel ClampedRope(int n) {
  std::vector<BodySpec> bodies(n + 2);
  bodies[0].kinematic = true;
  bodies[n / 2].kinematic = true;
  bodies[n + 1].kinematic = true;
  for (int i = 1; i <= n; ++i) {
    bodies[i].mass = 4e-4;
    bodies[i].inertia = Vec3(3e-9, 1e-8, 1e-8);
  }
  std::vector<JointSpec> joints(n + 1);
  for (auto& j : joints) {
    j.anchor_a = Vec3(0.0025, 0, 0);
    j.anchor_b = Vec3(-0.0025, 0, 0);
    j.rest_rotation = Quat(Eigen::AngleAxisd(0.01, Vec3::UnitX()));
    j.stiffness << 1e7, 2e7, 1.5e7, 1.5, 7.1e-2, 7.1e-2;
    j.damping << 5e2, 5e2, 5e2, 5e-2, 5e-2, 5e-2;
  }
  joints[0].anchor_a = Vec3::Zero();
  joints[n].anchor_b = Vec3::Zero();
  return ChainModel(bodies, joints, Vec3(0, 0, -9.8));
}

void ExpectSameBits(const ChainState& a, const ChainState& b, const std::string& what) {
  ASSERT_EQ(a.p.size(), b.p.size());
  EXPECT_EQ(a.step, b.step) << what;
  EXPECT_EQ(a.status.code, b.status.code) << what;
  for (size_t i = 0; i < a.p.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(a.p[i].data(), b.p[i].data(), sizeof(double) * 3)) << what << ", body " << i;
    EXPECT_EQ(0, std::memcmp(a.q[i].coeffs().data(), b.q[i].coeffs().data(), sizeof(double) * 4)) << what;
    EXPECT_EQ(0, std::memcmp(a.v[i].data(), b.v[i].data(), sizeof(double) * 3)) << what;
    EXPECT_EQ(0, std::memcmp(a.w[i].data(), b.w[i].data(), sizeof(double) * 3)) << what;
  }
}

// Four different motions of one model: at rest, dropped onto an inclined plane with friction
// (contact iterations in some substeps, not in others), the clamp (or far clamp) moving, and
// started with a twist. Each stepped alone with Step, then all four together with StepBatch on
// each build of the step's kernels this CPU runs (SSE2; AVX2 where it has it): every lane must be
// bit for bit its chain alone, with the same step outputs, every 50 steps; and one chain stepped
// alone on each build must be bit for bit the same too.
void RunBatchAgainstSingles(const ChainModel& model, int n, bool far_clamp, const StepOptions& opt) {
  const int nb = model.num_bodies();
  const Vec3 plane_n = Vec3(0.2, 0, 1).normalized();
  auto start = [&](int lane) {
    std::vector<Pose> poses(nb);
    for (int i = 1; i < nb; ++i) poses[i].p = Vec3(0.005 * (i - 0.5), 0, 0);
    if (far_clamp) poses[nb - 1].p = Vec3(0.005 * n, 0, 0);
    ChainState s = ChainState::AtRest(poses);
    if (lane == 1) {
      for (auto& p : s.p) p -= 0.003 * plane_n;
      for (auto& t : s.kinematic_target) t.p -= 0.003 * plane_n;
    }
    if (lane == 3)
      for (int i = 1; i < nb; ++i) s.w[i] = Vec3(20.0 * std::sin(0.3 * i), 0, 5.0);
    return s;
  };
  const int moving = far_clamp ? nb - 1 : 0;
  const Vec3 clamp_at = start(2).p[moving];
  auto move = [&](int lane, int k, ChainState& s) {
    if (lane != 2) return;
    const double a = 0.002 * k;
    const int g = moving;
    s.kinematic_target[g].p = clamp_at + 0.01 * Vec3(std::sin(a), 0, 1 - std::cos(a));
    s.kinematic_target[g].q = Quat(Eigen::AngleAxisd(a, Vec3::UnitZ()));
  };
  constexpr int kSteps = 400;
  // Alone.
  std::vector<std::vector<ChainState>> alone(kBatchLanes);
  std::vector<std::vector<std::vector<Vec6>>> alone_force(kBatchLanes);
  std::vector<std::vector<std::vector<double>>> alone_impulse(kBatchLanes);
  int touching = 0;
  // Lanes 1 and 3 against the plane (lane 1 from 3 mm above it, lane 3 falling onto it later).
  auto touches = [](int lane) { return lane == 1 || lane == 3; };
  for (int l = 0; l < kBatchLanes; ++l) {
    ChainState s = start(l);
    ChainWorkspace ws(model);
    PlaneContacts plane(plane_n, 0.3, 0.002);
    StepResult out;
    for (int k = 1; k <= kSteps; ++k) {
      move(l, k, s);
      Step(model, s, opt, ws, out, touches(l) ? &plane : nullptr);
      ASSERT_TRUE(s.status.ok()) << "lane " << l << ": " << s.status.message;
      if (l == 1) touching += !out.contacts.empty();
      if (k % 50 == 0) {
        alone[l].push_back(s);
        alone_force[l].push_back(out.joint_force);
        alone_impulse[l].push_back(out.impulse);
      }
    }
  }
  EXPECT_GT(touching, 100);  // the contacts ran
  std::vector<int> cores = {0};
  if (internal::Avx2KernelsAvailable()) cores.push_back(1);
  for (int core : cores) {
    internal::ForceKernelBuild(core);
    // Each chain alone on this build of the kernels (with its contacts): the same bits as on the
    // CPU's own.
    for (int l = 0; l < kBatchLanes; ++l) {
      ChainState s = start(l);
      ChainWorkspace ws(model);
      PlaneContacts plane(plane_n, 0.3, 0.002);
      for (int k = 1; k <= 100; ++k) {
        move(l, k, s);
        Step(model, s, opt, ws, touches(l) ? &plane : nullptr);
      }
      ExpectSameBits(alone[l][1], s, "core " + std::to_string(core) + ", chain " + std::to_string(l) + " alone");
    }
    std::vector<ChainState> s;
    for (int l = 0; l < kBatchLanes; ++l) s.push_back(start(l));
    std::vector<PlaneContacts> planes(kBatchLanes, PlaneContacts(plane_n, 0.3, 0.002));
    std::vector<StepResult> out(kBatchLanes);
    std::vector<ChainState*> sp;
    std::vector<ContactSource*> src;
    std::vector<StepResult*> op;
    for (int l = 0; l < kBatchLanes; ++l) {
      sp.push_back(&s[l]);
      src.push_back(touches(l) ? &planes[l] : nullptr);
      op.push_back(&out[l]);
    }
    BatchWorkspace ws(model);
    for (int k = 1; k <= kSteps; ++k) {
      for (int l = 0; l < kBatchLanes; ++l) move(l, k, s[l]);
      StepBatch(model, sp, opt, ws, src, op);
      if (k % 50 != 0) continue;
      for (int l = 0; l < kBatchLanes; ++l) {
        const std::string what = "core " + std::to_string(core) + ", lane " + std::to_string(l) + ", step " +
                                 std::to_string(k);
        ExpectSameBits(alone[l][k / 50 - 1], s[l], what);
        for (int j = 0; j < model.num_joints(); ++j)
          EXPECT_EQ(0, std::memcmp(alone_force[l][k / 50 - 1][j].data(), out[l].joint_force[j].data(), 6 * 8)) << what;
        ASSERT_EQ(alone_impulse[l][k / 50 - 1].size(), out[l].impulse.size());
        EXPECT_EQ(0, std::memcmp(alone_impulse[l][k / 50 - 1].data(), out[l].impulse.data(),
                                 out[l].impulse.size() * sizeof(double)))
            << what;
      }
    }
  }
  internal::ForceKernelBuild(-1);
}

TEST(Batch, EachLaneIsBitForBitItsChainSteppedAlone) {
  RunBatchAgainstSingles(Rope(30, Vec3(0, 0, -0.01)), 30, false, StepOptions{});
}

TEST(Batch, EachLaneIsBitForBitItsChainSteppedAloneBetweenTwoClamps) {
  RunBatchAgainstSingles(ClampedRope(30), 30, true, StepOptions{});
}

TEST(Batch, EachLaneIsBitForBitItsChainSteppedAloneWithSubstepsAndIterations) {
  // Two substeps of two iterations (three while a contact pushes, then the last joint solve): the
  // lanes' joint solves interleave with their own contact passes in different rounds.
  StepOptions opt;
  opt.substeps = 2;
  opt.iterations = 2;
  opt.contact_iterations = 3;
  // A tip load off the body's centre: a constant torque, for which the prediction takes the
  // joints' tension too.
  std::vector<BodySpec> bodies(31);
  bodies[0].kinematic = true;
  for (int i = 1; i <= 30; ++i) {
    bodies[i].mass = 4e-4;
    bodies[i].inertia = Vec3(3e-9, 1e-8, 1e-8);
  }
  bodies[30].force = Vec3(0, 0.003, -0.01);
  bodies[30].force_point = Vec3(0.0025, 0, 0.001);
  const ChainModel rope = Rope(30, Vec3::Zero());
  std::vector<JointSpec> joints(30);
  for (int j = 0; j < 30; ++j) {
    joints[j].anchor_a = rope.anchor_a(j);
    joints[j].anchor_b = rope.anchor_b(j);
    joints[j].stiffness << 1e7, 1e7, 1e7, 1.5, 7.1e-2, 7.1e-2;
    joints[j].damping << 5e2, 5e2, 5e2, 5e-2, 5e-2, 5e-2;
  }
  RunBatchAgainstSingles(ChainModel(bodies, joints, Vec3(0, 0, -9.8)), 30, false, opt);
}

// A contact source is called with the predicted state (engine/contact.h), poses and velocities,
// alone and in a batch: the stage's own prediction of each chain (engine/stages.h's Predict) to the
// bit. The chains spin and move; the tip has a load.
struct RecordingSource : ContactSource {
  std::vector<ChainState> seen;
  void Detect(const ChainModel&, const ChainState& s, std::vector<ContactPlane>&) override { seen.push_back(s); }
};
TEST(Batch, ContactSourcesSeeThePredictedState) {
  const ChainModel model = Rope(20, Vec3(0, 0.002, -0.01));
  auto start = [](int l) {
    ChainState s = Straight(20);
    for (int i = 1; i <= 20; ++i) {
      s.v[i] = Vec3(0.01 * l, -0.02 * i, 0.03);
      s.w[i] = Vec3(0.5 * std::sin(i + l), 2.0, -1.0 * l);
    }
    return s;
  };
  std::vector<ChainState> predicted;
  for (int l = 0; l < kBatchLanes; ++l) {
    ChainState s = start(l);
    internal::Scratch ws(model);
    for (int i = 0; i <= 20; ++i) ws.kin_start[i] = Pose{s.p[i], s.q[i]};
    stages::Predict(model, s, ws, StepOptions{}.dt, 1.0);
    predicted.push_back(s);
  }
  RecordingSource alone;
  ChainState a = start(0);
  ChainWorkspace wa(model);
  Step(model, a, StepOptions{}, wa, &alone);
  ASSERT_EQ(alone.seen.size(), 1u);
  ExpectSameBits(predicted[0], alone.seen[0], "alone");
  std::vector<ChainState> s;
  std::vector<RecordingSource> src(kBatchLanes);
  for (int l = 0; l < kBatchLanes; ++l) s.push_back(start(l));
  std::vector<ChainState*> sp;
  std::vector<ContactSource*> cs;
  for (int l = 0; l < kBatchLanes; ++l) sp.push_back(&s[l]), cs.push_back(&src[l]);
  BatchWorkspace wb(model);
  StepBatch(model, sp, StepOptions{}, wb, cs);
  for (int l = 0; l < kBatchLanes; ++l) {
    ASSERT_EQ(src[l].seen.size(), 1u);
    ExpectSameBits(predicted[l], src[l].seen[0], "lane " + std::to_string(l));
  }
}

TEST(Batch, FewerChainsThanLanesAndAStoppedChainAreAsAlone) {
  // Three chains for 100 steps, then four: the second one already diverged (left exactly as it
  // is), the others as alone.
  const ChainModel model = Rope(20, Vec3::Zero());
  ChainState a = Straight(20), b = Straight(20), c = Straight(20);
  c.w[5] = Vec3(0, 3, 0);
  b.status = {SimCode::kDiverged, 0, 3, "diverged (set by the test)"};
  const ChainState b0 = b;
  // A fourth goes non-finite in the batch (a NaN velocity: a status at its first step's end), and
  // the NaN stays in its lane while the others go on.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ChainState d = Straight(20);
  d.v[7] = Vec3(nan, 0, 0);
  ChainState a1 = a, c1 = c, d1 = d;
  ChainWorkspace ws1(model);
  BatchWorkspace ws(model);
  std::vector<ChainState*> three = {&a, &b, &c}, four = {&a, &b, &c, &d};
  for (int k = 0; k < 200; ++k) {
    Step(model, a1, StepOptions{}, ws1);
    Step(model, c1, StepOptions{}, ws1);
    Step(model, d1, StepOptions{}, ws1);
    StepBatch(model, k < 100 ? std::span<ChainState* const>(three) : std::span<ChainState* const>(four), StepOptions{},
              ws);
    if (k == 99) d = d1 = Straight(20), d.v[7] = d1.v[7] = Vec3(nan, 0, 0);
  }
  ExpectSameBits(a1, a, "lane 0");
  ExpectSameBits(b0, b, "stopped lane 1");
  ExpectSameBits(c1, c, "lane 2");
  EXPECT_EQ(d1.status.code, d.status.code);  // (NaN states: compared by their status)
  EXPECT_EQ(d1.step, d.step);
  EXPECT_EQ(d.status.code, SimCode::kNonFinite) << d.status.message;
}

// A batch with one chain left to step (StepBatch takes the one-chain kernels there): the running
// chain, falling onto a plane with friction, is bit for bit Step's, outputs included, and each
// stopped chain is left as it is with the outputs a batch of four lanes gives it (status, zero
// forces and impulses, no contacts), whether it is given first or after the running one.
TEST(Batch, OneChainLeftStepsAsAloneAndStoppedChainsGetTheBatchsOutputs) {
  const ChainModel model = Rope(20, Vec3::Zero());
  const Vec3 n = Vec3(0.2, 0, 1).normalized();
  auto start = [&] {
    ChainState s = Straight(20);
    for (auto& p : s.p) p -= 0.003 * n;
    for (auto& t : s.kinematic_target) t.p -= 0.003 * n;
    return s;
  };
  ChainState alone = start(), run = start(), run2 = start(), two = start();
  ChainState stopped = Straight(20), stopped2 = Straight(20);
  stopped.status = stopped2.status = {SimCode::kDiverged, 0, 3, "diverged (set by the test)"};
  const ChainState stopped0 = stopped;
  PlaneContacts p_alone(n, 0.3, 0.002), p_run(n, 0.3, 0.002), p_run2(n, 0.3, 0.002), p_two(n, 0.3, 0.002);
  ChainWorkspace ws1(model);
  BatchWorkspace ws(model);
  StepResult r_alone, r_run, r_stopped, r_run2, r_two, r_stopped2;
  // One running chain given after a stopped one; and a batch of four lanes (two running) with a
  // stopped chain, for the stopped chain's outputs there.
  std::vector<ChainState*> one = {&stopped, &run}, four = {&run2, &stopped2, &two};
  std::vector<ContactSource*> one_src = {nullptr, &p_run}, four_src = {&p_run2, nullptr, &p_two};
  std::vector<StepResult*> one_out = {&r_stopped, &r_run}, four_out = {&r_run2, &r_stopped2, &r_two};
  int touching = 0;
  for (int k = 0; k < 300; ++k) {
    Step(model, alone, StepOptions{}, ws1, r_alone, &p_alone);
    StepBatch(model, one, StepOptions{}, ws, one_src, one_out);
    StepBatch(model, four, StepOptions{}, ws, four_src, four_out);
    touching += !r_alone.contacts.empty();
    if (k % 100 != 99) continue;
    const std::string what = "step " + std::to_string(k);
    ExpectSameBits(alone, run, what);
    ExpectSameBits(alone, run2, what + ", four lanes");
    for (const StepResult* r : {&r_run, &r_run2}) {
      EXPECT_EQ(r->status.code, r_alone.status.code) << what;
      for (int j = 0; j < model.num_joints(); ++j)
        EXPECT_EQ(0, std::memcmp(r_alone.joint_force[j].data(), r->joint_force[j].data(), 6 * 8)) << what;
      ASSERT_EQ(r_alone.impulse.size(), r->impulse.size());
      EXPECT_EQ(0, std::memcmp(r_alone.impulse.data(), r->impulse.data(), r->impulse.size() * sizeof(double)));
      ASSERT_EQ(r_alone.contacts.size(), r->contacts.size()) << what;
      ASSERT_EQ(r_alone.contact_impulse.size(), r->contact_impulse.size()) << what;
      for (size_t c = 0; c < r->contacts.size(); ++c) {
        EXPECT_EQ(r_alone.contacts[c].body, r->contacts[c].body) << what;
        EXPECT_EQ(0, std::memcmp(r_alone.contacts[c].point.data(), r->contacts[c].point.data(), 3 * 8)) << what;
        EXPECT_EQ(0, std::memcmp(&r_alone.contact_impulse[c], &r->contact_impulse[c], sizeof(ContactImpulse))) << what;
      }
    }
    for (const StepResult* r : {&r_stopped, &r_stopped2}) {
      EXPECT_EQ(r->status.code, SimCode::kDiverged) << what;
      ASSERT_EQ(r->joint_force.size(), static_cast<size_t>(model.num_joints()));
      for (const Vec6& f : r->joint_force) EXPECT_TRUE(f.isZero(0.0)) << what;
      ASSERT_EQ(r->impulse.size(), static_cast<size_t>(model.num_bodies()));
      for (double x : r->impulse) EXPECT_EQ(x, 0.0) << what;
      EXPECT_TRUE(r->contacts.empty() && r->contact_impulse.empty()) << what;
    }
  }
  EXPECT_GT(touching, 100);  // the contact passes ran
  ExpectSameBits(stopped0, stopped, "stopped chain");
  ExpectSameBits(stopped0, stopped2, "stopped chain, four lanes");
}

TEST(Batch, BadBatchesAreRefusedNamingWhatIsWrong) {
  const ChainModel model = Rope(10, Vec3::Zero()), other = Rope(12, Vec3::Zero());
  BatchWorkspace ws(model);
  std::vector<ChainState> s(kBatchLanes + 1, Straight(10));
  std::vector<ChainState*> all;
  for (ChainState& x : s) all.push_back(&x);
  const ChainState before = s[0];
  auto refused = [&](std::span<ChainState* const> states, std::span<ContactSource* const> sources, BatchWorkspace& w) {
    return InvalidArgument([&] { StepBatch(model, states, StepOptions{}, w, sources); });
  };
  EXPECT_NE(refused(all, {}, ws).find("5 states (1 to 4 per batch)"), std::string::npos);
  EXPECT_NE(refused({}, {}, ws).find("0 states"), std::string::npos);
  std::vector<ContactSource*> one_source = {nullptr};
  EXPECT_NE(refused(std::span(all).first(2), one_source, ws).find("1 contact sources for 2 states"), std::string::npos);
  std::vector<ChainState*> twice = {all[0], all[1], all[0]};
  EXPECT_NE(refused(twice, {}, ws).find("states 0 and 2 are the same"), std::string::npos);
  ChainState small = Straight(5);
  std::vector<ChainState*> wrong_size = {all[0], &small};
  EXPECT_NE(refused(wrong_size, {}, ws).find("state 1: 6 positions, 6 orientations"), std::string::npos);
  StepResult r0, r1;
  std::vector<StepResult*> same_result = {&r0, &r0};
  EXPECT_NE(InvalidArgument([&] {
              StepBatch(model, std::span(all).first(2), StepOptions{}, ws, {}, same_result);
            }).find("results 0 and 1 are the same"),
            std::string::npos);
  std::vector<StepResult*> null_results = {nullptr, nullptr};  // no outputs: fine
  BatchWorkspace moved(model), taken(std::move(moved));
  EXPECT_NE(refused(std::span(all).first(1), {}, moved).find("workspace built for no model"), std::string::npos);
  StepOptions bad;
  bad.contact_iterations = 0;
  EXPECT_NE(InvalidArgument([&] { StepBatch(model, std::span(all).first(1), bad, ws); }).find("contact_iterations"),
            std::string::npos);
  BatchWorkspace other_ws(other);
  const std::string msg = refused(std::span(all).first(1), {}, other_ws);
  EXPECT_NE(msg.find("workspace built for model #" + std::to_string(other.id()) + ", used with model #" +
                     std::to_string(model.id())),
            std::string::npos)
      << msg;
  ExpectSameBits(before, s[0], "refused batches leave the states");
  StepBatch(model, std::span(all).first(2), StepOptions{}, taken, {}, null_results);
  EXPECT_EQ(s[0].step, 1);
}

}  // namespace
}  // namespace cablepath
