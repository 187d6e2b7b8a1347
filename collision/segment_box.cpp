#include "collision/segment_box.h"

#include <algorithm>
#include <cmath>

namespace cablepath {
namespace {

Vec3 ClampToBox(const Vec3& p, const Vec3& half) { return p.cwiseMax(-half).cwiseMin(half); }

double SquaredDistance(const Vec3& p, const Vec3& half) { return (p - ClampToBox(p, half)).squaredNorm(); }

}  // namespace

SegmentBoxResult SegmentBoxDistance(const Vec3& a, const Vec3& b, const Vec3& half) {
  const Vec3 d = b - a;
  // Breakpoints: where a coordinate of s(t) crosses -half or +half, inside (0, 1).
  double ts[14];
  int n = 0;
  ts[n++] = 0.0;
  ts[n++] = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) continue;
    for (double plane : {-half[i], half[i]}) {
      const double t = (plane - a[i]) / d[i];
      if (t > 0.0 && t < 1.0) ts[n++] = t;
    }
  }
  // Insertion sort of the n <= 8 breakpoints (std::sort here makes GCC 12 warn, -Warray-bounds,
  // about its unreachable branch for more than 16 elements).
  for (int i = 1; i < n; ++i)
    for (int k = i; k > 0 && ts[k] < ts[k - 1]; --k) std::swap(ts[k], ts[k - 1]);
  double best_t = 0.0, best = SquaredDistance(a, half);
  for (int k = 0; k + 1 < n; ++k) {
    const double t0 = ts[k], t1 = ts[k + 1];
    if (t1 <= t0) continue;
    // On (t0, t1) each coordinate is below, inside or above the box: f(t) = sum over the outside
    // coordinates of (a_i + t d_i - face_i)^2, a quadratic c2 t^2 + c1 t + c0.
    const Vec3 mid = a + 0.5 * (t0 + t1) * d;
    double c2 = 0.0, c1 = 0.0;
    for (int i = 0; i < 3; ++i) {
      double face;
      if (mid[i] > half[i])
        face = half[i];
      else if (mid[i] < -half[i])
        face = -half[i];
      else
        continue;
      const double e = a[i] - face;
      c2 += d[i] * d[i];
      c1 += 2.0 * e * d[i];
    }
    double t = t1;
    if (c2 > 0.0) t = std::clamp(-c1 / (2.0 * c2), t0, t1);
    for (double cand : {t0, t, t1}) {
      const double f = SquaredDistance(a + cand * d, half);
      if (f < best) {
        best = f;
        best_t = cand;
      }
    }
  }
  SegmentBoxResult r;
  r.on_segment = a + best_t * d;
  r.on_box = ClampToBox(r.on_segment, half);
  r.distance = std::sqrt(best);
  return r;
}

namespace {

// Nearest point of the solid cylinder (radius r, |z| <= hz) to p.
Vec3 ClampToCylinder(const Vec3& p, double r, double hz) {
  Vec3 q = p;
  const double rho = std::hypot(p.x(), p.y());
  if (rho > r) {
    q.x() *= r / rho;
    q.y() *= r / rho;
  }
  q.z() = std::clamp(p.z(), -hz, hz);
  return q;
}

}  // namespace

SegmentBoxResult SegmentCylinderDistance(const Vec3& a, const Vec3& b, double r, double hz) {
  const Vec3 d = b - a;
  auto f = [&](double t) {
    const Vec3 p = a + t * d;
    return (p - ClampToCylinder(p, r, hz)).squaredNorm();
  };
  // Golden-section search on the convex f over [0, 1].
  constexpr double kInvPhi = 0.6180339887498949;
  double lo = 0.0, hi = 1.0;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  while (hi - lo > 1e-9) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kInvPhi * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kInvPhi * (hi - lo);
      f2 = f(x2);
    }
  }
  double t = 0.5 * (lo + hi);
  double best = f(t);
  for (double end : {0.0, 1.0}) {
    const double fe = f(end);
    if (fe <= best) {  // an end as near as the search's point is taken: the end itself
      best = fe;
      t = end;
    }
  }
  SegmentBoxResult out;
  out.on_segment = a + t * d;
  out.on_box = ClampToCylinder(out.on_segment, r, hz);
  out.distance = std::sqrt(best);
  return out;
}

namespace {

// The nearest face of a point inside or on the box: signed distance (the largest face piece
// s p_i - h_i), outward normal and face (SegmentPenetration's numbering). The first largest piece
// wins a tie (x before y before z, + before -).
PointNearest BoxInside(const Vec3& p, const Vec3& half) {
  PointNearest r;
  r.signed_distance = -INFINITY;
  int axis = 0;
  double sign = 1.0;
  for (int i = 0; i < 3; ++i) {
    for (double s : {1.0, -1.0}) {
      const double g = s * p[i] - half[i];
      if (g > r.signed_distance) {
        r.signed_distance = g;
        axis = i;
        sign = s;
      }
    }
  }
  r.normal = Vec3::Zero();
  r.normal[axis] = sign;
  r.face = 2 * axis + (sign < 0.0 ? 1 : 0);
  r.on_surface = p - r.signed_distance * r.normal;
  return r;
}

// Inside the cylinder: the signed distance max(rho - r, |z| - h_z).
double CylinderInsideDistance(const Vec3& p, double r, double hz) {
  return std::max(std::hypot(p.x(), p.y()) - r, std::abs(p.z()) - hz);
}

// The nearest face of a point inside or on the cylinder (the larger piece): signed distance,
// outward normal and face. On the axis every radial direction is nearest: `across` (xy, need not
// be unit), or x if it is zero.
PointNearest CylinderInside(const Vec3& p, double r, double hz, const Eigen::Vector2d& across) {
  PointNearest out;
  const double rho = std::hypot(p.x(), p.y());
  const double gr = rho - r, gz = std::abs(p.z()) - hz;
  out.signed_distance = std::max(gr, gz);
  if (gr >= gz) {
    Eigen::Vector2d n2 = p.head<2>();
    if (rho > 0.0) {
      n2 /= rho;
    } else {
      n2 = across.squaredNorm() > 0.0 ? Eigen::Vector2d(across.normalized()) : Eigen::Vector2d(1.0, 0.0);
    }
    out.normal = Vec3(n2.x(), n2.y(), 0.0);
    out.face = 0;
  } else {
    out.normal = Vec3(0.0, 0.0, p.z() >= 0.0 ? 1.0 : -1.0);
    out.face = p.z() >= 0.0 ? 1 : 2;
  }
  out.on_surface = p - out.signed_distance * out.normal;
  return out;
}

// Keeps the candidate t in [0, 1] with the least g; ties keep the earlier candidate.
struct Deepest {
  double t = 0.0, g = INFINITY;
  template <typename G>
  void Try(double cand, const G& g_of) {
    if (!(cand >= 0.0 && cand <= 1.0)) return;
    const double v = g_of(cand);
    if (v < g) {
      g = v;
      t = cand;
    }
  }
};

// Real roots of A t^2 + B t + C = 0 (A may vanish), at most two, passed to `f`.
template <typename F>
void QuadraticRoots(double A, double B, double C, const F& f) {
  const double scale = std::max({std::abs(A), std::abs(B), std::abs(C)});
  if (!(scale > 0.0)) return;
  if (std::abs(A) <= 1e-12 * scale) {
    if (B != 0.0) f(-C / B);
    return;
  }
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0) return;
  // The root of larger magnitude first, then the other from the product C / A (no cancellation).
  const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  if (q != 0.0) {
    f(q / A);
    f(C / q);
  } else {
    f(0.0);
  }
}

// p outside the shape, q its nearest point of the solid: fills r and returns true; false when p is
// inside or on the surface (to rounding), where the caller takes the nearest face's normal.
bool NearestOutside(const Vec3& p, const Vec3& q, PointNearest& r) {
  const double outside = (p - q).norm();
  if (!(outside > 1e-12)) return false;
  r.signed_distance = outside;
  r.on_surface = q;
  r.normal = (p - q) / outside;
  return true;
}

// A segment's deepest point `on_segment`, from its nearest face there.
SegmentPenetration Penetration(const Vec3& on_segment, const PointNearest& inside) {
  SegmentPenetration r;
  r.on_segment = on_segment;
  r.depth = std::max(0.0, -inside.signed_distance);
  r.normal = inside.normal;
  r.face = inside.face;
  r.on_surface = r.on_segment + r.depth * r.normal;
  return r;
}

}  // namespace

PointNearest PointBoxNearest(const Vec3& p, const Vec3& half) {
  PointNearest r;
  const Vec3 q = ClampToBox(p, half);
  if (NearestOutside(p, q, r)) {
    // On a face when one coordinate alone was clamped.
    int clamped = 0, axis = 0;
    for (int i = 0; i < 3; ++i)
      if (q[i] != p[i]) ++clamped, axis = i;
    if (clamped == 1) r.face = 2 * axis + (p[axis] > 0.0 ? 0 : 1);
    return r;
  }
  return BoxInside(p, half);
}

PointNearest PointCylinderNearest(const Vec3& p, double radius, double hz) {
  PointNearest r;
  const Vec3 q = ClampToCylinder(p, radius, hz);
  if (NearestOutside(p, q, r)) {
    // On a face when only the radius or only the height was clamped.
    const bool radial_out = q.x() != p.x() || q.y() != p.y(), axial_out = q.z() != p.z();
    if (radial_out != axial_out) r.face = radial_out ? 0 : (p.z() > 0.0 ? 1 : 2);
    return r;
  }
  return CylinderInside(p, radius, hz, Eigen::Vector2d::Zero());
}

SegmentPenetration SegmentBoxPenetration(const Vec3& a, const Vec3& b, const Vec3& half) {
  const Vec3 d = b - a;
  auto g = [&](double t) { return BoxInside(a + t * d, half).signed_distance; };
  Deepest best;
  best.Try(0.0, g);
  best.Try(1.0, g);
  // Crossings of two face pieces s_i p_i - h_i = s_k p_k - h_k (linear in t).
  for (int i = 0; i < 3; ++i) {
    for (double si : {1.0, -1.0}) {
      for (int k = i; k < 3; ++k) {
        for (double sk : {1.0, -1.0}) {
          if (k == i && sk >= si) continue;
          const double slope = si * d[i] - sk * d[k];
          if (slope == 0.0) continue;
          best.Try(((sk * a[k] - half[k]) - (si * a[i] - half[i])) / slope, g);
        }
      }
    }
  }
  const Vec3 p = a + best.t * d;
  return Penetration(p, BoxInside(p, half));
}

SegmentPenetration SegmentCylinderPenetration(const Vec3& a, const Vec3& b, double radius, double hz) {
  const Vec3 d = b - a;
  auto g = [&](double t) { return CylinderInsideDistance(a + t * d, radius, hz); };
  Deepest best;
  best.Try(0.0, g);
  best.Try(1.0, g);
  const Eigen::Vector2d u = a.head<2>(), v = d.head<2>();
  // The radial piece's own minimum (nearest approach to the axis).
  if (v.squaredNorm() > 0.0) best.Try(-u.dot(v) / v.squaredNorm(), g);
  // The two axial pieces cross at z = 0.
  if (d.z() != 0.0) best.Try(-a.z() / d.z(), g);
  // The radial piece crosses an axial one: rho(t) = L(t) = s z(t) - h_z + r, L >= 0; squared,
  // |u + t v|^2 = (l0 + l1 t)^2.
  for (double s : {1.0, -1.0}) {
    const double l0 = s * a.z() - hz + radius, l1 = s * d.z();
    QuadraticRoots(v.squaredNorm() - l1 * l1, 2.0 * (u.dot(v) - l0 * l1), u.squaredNorm() - l0 * l0,
                   [&](double t) { best.Try(t, g); });
  }
  const Vec3 p = a + best.t * d;
  // On the axis: the radial direction across the segment's own.
  return Penetration(p, CylinderInside(p, radius, hz, Eigen::Vector2d(-v.y(), v.x())));
}

}  // namespace cablepath
