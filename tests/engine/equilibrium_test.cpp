// The static equilibrium solve (engine/equilibrium.h) against an independent reference: the planar
// inextensible elastica clamped at both ends under its own weight, a boundary-value problem solved
// in this test by shooting (RK4) with Newton on the three unknown end loads. Also: more solving
// does not move the result, the result does not depend on the initial curve, and the dynamics
// started from it stay at rest.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cmath>
#include <vector>

#include "cable/cable.h"
#include "engine/equilibrium.h"
#include "engine/settle.h"

namespace cablepath {
namespace {

constexpr double kG = 9.8;

// Planar elastica, arc length s from clamp A at the origin with tangent angle theta_a:
//   x' = cos th, y' = sin th, th' = m / EI, m' = -(cos th n_y - sin th n_x),
//   n_x = n0x, n_y = n0y + w s   (n: internal force, n' = w y^ balances the weight w per length).
struct ElasticaBvp {
  double L, ei, w, theta_a;
  int steps;
  struct Point {
    double x, y, th, m;
  };
  std::vector<Point> Shoot(const std::array<double, 3>& u) const {
    const double ds = L / steps;
    auto f = [&](double s, const Point& p) {
      const double nx = u[0], ny = u[1] + w * s;
      return Point{std::cos(p.th), std::sin(p.th), p.m / ei, -(std::cos(p.th) * ny - std::sin(p.th) * nx)};
    };
    auto add = [](const Point& a, const Point& b, double k) {
      return Point{a.x + k * b.x, a.y + k * b.y, a.th + k * b.th, a.m + k * b.m};
    };
    std::vector<Point> out{{0.0, 0.0, theta_a, u[2]}};
    for (int i = 0; i < steps; ++i) {
      const double s = i * ds;
      const Point& p = out.back();
      const Point k1 = f(s, p);
      const Point k2 = f(s + 0.5 * ds, add(p, k1, 0.5 * ds));
      const Point k3 = f(s + 0.5 * ds, add(p, k2, 0.5 * ds));
      const Point k4 = f(s + ds, add(p, k3, ds));
      out.push_back(Point{p.x + ds / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x),
                          p.y + ds / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y),
                          p.th + ds / 6 * (k1.th + 2 * k2.th + 2 * k3.th + k4.th),
                          p.m + ds / 6 * (k1.m + 2 * k2.m + 2 * k3.m + k4.m)});
    }
    return out;
  }
  // Newton on u = (n0x, n0y, m0) so that the far end reaches (xb, yb) with tangent angle theta_b.
  bool Solve(double xb, double yb, double theta_b, std::array<double, 3>* u) const {
    auto residual = [&](const std::array<double, 3>& v) {
      const Point e = Shoot(v).back();
      return std::array<double, 3>{e.x - xb, e.y - yb, (e.th - theta_b) * L};
    };
    for (int it = 0; it < 60; ++it) {
      const std::array<double, 3> r = residual(*u);
      const double norm = std::hypot(r[0], r[1], r[2]);
      if (norm < 1e-11) return true;
      Eigen::Matrix3d jac;
      for (int c = 0; c < 3; ++c) {
        std::array<double, 3> v = *u;
        const double eps = 1e-7 * std::max(1e-3, std::abs(v[c]));
        v[c] += eps;
        const std::array<double, 3> rc = residual(v);
        for (int k = 0; k < 3; ++k) jac(k, c) = (rc[k] - r[k]) / eps;
      }
      const Eigen::Vector3d du = jac.fullPivLu().solve(-Eigen::Vector3d(r[0], r[1], r[2]));
      // Backtracking: halve the Newton step until the end-point error falls.
      double t = 1.0;
      for (; t > 1e-4; t *= 0.5) {
        std::array<double, 3> v = *u;
        for (int k = 0; k < 3; ++k) v[k] += t * du[k];
        const std::array<double, 3> rv = residual(v);
        if (std::hypot(rv[0], rv[1], rv[2]) < norm) break;
      }
      for (int k = 0; k < 3; ++k) (*u)[k] += t * du[k];
    }
    return false;
  }
};

// A guide at (x, 0, z) whose x-axis (the cable's direction through it) is tilted by `theta` above
// +x in the x-z plane; gravity is -z.
Pose GuideAt(double x, double z, double theta) {
  return Pose{Vec3(x, 0, z), Quat(Eigen::AngleAxisd(-theta, Vec3::UnitY()))};
}

// Tangent angle of a body's x-axis in the x-z plane.
double AngleOf(const ChainState& s, int body) {
  const Vec3 t = s.q[body] * Vec3::UnitX();
  return std::atan2(t.z(), t.x());
}

struct Case {
  int sub_segments;
  double chord, theta_a, theta_b;  // m, rad
  bool bulge_down;                 // initial curve below (true) or above the chord
  double bulge_roll = 0.0;         // rad, the initial curve's bulge turned about the chord
};

// Solves the discrete cable and the continuum; returns the largest distance between the
// sub-segment centres and the elastica at the same arc length (m).
double DeviationFromElastica(const Case& c, EquilibriumReport* report, ChainState* out = nullptr) {
  CableProperties p;
  const Cable seg = Cable::BetweenGuides(p, c.sub_segments, Vec3(0, 0, -kG));
  Pose a = GuideAt(0, 0, c.theta_a), b = GuideAt(c.chord, 0, c.theta_b);
  // The initial curve bulges along the guides' mean z-axis: flip both about x to bulge down.
  const Quat flip(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
  if (c.bulge_down) {
    a.q = a.q * flip;
    b.q = b.q * flip;
  }
  const Quat roll(Eigen::AngleAxisd(c.bulge_roll, Vec3::UnitX()));
  a.q = a.q * roll;
  b.q = b.q * roll;
  ChainState s = ChainState::AtRest(seg.InitialPoses(a, b));
  ChainWorkspace ws(seg.model());
  *report = Equilibrate(seg.model(), s, EquilibriumOptions{}, ws);
  EXPECT_TRUE(report->converged) << report->iterations << " iterations, residual " << report->residual_force
                                 << " N, move " << report->last_move;
  if (out) *out = s;
  // The continuum: EI = kappa_theta l_ss, w = mass per length * g; 40 RK4 steps per pitch so
  // that every sub-segment centre s_k = (k + 1/2) l_ss is a grid point.
  const double L = c.sub_segments * p.pitch;
  ElasticaBvp bvp{L, p.BendingRigidity(), p.mass_per_length * kG, c.theta_a, 40 * c.sub_segments};
  // Starting guess (it only picks the branch; Newton then solves the continuum alone): the end
  // loads that best explain the discrete shape's bending moments m = EI theta' through
  // m' = sin th n0x - cos th (n0y + w s), by linear least squares.
  std::vector<double> theta(c.sub_segments), moment(c.sub_segments - 1);
  for (int k = 0; k < c.sub_segments; ++k) theta[k] = AngleOf(s, seg.BodyOf(k));
  for (int k = 0; k + 1 < c.sub_segments; ++k) moment[k] = bvp.ei * (theta[k + 1] - theta[k]) / p.pitch;
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  for (int k = 0; k + 2 < c.sub_segments; ++k) {
    const double th = theta[k + 1], sk = (k + 1.5) * p.pitch;
    const Eigen::Vector2d row(std::sin(th), -std::cos(th));
    ata += row * row.transpose();
    atb += row * ((moment[k + 1] - moment[k]) / p.pitch + std::cos(th) * bvp.w * sk);
  }
  const Eigen::Vector2d n0 = ata.ldlt().solve(atb);
  std::array<double, 3> u{n0[0], n0[1], 1.5 * moment[0] - 0.5 * moment[1]};
  EXPECT_TRUE(bvp.Solve(c.chord, 0.0, c.theta_b, &u));
  const std::vector<ElasticaBvp::Point> ref = bvp.Shoot(u);
  double worst = 0.0;
  for (int k = 0; k < c.sub_segments; ++k) {
    const ElasticaBvp::Point& r = ref[40 * k + 20];
    const Vec3& x = s.p[seg.BodyOf(k)];
    worst = std::max(worst, std::hypot(x.x() - r.x, x.z() - r.y));
    EXPECT_NEAR(x.y(), 0.0, 1e-6) << "out of plane at sub-segment " << k;
  }
  std::printf(
      "  [%d sub-segments, chord %.0f mm] %d iterations (%d accepted), residual %.2e N, "
      "last move %.2e m, deviation %.4f mm\n",
      c.sub_segments, c.chord * 1e3, report->iterations, report->accepted, report->residual_force, report->last_move,
      worst * 1e3);
  return worst;
}

// Tolerance: the discretisation's error against the continuum, which falls as 1/S^2
// (docs/MODEL.md); 0.3 % of L at the paper's 5 mm pitch.
TEST(Equilibrium, ParallelClampsSagMatchesClampedElastica) {
  EquilibriumReport rep;
  const Case c{50, 0.200, 0.0, 0.0, true};  // 250 mm between clamps 200 mm apart, both horizontal
  const double dev = DeviationFromElastica(c, &rep);
  EXPECT_LT(dev, 0.003 * 0.250) << dev;
  RecordProperty("deviation_mm", std::to_string(dev * 1e3));
}

TEST(Equilibrium, AngledClampsArchMatchesClampedElastica) {
  EquilibriumReport rep;
  // 220 mm between clamps 140 mm apart, leaving 45 deg up and arriving 45 deg down: an arch.
  const Case c{44, 0.140, M_PI / 4, -M_PI / 4, false};
  const double dev = DeviationFromElastica(c, &rep);
  EXPECT_LT(dev, 0.003 * 0.220) << dev;
}

TEST(Equilibrium, TightLoopBetweenParallelClampsMatchesClampedElastica) {
  EquilibriumReport rep;
  // 150 mm between clamps 100 mm apart, both horizontal, hanging below: bending dominates.
  const Case c{30, 0.100, 0.0, 0.0, true};
  const double dev = DeviationFromElastica(c, &rep);
  EXPECT_LT(dev, 0.003 * 0.150) << dev;
}

double MaxDistance(const ChainState& a, const ChainState& b) {
  double d = 0.0;
  for (size_t i = 0; i < a.p.size(); ++i) d = std::max(d, (a.p[i] - b.p[i]).norm());
  return d;
}

TEST(Equilibrium, MoreSolvingAndDynamicsLeaveItInPlace) {
  EquilibriumReport rep;
  ChainState s;
  DeviationFromElastica(Case{50, 0.200, 0.0, 0.0, true}, &rep, &s);
  CableProperties p;
  const Cable seg = Cable::BetweenGuides(p, 50, Vec3(0, 0, -kG));
  ChainWorkspace ws(seg.model());
  // 1. Solving again, ten times tighter, moves nothing by 0.01 mm.
  ChainState again = s;
  EquilibriumOptions tight;
  tight.force_tolerance *= 0.1;
  tight.move_tolerance *= 0.1;
  ASSERT_TRUE(Equilibrate(seg.model(), again, tight, ws).converged);
  EXPECT_LT(MaxDistance(s, again), 1e-5);
  // 2. The paper's damped dynamics, 1 ms steps for 2 s from it: still within 0.01 mm.
  ChainState moved = s;
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(Step(seg.model(), moved, StepOptions{}, ws).ok());
  EXPECT_LT(MaxDistance(s, moved), 1e-5);
}

TEST(Equilibrium, IndependentOfTheInitialCurve) {
  // A 250 mm cable between horizontal clamps 200 mm apart has two equilibria, a U below the
  // clamps and an arch above (both match the elastica). Laid bulging down, or sideways to either
  // side, it ends in the same U.
  EquilibriumReport rep;
  ChainState down, left, right;
  DeviationFromElastica(Case{50, 0.200, 0.0, 0.0, true}, &rep, &down);
  DeviationFromElastica(Case{50, 0.200, 0.0, 0.0, true, M_PI / 2}, &rep, &left);
  DeviationFromElastica(Case{50, 0.200, 0.0, 0.0, true, -M_PI / 2}, &rep, &right);
  EXPECT_LT(MaxDistance(down, left), 1e-5);
  EXPECT_LT(MaxDistance(down, right), 1e-5);
}

TEST(Equilibrium, CantileverTipMatchesTheSettledDynamics) {
  // The same cantilever solved statically and by the damped dynamics until still (Settle, the
  // pre-existing path): the two agree to 0.01 mm.
  CableProperties p;
  const Cable seg = Cable::Cantilever(p, 30, Vec3(0, 0, -kG));
  ChainState a = ChainState::AtRest(seg.StraightPoses(Pose{}));
  ChainState b = a;
  ChainWorkspace ws(seg.model());
  ASSERT_TRUE(Equilibrate(seg.model(), a, EquilibriumOptions{}, ws).converged);
  ASSERT_TRUE(Settle(seg.model(), b, StepOptions{}, ws, 60.0, 1e-7));
  EXPECT_LT(MaxDistance(a, b), 1e-5);
}

TEST(Equilibrium, BadOptionsNameTheField) {
  EquilibriumOptions o;
  o.max_step = -1;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_step [s] = -1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cablepath
