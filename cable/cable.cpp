#include "cable/cable.h"

#include "engine/stages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cablepath {
namespace {

// A sub-segment as a rigid body: mass of one pitch, inertia of a solid cylinder of the cable's
// diameter and one pitch long (the pitch's mass, gap included, is lumped in the body).
BodySpec SubSegmentBody(const CableProperties& p) {
  BodySpec b;
  b.mass = p.mass_per_length * p.pitch;
  const double r = 0.5 * p.diameter;
  const double l = p.pitch;
  b.inertia = Vec3(0.5 * b.mass * r * r, b.mass * (3 * r * r + l * l) / 12.0, b.mass * (3 * r * r + l * l) / 12.0);
  return b;
}

// Joint springs of Eq. 1; `factor` = 2 for a joint at a clamp face (it lumps half a pitch).
JointSpec CableJoint(const CableProperties& p, double factor, const Vec3& anchor_a, const Vec3& anchor_b) {
  JointSpec j;
  j.anchor_a = anchor_a;
  j.anchor_b = anchor_b;
  j.stiffness << p.stiffness_xyz, p.stiffness_xyz, p.stiffness_xyz, p.stiffness_twist, p.stiffness_bend,
      p.stiffness_bend;
  j.damping << p.damping_xyz, p.damping_xyz, p.damping_xyz, p.damping_rot, p.damping_rot, p.damping_rot;
  j.stiffness *= factor;
  j.damping *= factor;
  return j;
}

void CheckCount(int s) {
  if (s < 2)
    throw std::invalid_argument("invalid sub_segments = " + std::to_string(s) + " (a cable segment needs at least 2)");
}

// Cubic Hermite curve from p0 (tangent t0) to p1 (tangent t1), tangents scaled by k, plus a bulge
// 64 b u^3 (1 - u)^3 along n (zero slope and curvature at both ends, so the curve still leaves
// along t0 and t1 without a kink at the guides):
//   x(u) = (2u^3 - 3u^2 + 1) p0 + (u^3 - 2u^2 + u) k t0 + (-2u^3 + 3u^2) p1 + (u^3 - u^2) k t1
//          + 64 b w^3 n,  w = u (1 - u),
// evaluated only at the samples u = i / kCurveSamples (Trace).
struct Hermite {
  Vec3 p0, p1, t0, t1;
  double k;
  Vec3 n = Vec3::Zero();
  double b = 0.0;
};

constexpr int kCurveSamples = 512;

// The curve's coefficients of u at each sample, formed once (each an array over the samples):
// the bisections below trace the curve through the same samples some 60 times per segment.
struct Samples {
  std::array<double, kCurveSamples + 1> c0, c1, c2, c3, w;
  Samples() {
    for (int i = 0; i <= kCurveSamples; ++i) {
      const double u = static_cast<double>(i) / kCurveSamples;
      const double u2 = u * u, u3 = u2 * u;
      c0[i] = 2 * u3 - 3 * u2 + 1;
      c1[i] = u3 - 2 * u2 + u;
      c2[i] = -2 * u3 + 3 * u2;
      c3[i] = u3 - u2;
      w[i] = u * (1 - u);
    }
  }
};
const Samples& CurveSamples() {
  static const Samples samples;
  return samples;
}

// The curve through its samples: the points x[d][i] (each coordinate's terms left to right, as
// Eigen evaluates the Hermite form's vector expression) and the pieces' lengths |x_{i+1} - x_i|
// (Eigen's norm: its order of the squared terms, then the square root).
struct Trace {
  alignas(32) double x[3][kCurveSamples + 1];
  alignas(32) double piece[kCurveSamples];
  Vec3 Point(int i) const { return Vec3(x[0][i], x[1][i], x[2][i]); }
};

// The curve's points without its bulge, (((c0 p0 + c1 k t0) + c2 p1) + c3 k t1) at each sample:
// what the bulge's bisection keeps while it varies b.
struct Unbulged {
  alignas(32) double x[3][kCurveSamples + 1];
};

// Coordinate d of h's point at sample i without its bulge: the Hermite form's terms left to right.
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline double
UnbulgedPoint(const Samples& s, const Hermite& h, int d, int i) {
  return ((s.c0[i] * h.p0[d] + s.c1[i] * h.k * h.t0[d]) + s.c2[i] * h.p1[d]) + s.c3[i] * h.k * h.t1[d];
}

// Traces h into t and returns the polyline's length. With `unbulged` (h's curve without its
// bulge, Unbulged) only the bulge term is added to each point, the last of the sums of a point's
// coordinate, so the points are the same. The samples go in blocks: each block's points and pieces
// (loops the compiler runs several samples at a time), then its pieces added to the length. With
// `in_order` the pieces are summed in order (the length), a chain of dependent additions that the
// processor overlaps with the next block's points and square roots; else in four partial sums
// (ShorterThan's estimate).
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline double
TraceCurve(const Hermite& h, const Unbulged* unbulged, Trace& t, bool in_order) {
  constexpr int kBlock = 64;
  static_assert(kCurveSamples % kBlock == 0 && kBlock % 4 == 0);
  const Samples& s = CurveSamples();
  const double b64 = 64.0 * h.b;
  double len = 0.0;
  double part[4] = {0.0, 0.0, 0.0, 0.0};
  for (int first = 0; first < kCurveSamples; first += kBlock) {
    // Points first + 1 .. first + kBlock (and point 0 with the first block), pieces first ..
    // first + kBlock - 1.
    const int lo = first == 0 ? 0 : first + 1, hi = first + kBlock;
    for (int d = 0; d < 3; ++d) {
      const double nd = h.n[d];
      double* x = t.x[d];
      if (unbulged != nullptr) {
        const double* u = unbulged->x[d];
        for (int i = lo; i <= hi; ++i) x[i] = u[i] + (b64 * s.w[i] * s.w[i] * s.w[i]) * nd;
      } else {
        for (int i = lo; i <= hi; ++i) x[i] = UnbulgedPoint(s, h, d, i) + (b64 * s.w[i] * s.w[i] * s.w[i]) * nd;
      }
    }
    for (int i = first; i < hi; ++i) {
      const double dx = t.x[0][i + 1] - t.x[0][i], dy = t.x[1][i + 1] - t.x[1][i], dz = t.x[2][i + 1] - t.x[2][i];
      t.piece[i] = std::sqrt(EigenSum3(dx * dx, dy * dy, dz * dz));
    }
    if (in_order) {
      for (int i = first; i < hi; ++i) len += t.piece[i];
    } else {
      for (int i = first; i < hi; i += 4)
        for (int k = 0; k < 4; ++k) part[k] += t.piece[i + k];
    }
  }
  return in_order ? len : (part[0] + part[1]) + (part[2] + part[3]);
}

// TraceCurve built for the baseline and for AVX2 (the same operations on every sample, so the
// same bits), chosen as the step's kernels are (engine/stages.h).
#if defined(__GNUC__)
__attribute__((flatten))
#endif
double
TraceBaseline(const Hermite& h, const Unbulged* unbulged, Trace& t, bool in_order) {
  return TraceCurve(h, unbulged, t, in_order);
}
#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((flatten, target("avx2"))) double TraceAvx2(const Hermite& h, const Unbulged* unbulged, Trace& t,
                                                          bool in_order) {
  return TraceCurve(h, unbulged, t, in_order);
}
#endif
double Traced(const Hermite& h, const Unbulged* unbulged, Trace& t, bool in_order = true) {
#if defined(__GNUC__) && defined(__x86_64__)
  if (internal::UseAvx2Kernels()) return TraceAvx2(h, unbulged, t, in_order);
#endif
  return TraceBaseline(h, unbulged, t, in_order);
}

// Whether h's polyline length (Traced's, its pieces summed in order) is below `length`, decided
// from the four partial sums where they settle it. Both sums add the same 512 non-negative
// pieces; each is within gamma_511 ~ 5.7e-14 of their exact sum S (Higham, "Accuracy and
// Stability of Numerical Algorithms", 2nd ed., Sec. 4.2), so they differ by less than 1.2e-13 S,
// well inside the margin 1e-12 of the estimate: outside it the ordered sum is on the estimate's
// side of `length`. Inside it, or for a NaN or infinite sum, the pieces are summed in order.
// The bisections' first forty-odd steps are settled by the estimate.
bool ShorterThan(const Hermite& h, const Unbulged* unbulged, Trace& t, double length) {
  const double estimate = Traced(h, unbulged, t, false);
  const double margin = 1e-12 * estimate;
  if (estimate + margin < length) return true;
  if (estimate - margin > length) return false;
  double len = 0.0;
  for (int i = 0; i < kCurveSamples; ++i) len += t.piece[i];
  return len < length;
}

// h's points without its bulge.
void Unbulge(const Hermite& h, Unbulged& u) {
  const Samples& s = CurveSamples();
  for (int d = 0; d < 3; ++d)
    for (int i = 0; i <= kCurveSamples; ++i) u.x[d][i] = UnbulgedPoint(s, h, d, i);
}

// 60 bisection steps on [lo, hi]: the midpoint replaces lo where `below` holds there, else hi;
// the result is the last interval's midpoint. Once the midpoint is lo or hi itself (the two are
// neighbouring doubles) every later step leaves it so, whatever `below` says, and the result is
// that midpoint: the steps stop there, with the same result.
template <class Below>
double Bisect(double lo, double hi, Below below) {
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) return mid;
    (below(mid) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Minimal rotation taking unit vector a to unit vector b.
Quat AlignAxis(const Vec3& a, const Vec3& b) { return Quat::FromTwoVectors(a, b).normalized(); }

// Condition 3's radius at a joint: lumped length / turning angle, from the sine and cosine of the
// angle between its bodies' x-axes (|ta x tb|, ta . tb); +infinity for a straight joint.
double CurvatureRadius(double lumped_length, double sn, double cs) {
  const double angle = std::atan2(sn, cs);
  if (angle <= 0.0) return std::numeric_limits<double>::infinity();
  return lumped_length / angle;
}

}  // namespace

Cable::Cable(const CableProperties& props, std::vector<int> sizes, ChainModel model, std::vector<double> rest,
             std::vector<double> lumped, std::vector<int> sub_body, std::vector<int> guide_body)
    : props_(props),
      segment_sizes_(std::move(sizes)),
      model_(std::move(model)),
      sub_body_(std::move(sub_body)),
      guide_body_(std::move(guide_body)),
      rest_distance_(std::move(rest)),
      lumped_length_(std::move(lumped)) {}

Cable Cable::BetweenGuides(const CableProperties& p, int s, const Vec3& gravity) {
  return ThroughGuides(p, {s}, gravity);
}

Cable Cable::ThroughGuides(const CableProperties& p, const std::vector<int>& sizes, const Vec3& gravity) {
  p.Validate();
  if (sizes.empty()) throw std::invalid_argument("invalid cable: no segments");
  for (int s : sizes) CheckCount(s);
  const double h = p.pitch;
  const Vec3 half(0.5 * h, 0, 0);
  std::vector<BodySpec> bodies;
  std::vector<JointSpec> joints;
  std::vector<double> rest, lumped;
  std::vector<int> sub_body, guide_body;
  BodySpec guide;
  guide.kinematic = true;
  guide_body.push_back(0);
  bodies.push_back(guide);
  for (int s : sizes) {
    // Clamp joint at the segment's first guide, internal joints, clamp joint at its last guide.
    joints.push_back(CableJoint(p, 2.0, Vec3::Zero(), -half));
    rest.push_back(0.5 * h);
    lumped.push_back(0.5 * h);
    for (int k = 0; k < s; ++k) {
      sub_body.push_back(static_cast<int>(bodies.size()));
      bodies.push_back(SubSegmentBody(p));
      if (k + 1 < s) {
        joints.push_back(CableJoint(p, 1.0, half, -half));
        rest.push_back(h);
        lumped.push_back(h);
      }
    }
    joints.push_back(CableJoint(p, 2.0, half, Vec3::Zero()));
    rest.push_back(0.5 * h);
    lumped.push_back(0.5 * h);
    guide_body.push_back(static_cast<int>(bodies.size()));
    bodies.push_back(guide);
  }
  return Cable(p, sizes, ChainModel(bodies, joints, gravity), rest, lumped, sub_body, guide_body);
}

Cable Cable::Cantilever(const CableProperties& p, int s, const Vec3& gravity, const Vec3& tip_force,
                        const Vec3& tip_torque) {
  p.Validate();
  CheckCount(s);
  if (!tip_force.allFinite() || !tip_torque.allFinite())
    throw std::invalid_argument("invalid tip load: non-finite force or torque");
  const double h = p.pitch;
  std::vector<BodySpec> bodies;
  BodySpec clamp;
  clamp.kinematic = true;
  bodies.push_back(clamp);
  std::vector<int> sub_body;
  for (int k = 0; k < s; ++k) {
    sub_body.push_back(k + 1);
    bodies.push_back(SubSegmentBody(p));
  }
  bodies.back().force = tip_force;
  bodies.back().force_point = Vec3(0.5 * h, 0, 0);  // at the free end
  bodies.back().torque = tip_torque;
  std::vector<JointSpec> joints;
  std::vector<double> rest, lumped;
  const Vec3 half(0.5 * h, 0, 0);
  joints.push_back(CableJoint(p, 2.0, Vec3::Zero(), -half));
  rest.push_back(0.5 * h);
  lumped.push_back(0.5 * h);
  for (int k = 0; k + 1 < s; ++k) {
    joints.push_back(CableJoint(p, 1.0, half, -half));
    rest.push_back(h);
    lumped.push_back(h);
  }
  return Cable(p, {s}, ChainModel(bodies, joints, gravity), rest, lumped, sub_body, {0});
}

std::vector<Pose> Cable::StraightPoses(const Pose& X_WC) const {
  std::vector<Pose> poses(model_.num_bodies());
  poses[0] = X_WC;
  for (int k = 0; k < sub_segments(); ++k)
    poses[sub_body_[k]] = Pose{X_WC * Vec3((k + 0.5) * props_.pitch, 0, 0), X_WC.q};
  return poses;
}

std::vector<Pose> Cable::InitialPoses(const std::vector<Pose>& X_WG, const std::vector<double>& bulge_roll,
                                      bool* bulged) const {
  if (static_cast<int>(X_WG.size()) != num_guides())
    throw std::invalid_argument("invalid guide poses: " + std::to_string(X_WG.size()) + " given, cable has " +
                                std::to_string(num_guides()) + " guides");
  std::vector<Pose> poses(model_.num_bodies());
  for (int g = 0; g < num_guides(); ++g) poses[guide_body_[g]] = X_WG[g];
  if (!bulge_roll.empty() && static_cast<int>(bulge_roll.size()) != num_segments())
    throw std::invalid_argument("invalid bulge_roll: " + std::to_string(bulge_roll.size()) + " given, cable has " +
                                std::to_string(num_segments()) + " segments");
  bool any = false;
  for (int m = 0; m < num_segments(); ++m)
    any = LaySegment(X_WG[m], X_WG[m + 1], segment_sizes_[m], bulge_roll.empty() ? 0.0 : bulge_roll[m],
                     &poses[guide_body_[m] + 1]) ||
          any;
  if (bulged != nullptr) *bulged = any;
  return poses;
}

bool Cable::LaySegment(const Pose& X_WA, const Pose& X_WB, int s, double bulge_roll, Pose* out) const {
  const double h = props_.pitch;
  const double length = s * h;
  const Vec3 t0 = X_WA.q * Vec3::UnitX();
  const Vec3 t1 = X_WB.q * Vec3::UnitX();
  const double chord = (X_WB.p - X_WA.p).norm();
  std::vector<Vec3> centres(s);
  std::vector<Vec3> tangents(s);
  bool bulged = false;
  if (chord >= length * (1.0 - 1e-9)) {
    // Too short to reach: straight and stretched between the guides.
    const Vec3 dir = chord > 0 ? Vec3((X_WB.p - X_WA.p) / chord) : t0;
    for (int k = 0; k < s; ++k) {
      centres[k] = X_WA.p + (X_WB.p - X_WA.p) * ((k + 0.5) / s);
      tangents[k] = dir;
    }
  } else {
    // Tangent scale k = chord; then either the tangent scale (shorter cables) or the bulge along
    // the guides' mean z-axis (their outward normal, away from the surface they sit on) is found
    // by bisection so that the curve's arc length equals the cable length.
    Hermite c{X_WA.p, X_WB.p, t0, t1, chord};
    const Vec3 chord_dir = (X_WB.p - X_WA.p) / std::max(chord, 1e-12);
    Vec3 n = X_WA.q * Vec3::UnitZ() + X_WB.q * Vec3::UnitZ();
    n -= n.dot(chord_dir) * chord_dir;
    if (n.norm() < 1e-6) n = chord_dir.unitOrthogonal();
    c.n = Eigen::AngleAxisd(bulge_roll, chord_dir) * n.normalized();
    // The traces, with the unbulged points (the same at every b) formed once for the bulge.
    Trace trace;
    Unbulged unbulged;
    const Unbulged* fixed = nullptr;
    // (The ordered sum here: a NaN length takes the bulge, as it always did.)
    if (Traced(c, nullptr, trace) >= length) {
      c.k = Bisect(0.0, chord, [&](double k) {
        c.k = k;
        return ShorterThan(c, nullptr, trace, length);
      });
    } else {
      bulged = true;
      Unbulge(c, unbulged);
      fixed = &unbulged;
      c.b = Bisect(0.0, length, [&](double b) {
        c.b = b;
        return ShorterThan(c, fixed, trace, length);
      });
    }
    // Cumulative arc length table, then sub-segment centres at arc length (k + 1/2) h.
    std::vector<double> s_tab(kCurveSamples + 1, 0.0);
    Traced(c, fixed, trace);
    for (int i = 1; i <= kCurveSamples; ++i) s_tab[i] = s_tab[i - 1] + trace.piece[i - 1];
    const double scale = s_tab.back() / length;
    auto point_at = [&](double arc) {
      arc *= scale;
      const auto it = std::lower_bound(s_tab.begin(), s_tab.end(), arc);
      const int i = std::clamp(static_cast<int>(it - s_tab.begin()), 1, kCurveSamples);
      const double f = (arc - s_tab[i - 1]) / std::max(s_tab[i] - s_tab[i - 1], 1e-300);
      const Vec3 a = trace.Point(i - 1);
      return Vec3(a + f * (trace.Point(i) - a));
    };
    for (int k = 0; k < s; ++k) {
      const Vec3 a = point_at(k * h), b = point_at((k + 1) * h);
      centres[k] = point_at((k + 0.5) * h);
      const Vec3 d = b - a;
      tangents[k] = d.norm() > 0 ? Vec3(d.normalized()) : t0;
    }
  }
  // Frames: parallel transport of guide A's frame along the tangents, then the remaining roll
  // about the cable axis (to meet guide B's frame) spread evenly along the segment.
  Quat f = X_WA.q;
  Vec3 t_prev = t0;
  std::vector<Quat> frames(s);
  for (int k = 0; k < s; ++k) {
    f = (AlignAxis(t_prev, tangents[k]) * f).normalized();
    frames[k] = f;
    t_prev = tangents[k];
  }
  const Quat f_end = (AlignAxis(t_prev, t1) * f).normalized();
  const Quat mismatch = f_end.conjugate() * X_WB.q;  // about x, in the end frame
  const double roll = 2.0 * std::atan2(mismatch.vec().x(), mismatch.w());
  for (int k = 0; k < s; ++k) {
    const double frac = (k + 0.5) / s;
    out[k] = Pose{centres[k], (frames[k] * Quat(Eigen::AngleAxisd(frac * roll, Vec3::UnitX()))).normalized()};
  }
  return bulged;
}

double JointStretch(const Cable& seg, const ChainState& s, int j) {
  return (s.p[j + 1] - s.p[j]).norm() / seg.joint_rest_distance(j);
}

double JointCurvatureRadius(const Cable& seg, const ChainState& s, int j) {
  const Vec3 ta = s.q[j] * Vec3::UnitX();
  const Vec3 tb = s.q[j + 1] * Vec3::UnitX();
  return CurvatureRadius(seg.joint_lumped_length(j), ta.cross(tb).norm(), ta.dot(tb));
}

namespace {

// The tightest bend into m: JointCurvatureRadius's least value and the first joint holding it
// (joint 0 where every joint is straight), with the angle's atan2 taken only at the joints that
// can hold it. At a joint with cos = ta . tb > 0 and sin = |ta x tb| the angle is at most
// tan = sin / cos, so the radius is at least L cos / sin. A joint whose bound is above the radius
// of some joint k by more than 1e-12 (far above the roundings of the bound, the atan2 and the
// division) has a radius above k's: it is neither the least nor the first at the least, and is
// skipped. k is the joint of least bound, the likeliest to hold the least radius. Joint 0 is
// never skipped, so that the comparisons run as in a plain loop over all joints (a NaN at joint 0
// stays, as there). Each body's x-axis is formed once.
void LeastCurvature(const Cable& seg, const ChainState& s, CableMetrics& m) {
  m.min_curvature_radius = std::numeric_limits<double>::infinity();
  const int nj = seg.model().num_joints();
  if (nj == 0) return;
  thread_local std::vector<double> sin_cos;
  sin_cos.resize(2 * static_cast<size_t>(nj));
  Vec3 ta = s.q[0] * Vec3::UnitX();
  int k = 0;
  double k_bound = std::numeric_limits<double>::infinity();
  for (int j = 0; j < nj; ++j) {
    const Vec3 tb = s.q[j + 1] * Vec3::UnitX();
    const double sn = ta.cross(tb).norm(), cs = ta.dot(tb);
    sin_cos[2 * j] = sn;
    sin_cos[2 * j + 1] = cs;
    const double bound = cs > 0.0 ? seg.joint_lumped_length(j) * cs / sn : 0.0;
    if (bound < k_bound) {
      k_bound = bound;
      k = j;
    }
    ta = tb;
  }
  // JointCurvatureRadius from the same sine and cosine.
  auto radius = [&](int j) { return CurvatureRadius(seg.joint_lumped_length(j), sin_cos[2 * j], sin_cos[2 * j + 1]); };
  const double r_k = radius(k);
  const double cut = r_k * (1.0 + 1e-12);  // infinite or NaN: nothing is skipped
  for (int j = 0; j < nj; ++j) {
    const double sn = sin_cos[2 * j], cs = sin_cos[2 * j + 1];
    if (j != 0 && j != k && cs > 0.0 && seg.joint_lumped_length(j) * cs > cut * sn) continue;
    const double r = j == k ? r_k : radius(j);
    if (r < m.min_curvature_radius || m.min_curvature_joint < 0) {
      m.min_curvature_radius = r;
      m.min_curvature_joint = j;
    }
  }
}

}  // namespace

CableMetrics MeasureCable(const Cable& seg, const ChainState& s, const StepResult& last_step) {
  CableMetrics m;
  const int nj = seg.model().num_joints();
  for (int j = 0; j < nj; ++j) {
    const double st = JointStretch(seg, s, j);
    if (st > m.max_stretch || m.max_stretch_joint < 0) {
      m.max_stretch = st;
      m.max_stretch_joint = j;
    }
  }
  LeastCurvature(seg, s, m);
  const int nb = seg.model().num_bodies();
  const int given = static_cast<int>(last_step.impulse.size());
  if (given != 0 && given != nb)
    throw std::invalid_argument("MeasureCable: step result of " + std::to_string(given) + " bodies for a cable of " +
                                std::to_string(nb));
  for (int k = 0; k < seg.sub_segments(); ++k) {
    const double imp = given == 0 ? 0.0 : last_step.impulse[seg.BodyOf(k)];
    if (imp > m.max_impulse || m.max_impulse_sub_segment < 0) {
      m.max_impulse = imp;
      m.max_impulse_sub_segment = k;
    }
  }
  return m;
}

}  // namespace cablepath
