// Cable segments: torsion against the closed form, stretch between guides, initial geometry,
// and the metrics of Conditions 2 and 3 on hand-made shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "cable/cable.h"
#include "engine/settle.h"
#include "engine/stages.h"

namespace cablepath {
namespace {

TEST(Torsion, EndMomentTwistMatchesClosedFormWithin1Percent) {
  CableProperties p;
  const int n = 20;
  // N m about the cable axis, below the Greenhill buckling moment pi EI / L = 0.011 N m.
  const double moment = 0.004;
  const Cable seg = Cable::Cantilever(p, n, Vec3::Zero(), Vec3::Zero(), Vec3(moment, 0, 0));
  ChainState s = ChainState::AtRest(seg.StraightPoses(Pose{}));
  ChainWorkspace ws(seg.model());
  // A sub-segment's axial inertia m r^2 / 2 is tiny: a 1 ms step would let the applied moment spin
  // it by over a radian before the joints answer, beyond what two linearised iterations undo.
  // 0.1 ms keeps that predicted rotation to about 0.01 rad.
  ASSERT_TRUE(Settle(seg.model(), s, StepOptions{1e-4, 1, 2}, ws, 20.0, 1e-7));
  // Closed form: phi(s) = M s / GJ, GJ = kappa_phi l_ss, at the last sub-segment's centre.
  const double s_tip = (n - 0.5) * p.pitch;
  const double expected = moment * s_tip / p.TorsionalRigidity();
  const Vec3 twist = LogMap(s.q[seg.BodyOf(n - 1)]);
  EXPECT_NEAR(twist.x(), expected, 0.01 * expected);
}

TEST(Torsion, TwoGuideTwistGivesWholeCableStiffnessKappaPhiOverN) {
  // The Appendix experiment: 300 mm, 60 sub-segments, one end twisted by phi; the moment is
  // kappa'_phi phi with kappa'_phi = kappa_phi / N.
  CableProperties p;
  const int n = 60;
  const double L = n * p.pitch, phi = 0.6;
  const Cable seg = Cable::BetweenGuides(p, n, Vec3::Zero());
  const Pose A{}, B{Vec3(L, 0, 0), Quat::Identity()};
  ChainState s = ChainState::AtRest(seg.InitialPoses(A, B));
  ChainWorkspace ws(seg.model());
  StepOptions opt{1e-3, 1, 2};
  // Twist guide B gradually over 0.5 s, then hold.
  for (int k = 1; k <= 500; ++k) {
    s.kinematic_target.back() = Pose{B.p, Quat(Eigen::AngleAxisd(phi * k / 500.0, Vec3::UnitX()))};
    ASSERT_TRUE(Step(seg.model(), s, opt, ws).ok());
  }
  StepResult last;
  ASSERT_TRUE(Settle(seg.model(), s, opt, ws, 20.0, 1e-7, 20, nullptr, 0.005, &last));
  const double expected = p.stiffness_twist / n * phi;
  for (int j : {1, 30, 59}) EXPECT_NEAR(std::abs(last.joint_force[j][3]), expected, 0.01 * expected) << j;
}

TEST(Stretch, HangingCableStretchesLessThanTenthPercent) {
  // 300 mm hanging between guides 200 mm apart: the physical strain T / EA is below 1e-5
  // (T < total weight 0.24 N, EA = 5e4 N), so the stretch rate measures the solver's error.
  CableProperties p;
  const Cable seg = Cable::BetweenGuides(p, 60, Vec3(0, 0, -9.8));
  // Guide z-axes down: the initial curve bulges downwards, as the cable will hang.
  const Quat down(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
  const Pose A{Vec3::Zero(), down}, B{Vec3(0.2, 0, 0), down};
  ChainState s = ChainState::AtRest(seg.InitialPoses(A, B));
  ChainWorkspace ws(seg.model());
  // Gravity-stiffened modes creep slowly under the paper's joint damping: 1e-4 m/s is settled here.
  ASSERT_TRUE(Settle(seg.model(), s, StepOptions{}, ws, 30.0, 1e-4));
  const CableMetrics m = MeasureCable(seg, s, StepResult{});
  EXPECT_LT(m.max_stretch - 1.0, 1e-3);
  EXPECT_GT(m.max_stretch, 1.0 - 1e-3);
  // It sags: the middle hangs below the guides.
  EXPECT_LT(s.p[30].z(), -0.05);
}

TEST(InitialGeometry, CurveHasTheCableLengthAndLeavesAlongGuideAxes) {
  CableProperties p;
  const int n = 30;  // 150 mm between guides 113 mm apart
  const Cable seg = Cable::BetweenGuides(p, n, Vec3::Zero());
  const Pose A{Vec3(0, 0, 0), Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ()))};
  const Pose B{Vec3(0.1, 0.05, 0.02), Quat(Eigen::AngleAxisd(-1.0, Vec3::UnitY()))};
  const auto poses = seg.InitialPoses(A, B);
  // Centre spacing one pitch (half at the guides): chords of an arc-length parametrised curve,
  // within 5% where it bends most.
  EXPECT_NEAR((poses[1].p - A.p).norm(), 0.5 * p.pitch, 0.03 * p.pitch);
  for (int k = 1; k < n; ++k) EXPECT_NEAR((poses[k + 1].p - poses[k].p).norm(), p.pitch, 0.05 * p.pitch) << k;
  EXPECT_NEAR((B.p - poses[n].p).norm(), 0.5 * p.pitch, 0.03 * p.pitch);
  // Leaves A along x_A and arrives at B along x_B.
  EXPECT_GT((poses[1].q * Vec3::UnitX()).dot(A.q * Vec3::UnitX()), 0.99);
  EXPECT_GT((poses[n].q * Vec3::UnitX()).dot(B.q * Vec3::UnitX()), 0.99);
}

// The bulge is used only by a segment too long for a plain Hermite curve between its guides; such
// a segment is laid differently at each bulge_roll, and every other is laid the same to the bit
// at every roll (the start state lays it once, sim/cable_run.cpp). Each curve has its length.
TEST(InitialGeometry, OnlyABulgedCurveDependsOnTheBulgeRoll) {
  CableProperties p;
  const int n = 30;  // 150 mm
  const Cable seg = Cable::BetweenGuides(p, n, Vec3::Zero());
  const Pose A{Vec3(0, 0, 0), Quat::Identity()};
  const Quat qb(Eigen::AngleAxisd(2.0, Vec3::UnitZ()));  // arriving turned: the curve bows
  struct Case {
    const char* what;
    Vec3 b;
    bool bulged;
  };
  // 160 mm apart: straight and stretched; 140 mm: a Hermite curve with shorter tangents; 60 mm:
  // bulged.
  for (const Case& c : {Case{"straight", Vec3(0.16, 0, 0), false}, Case{"short", Vec3(0.14, 0.01, 0), false},
                        Case{"long", Vec3(0.05, 0.03, 0.01), true}}) {
    const Pose B{c.b, qb};
    bool bulged = !c.bulged;
    const auto at0 = seg.InitialPoses({A, B}, {0.0}, &bulged);
    EXPECT_EQ(bulged, c.bulged) << c.what;
    bool bulged2 = !c.bulged;
    const auto at90 = seg.InitialPoses({A, B}, {M_PI / 2}, &bulged2);
    EXPECT_EQ(bulged2, c.bulged) << c.what;
    bool same = true;
    for (int i = 0; i <= n + 1; ++i)
      same = same && std::memcmp(at0[i].p.data(), at90[i].p.data(), 3 * sizeof(double)) == 0 &&
             std::memcmp(at0[i].q.coeffs().data(), at90[i].q.coeffs().data(), 4 * sizeof(double)) == 0;
    EXPECT_EQ(same, !c.bulged) << c.what;
    if (c.b.norm() > n * p.pitch) continue;
    for (const auto* poses : {&at0, &at90}) {
      double length = (poses->at(1).p - A.p).norm() + (B.p - poses->at(n).p).norm();
      for (int k = 1; k < n; ++k) length += (poses->at(k + 1).p - poses->at(k).p).norm();
      EXPECT_NEAR(length, n * p.pitch, 0.01 * n * p.pitch) << c.what;
    }
  }
}

// The initial curve as the plain bisections lay it (cable/cable.cpp's form before the trace went
// in blocks, with the unbulged points formed once and the bisection's steps settled by an
// estimate): the Hermite curve with its bulge traced through 513 samples at every bisection step,
// its pieces summed in order, the arc length compared with the cable length.
namespace plain {

struct Hermite {
  Vec3 p0, p1, t0, t1;
  double k;
  Vec3 n = Vec3::Zero();
  double b = 0.0;
};
constexpr int kSamples = 512;

std::vector<Vec3> Points(const Hermite& h) {
  std::vector<Vec3> x(kSamples + 1);
  for (int i = 0; i <= kSamples; ++i) {
    const double u = static_cast<double>(i) / kSamples;
    const double u2 = u * u, u3 = u2 * u, w = u * (1 - u);
    const double c0 = 2 * u3 - 3 * u2 + 1, c1 = u3 - 2 * u2 + u, c2 = -2 * u3 + 3 * u2, c3 = u3 - u2;
    const double bulge = 64.0 * h.b * w * w * w;
    for (int d = 0; d < 3; ++d)
      x[i][d] = (((c0 * h.p0[d] + c1 * h.k * h.t0[d]) + c2 * h.p1[d]) + c3 * h.k * h.t1[d]) + bulge * h.n[d];
  }
  return x;
}
std::vector<double> Pieces(const std::vector<Vec3>& x) {
  std::vector<double> piece(kSamples);
  for (int i = 0; i < kSamples; ++i) piece[i] = (x[i + 1] - x[i]).norm();
  return piece;
}
double ArcLength(const Hermite& h) {
  double len = 0.0;
  for (double piece : Pieces(Points(h))) len += piece;
  return len;
}
template <class Below>
double Bisect(double lo, double hi, Below below) {
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) return mid;
    (below(mid) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
Quat AlignAxis(const Vec3& a, const Vec3& b) { return Quat::FromTwoVectors(a, b).normalized(); }

// One segment's sub-segment poses between guide poses A and B, s sub-segments of `pitch`;
// `bulged`: whether the curve has a bulge.
std::vector<Pose> Lay(const Pose& A, const Pose& B, int s, double pitch, double bulge_roll, bool* bulged) {
  *bulged = false;
  const double length = s * pitch;
  const Vec3 t0 = A.q * Vec3::UnitX(), t1 = B.q * Vec3::UnitX();
  const double chord = (B.p - A.p).norm();
  std::vector<Vec3> centres(s), tangents(s);
  if (chord >= length * (1.0 - 1e-9)) {
    const Vec3 dir = chord > 0 ? Vec3((B.p - A.p) / chord) : t0;
    for (int k = 0; k < s; ++k) {
      centres[k] = A.p + (B.p - A.p) * ((k + 0.5) / s);
      tangents[k] = dir;
    }
  } else {
    Hermite c{A.p, B.p, t0, t1, chord};
    const Vec3 chord_dir = (B.p - A.p) / std::max(chord, 1e-12);
    Vec3 n = A.q * Vec3::UnitZ() + B.q * Vec3::UnitZ();
    n -= n.dot(chord_dir) * chord_dir;
    if (n.norm() < 1e-6) n = chord_dir.unitOrthogonal();
    c.n = Eigen::AngleAxisd(bulge_roll, chord_dir) * n.normalized();
    if (ArcLength(c) >= length) {
      c.k = Bisect(0.0, chord, [&](double k) {
        c.k = k;
        return ArcLength(c) < length;
      });
    } else {
      *bulged = true;
      c.b = Bisect(0.0, length, [&](double b) {
        c.b = b;
        return ArcLength(c) < length;
      });
    }
    const std::vector<Vec3> x = Points(c);
    const std::vector<double> piece = Pieces(x);
    std::vector<double> s_tab(kSamples + 1, 0.0);
    for (int i = 1; i <= kSamples; ++i) s_tab[i] = s_tab[i - 1] + piece[i - 1];
    const double scale = s_tab.back() / length;
    auto point_at = [&](double arc) {
      arc *= scale;
      const auto it = std::lower_bound(s_tab.begin(), s_tab.end(), arc);
      const int i = std::clamp(static_cast<int>(it - s_tab.begin()), 1, kSamples);
      const double f = (arc - s_tab[i - 1]) / std::max(s_tab[i] - s_tab[i - 1], 1e-300);
      return Vec3(x[i - 1] + f * (x[i] - x[i - 1]));
    };
    for (int k = 0; k < s; ++k) {
      const Vec3 a = point_at(k * pitch), b = point_at((k + 1) * pitch);
      centres[k] = point_at((k + 0.5) * pitch);
      const Vec3 d = b - a;
      tangents[k] = d.norm() > 0 ? Vec3(d.normalized()) : t0;
    }
  }
  Quat f = A.q;
  Vec3 t_prev = t0;
  std::vector<Quat> frames(s);
  for (int k = 0; k < s; ++k) {
    f = (AlignAxis(t_prev, tangents[k]) * f).normalized();
    frames[k] = f;
    t_prev = tangents[k];
  }
  const Quat f_end = (AlignAxis(t_prev, t1) * f).normalized();
  const Quat mismatch = f_end.conjugate() * B.q;
  const double roll = 2.0 * std::atan2(mismatch.vec().x(), mismatch.w());
  std::vector<Pose> out(s);
  for (int k = 0; k < s; ++k) {
    const double frac = (k + 0.5) / s;
    out[k] = Pose{centres[k], (frames[k] * Quat(Eigen::AngleAxisd(frac * roll, Vec3::UnitX()))).normalized()};
  }
  return out;
}

}  // namespace plain

// Cable::InitialPoses against the plain bisections above, bit for bit, with each build of the
// trace this CPU runs (engine/stages.h): guides at random poses 0.2 to 1.3 cable lengths apart
// (straight and stretched, shorter tangents, bulged), at four bulge rolls, 2 to 90 sub-segments;
// and whether the curve bulged, also for a NaN guide position and a NaN roll.
TEST(InitialGeometry, CurveIsThePlainBisectionsBitForBit) {
  CableProperties p;
  uint64_t x = 777;
  auto uniform = [&x] {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
  };
  auto rotation = [&] {
    const Vec3 axis = Vec3(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalized();
    return Quat(Eigen::AngleAxisd(3.0 * uniform(), axis));
  };
  std::vector<int> builds{0};
  if (internal::Avx2KernelsAvailable()) builds.push_back(1);
  for (int build : builds) {
    internal::ForceKernelBuild(build);
    x = 777;  // the same cases for each build
    int bulged_cases = 0, tangent_cases = 0, straight_cases = 0;
    for (int c = 0; c < 64; ++c) {
      const int n = 2 + static_cast<int>(uniform() * 89);
      const Cable seg = Cable::BetweenGuides(p, n, Vec3::Zero());
      const double length = n * p.pitch;
      Pose A{Vec3(uniform(), uniform(), uniform()) - Vec3::Constant(0.5), rotation()};
      const Vec3 dir = Vec3(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalized();
      const Pose B{A.p + (0.2 + 1.1 * uniform()) * length * dir, rotation()};
      const bool nan_case = c >= 60;  // the last four: a NaN position, then a NaN roll
      if (c == 60 || c == 61) A.p.y() = std::nan("");
      for (double roll : {0.0, 0.8, 2.4, c >= 62 ? std::nan("") : -1.7}) {
        bool bulged = false, plain_bulged = false;
        const std::vector<Pose> got = seg.InitialPoses({A, B}, {roll}, &bulged);
        const std::vector<Pose> want = plain::Lay(A, B, n, p.pitch, roll, &plain_bulged);
        const std::string where = "build " + std::to_string(build) + ", case " + std::to_string(c) + ", roll " +
                                  std::to_string(roll);
        ASSERT_EQ(bulged, plain_bulged) << where;
        if (nan_case) continue;
        const double chord = (B.p - A.p).norm();
        (chord >= length * (1.0 - 1e-9) ? straight_cases : bulged ? bulged_cases : tangent_cases) += 1;
        for (int k = 0; k < n; ++k) {
          const Pose& g = got[seg.BodyOf(k)];
          ASSERT_EQ(std::memcmp(g.p.data(), want[k].p.data(), 3 * sizeof(double)), 0)
              << where << ", sub-segment " << k << ": " << g.p.transpose() << " vs " << want[k].p.transpose();
          ASSERT_EQ(std::memcmp(g.q.coeffs().data(), want[k].q.coeffs().data(), 4 * sizeof(double)), 0)
              << where << ", sub-segment " << k;
        }
      }
    }
    EXPECT_GT(bulged_cases, 20) << "build " << build;
    EXPECT_GT(tangent_cases, 10) << "build " << build;
    EXPECT_GT(straight_cases, 20) << "build " << build;
  }
  internal::ForceKernelBuild(-1);
}

TEST(Metrics, CurvatureRadiusOfACircularArc) {
  CableProperties p;
  const int n = 10;
  const Cable seg = Cable::Cantilever(p, n, Vec3::Zero());
  const double radius = 0.05;
  // Bodies on a circle of radius R in the x-z plane: each turns by pitch / R.
  std::vector<Pose> poses(n + 1);
  for (int k = 0; k < n; ++k) {
    const double a = (k + 0.5) * p.pitch / radius;
    poses[k + 1] = Pose{Vec3(radius * std::sin(a), 0, radius * (1 - std::cos(a))),
                        Quat(Eigen::AngleAxisd(-a, Vec3::UnitY()))};
  }
  const ChainState s = ChainState::AtRest(poses);
  for (int j = 1; j < n; ++j) EXPECT_NEAR(JointCurvatureRadius(seg, s, j), radius, 1e-9) << j;
  // The clamp joint lumps half a pitch and turns by half the angle: the same radius.
  EXPECT_NEAR(JointCurvatureRadius(seg, s, 0), radius, 1e-9);
}

// MeasureCable takes the atan2 only at the joints that can hold the least radius: its value and
// joint must be a plain loop's over JointCurvatureRadius (the first joint at the least; joint 0
// when every joint is straight; a NaN at joint 0 kept), bit for bit, on random shapes, shapes
// with many joints at the same bend (ties), bends past 90 degrees, straight runs, NaNs, and
// shapes whose least radius is not at the least bound L cos / sin (the last joint lumps half a
// pitch: bent a little more than half as much as the others, its radius is the least and its
// bound is not; a cut below the radius of the joint of least bound would skip it).
TEST(Metrics, LeastCurvatureIsThePlainLoopsBitForBit) {
  CableProperties p;
  const int n = 40;
  const Cable seg = Cable::BetweenGuides(p, n, Vec3::Zero());
  const int nj = seg.model().num_joints();
  uint64_t x = 12345;
  auto uniform = [&x] {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
  };
  int tied = 0;  // cases with two or more joints at the least radius
  for (int c = 0; c < 700; ++c) {
    ChainState s = ChainState::AtRest(seg.StraightPoses(Pose{}));
    const int kind = c % 7;
    // 0: random small bends; 1: one shared bend at every joint (ties); 2: random large bends,
    // some past 90 degrees; 3: straight but for one joint; 4: straight; 5: a NaN at some body;
    // 6: the least radius at the last joint, not at its least bound.
    const double shared = 0.3 * uniform();
    const double even = 0.1 + 0.3 * uniform();
    const int bent = static_cast<int>(uniform() * (n + 2));
    Quat q = Quat::Identity();
    for (int b = 0; b < seg.model().num_bodies(); ++b) {
      double angle = 0.0;
      if (kind == 0) angle = 0.2 * uniform();
      if (kind == 1) angle = shared;
      if (kind == 2) angle = 2.5 * uniform();
      if (kind == 3 && b == bent) angle = 0.1 + uniform();
      if (kind == 6) angle = b == 0 ? 0.0 : b == 1 ? 0.25 * even : b == n + 1 ? 0.501 * even : even;
      const Vec3 axis = Vec3(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalized();
      q = (q * Quat(Eigen::AngleAxisd(angle, kind == 1 || kind == 6 ? Vec3::UnitY() : axis))).normalized();
      s.q[b] = q;
    }
    if (kind == 5) s.q[bent % seg.model().num_bodies()].coeffs()[c % 4] = std::nan("");
    double least = 0.0;
    int joint = -1;
    for (int j = 0; j < nj; ++j) {
      const double r = JointCurvatureRadius(seg, s, j);
      if (r < least || joint < 0) {
        least = r;
        joint = j;
      }
    }
    const CableMetrics m = MeasureCable(seg, s, StepResult{});
    ASSERT_EQ(m.min_curvature_joint, joint) << "case " << c;
    ASSERT_EQ(std::memcmp(&m.min_curvature_radius, &least, sizeof least), 0)
        << "case " << c << ": " << m.min_curvature_radius << " vs " << least;
    int at_least = 0;
    for (int j = 0; j < nj; ++j) at_least += JointCurvatureRadius(seg, s, j) == least;
    tied += at_least > 1;
    if (kind == 6) {
      EXPECT_EQ(joint, nj - 1) << "case " << c;
    }
  }
  EXPECT_GT(tied, 10);
}

TEST(Metrics, StretchRateOfUniformlyScaledChain) {
  CableProperties p;
  const Cable seg = Cable::Cantilever(p, 8, Vec3::Zero());
  auto poses = seg.StraightPoses(Pose{});
  for (auto& x : poses) x.p *= 1.03;
  const ChainState s = ChainState::AtRest(poses);
  for (int j = 0; j < 8; ++j) EXPECT_NEAR(JointStretch(seg, s, j), 1.03, 1e-12);
}

TEST(BadInput, FewerThanTwoSubSegmentsNamed) {
  try {
    Cable::BetweenGuides(CableProperties{}, 1, Vec3::Zero());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sub_segments = 1"), std::string::npos) << e.what();
  }
}

TEST(BadInput, NonPositiveOrNaNPropertiesNamed) {
  CableProperties p;
  p.mass_per_length = -1.0;
  try {
    p.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mass_per_length [kg/m] = -1"), std::string::npos);
  }
  p = CableProperties{};
  p.stiffness_bend = std::nan("");
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = CableProperties{};
  p.pitch = 0.0;
  EXPECT_THROW(Cable::Cantilever(p, 4, Vec3::Zero()), std::invalid_argument);
}

}  // namespace
}  // namespace cablepath
