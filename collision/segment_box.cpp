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
    if (fe < best) {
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

}  // namespace cablepath
