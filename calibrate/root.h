// cablepath calibrate: Brent's bracketed root finder (R. P. Brent, "Algorithms for Minimization
// without Derivatives", 1973, ch. 4: bisection safeguarding secant and inverse quadratic steps),
// in the form of Press et al., "Numerical Recipes", 3rd ed., Sec. 9.3. Internal to calibrate/.
#pragma once

#include <cmath>
#include <limits>

namespace cablepath {

// A root of f in [a, b], given fa = f(a) and fb = f(b) of opposite signs (or one zero). Stops when
// the bracket is narrower than about `tol` (absolute, in x) or after `max_iterations` evaluations.
template <class F>
double FindRootBrent(F&& f, double a, double b, double fa, double fb, double tol, int max_iterations) {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  if (fa == 0) return a;
  if (fb == 0) return b;
  double c = b, fc = fb, d = b - a, e = d;
  for (int it = 0; it < max_iterations; ++it) {
    if ((fb > 0) == (fc > 0)) {  // keep the root between b and c
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {  // b is the best estimate
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    const double tol1 = 2 * kEps * std::abs(b) + 0.5 * tol;
    const double xm = 0.5 * (c - b);
    if (std::abs(xm) <= tol1 || fb == 0) return b;
    if (std::abs(e) >= tol1 && std::abs(fa) > std::abs(fb)) {
      // Secant (two points) or inverse quadratic interpolation (three).
      const double s = fb / fa;
      double p, q;
      if (a == c) {
        p = 2 * xm * s;
        q = 1 - s;
      } else {
        const double qa = fa / fc, r = fb / fc;
        p = s * (2 * xm * qa * (qa - r) - (b - a) * (r - 1));
        q = (qa - 1) * (r - 1) * (s - 1);
      }
      if (p > 0) q = -q;
      p = std::abs(p);
      // Accept the interpolation only if it stays inside and shrinks fast enough; else bisect.
      if (2 * p < std::min(3 * xm * q - std::abs(tol1 * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = xm;
        e = d;
      }
    } else {
      d = xm;
      e = d;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol1 ? d : std::copysign(tol1, xm);
    fb = f(b);
  }
  return b;
}

}  // namespace cablepath
