#include "cable/elastica.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cablepath {
namespace {

struct Shot {
  double theta, moment, x, y;
};

constexpr double kHalfPi = 1.5707963267948966;

// RK4 from the clamp with the clamp moment m0; returns the state at the tip, in *max_theta the
// largest tangent angle on the way and in *crossed whether the moment fell below zero before the
// last step.
Shot Integrate(double L, double ei, double w, double p, double m0, int n, double* max_theta, bool* crossed) {
  Shot s{0.0, m0, 0.0, 0.0};
  *max_theta = 0.0;
  *crossed = false;
  const double ds = L / n;
  auto deriv = [&](double arc, const Shot& q) {
    const double shear = w * (L - arc) + p;
    return Shot{q.moment / ei, -shear * std::cos(q.theta), std::cos(q.theta), -std::sin(q.theta)};
  };
  auto add = [](const Shot& a, const Shot& d, double f) {
    return Shot{a.theta + f * d.theta, a.moment + f * d.moment, a.x + f * d.x, a.y + f * d.y};
  };
  for (int i = 0; i < n; ++i) {
    const double s0 = i * ds;
    const Shot k1 = deriv(s0, s);
    const Shot k2 = deriv(s0 + 0.5 * ds, add(s, k1, 0.5 * ds));
    const Shot k3 = deriv(s0 + 0.5 * ds, add(s, k2, 0.5 * ds));
    const Shot k4 = deriv(s0 + ds, add(s, k3, ds));
    s.theta += ds / 6 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta);
    s.moment += ds / 6 * (k1.moment + 2 * k2.moment + 2 * k3.moment + k4.moment);
    s.x += ds / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
    s.y += ds / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y);
    *max_theta = std::max(*max_theta, s.theta);
    if (i + 1 < n && s.moment < 0.0) *crossed = true;
  }
  return s;
}

}  // namespace

ElasticaSolution SolveCantileverElastica(double L, double ei, double w, double p) {
  auto bad = [](const char* name, double v) {
    std::ostringstream os;
    os << "invalid elastica parameter " << name << " = " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(L) && L > 0)) bad("length [m]", L);
  if (!(std::isfinite(ei) && ei > 0)) bad("EI [N m^2]", ei);
  if (!(std::isfinite(w) && w >= 0)) bad("weight per length [N/m]", w);
  if (!(std::isfinite(p) && p >= 0)) bad("tip load [N]", p);
  // The clamp moment lies in [0, wL^2/2 + PL]: M(L) < 0 at the low end, >= 0 at the high end.
  // Under downward loads the bending moment stays >= 0 and the tangent turns monotonically,
  // below vertical, and both grow with the clamp moment. So a trial whose moment falls below zero
  // before the tip has too small a clamp moment, and one whose tangent passes vertical too large
  // a one (past vertical, cos(theta) < 0 turns the shear's moment around: other roots of M(L) on
  // branches that are no cantilever, once returned as a tip above the clamp).
  const double m_max = 0.5 * w * L * L + p * L;
  double lo = 0.0, hi = m_max;
  const int n = 4000;
  double max_theta = 0.0;
  bool crossed = false;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * (hi + 1e-300); ++it) {
    const double mid = 0.5 * (lo + hi);
    const Shot trial = Integrate(L, ei, w, p, mid, n, &max_theta, &crossed);
    (max_theta <= kHalfPi && (crossed || trial.moment < 0.0) ? lo : hi) = mid;
  }
  const double m0 = 0.5 * (lo + hi);
  const Shot tip = Integrate(L, ei, w, p, m0, n, &max_theta, &crossed);
  // The same clamp moment on four times the steps: where the bend at the clamp is resolved, the
  // tip's moment and height agree (the RK4's error falls as n^-4).
  double fine_theta = 0.0;
  bool fine_crossed = false;
  const Shot fine = Integrate(L, ei, w, p, m0, 4 * n, &fine_theta, &fine_crossed);
  const bool resolved = std::abs(fine.y - tip.y) <= 1e-6 * L && std::abs(fine.x - tip.x) <= 1e-6 * L;
  // The free end carries no moment; where the loads are so large against EI that the RK4's 4000
  // steps cannot resolve the bend at the clamp, the shooting finds none: refused, not returned.
  if (!(resolved && !crossed && max_theta <= kHalfPi + 1e-9 && std::abs(tip.moment) <= 1e-6 * m_max && tip.y <= 0.0 &&
        std::isfinite(tip.y))) {
    std::ostringstream os;
    os << "elastica: no solution resolved for w L^3 / EI = " << w * L * L * L / ei
       << " and P L^2 / EI = " << p * L * L / ei
       << " (the shooting is tested up to 20 each; the moment left at the tip is " << tip.moment << " N m of " << m_max
       << ")";
    throw std::domain_error(os.str());
  }
  return ElasticaSolution{-tip.y, tip.x, m0};
}

}  // namespace cablepath
