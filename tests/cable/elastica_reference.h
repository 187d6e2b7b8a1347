// An elastica reference written for the tests, independent of cable/elastica.cpp: it shoots from
// the free end (unknown tip angle) back to the clamp with the explicit midpoint rule.
#pragma once

#include <cmath>

namespace cablepath::testing {

struct TipPosition {
  double drop, reach;  // m
};

// EI theta' = M, M' = -(w (L - s) + P) cos(theta); theta(0) = 0, M(L) = 0.
inline TipPosition ElasticaByBackwardShooting(double L, double ei, double w, double p) {
  const int n = 20000;
  const double ds = L / n;
  auto shoot = [&](double theta_tip, double* drop, double* reach) {
    double th = theta_tip, m = 0.0, x = 0.0, y = 0.0;
    for (int i = n; i > 0; --i) {
      const double s = i * ds;
      // Half step backwards, then the full step with midpoint slopes.
      const double v0 = w * (L - s) + p;
      const double th_h = th - 0.5 * ds * m / ei;
      const double m_h = m + 0.5 * ds * v0 * std::cos(th);
      const double v_h = w * (L - (s - 0.5 * ds)) + p;
      x += ds * std::cos(th_h);
      y += ds * std::sin(th_h);
      th -= ds * m_h / ei;
      m += ds * v_h * std::cos(th_h);
    }
    if (drop) *drop = y;
    if (reach) *reach = x;
    return th;  // theta at the clamp
  };
  double lo = 0.0, hi = M_PI / 2;
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (shoot(mid, nullptr, nullptr) < 0.0 ? lo : hi) = mid;
  }
  TipPosition t{};
  shoot(0.5 * (lo + hi), &t.drop, &t.reach);
  return t;
}

}  // namespace cablepath::testing
