#include "cable/elastica.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cablepath {
namespace {

struct Shot {
  double theta, moment, x, y;
};

// RK4 from the clamp with the clamp moment m0; returns the state at the tip.
Shot Integrate(double L, double ei, double w, double p, double m0, int n) {
  Shot s{0.0, m0, 0.0, 0.0};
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
  double lo = 0.0, hi = 0.5 * w * L * L + p * L;
  const int n = 4000;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * (hi + 1e-300); ++it) {
    const double mid = 0.5 * (lo + hi);
    (Integrate(L, ei, w, p, mid, n).moment < 0.0 ? lo : hi) = mid;
  }
  const double m0 = 0.5 * (lo + hi);
  const Shot tip = Integrate(L, ei, w, p, m0, n);
  return ElasticaSolution{-tip.y, tip.x, m0};
}

}  // namespace cablepath
