// The library's elastica (used by `cablepath cantilever`) against the small-deflection closed
// form and against the tests' own backward-shooting solution.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "cable/elastica.h"
#include "tests/cable/elastica_reference.h"

namespace cablepath {
namespace {

TEST(Elastica, SmallDeflectionMatchesBeamTheory) {
  const double L = 0.1, ei = 1.0;
  // w L^3 / EI = 0.01: delta = w L^4 / (8 EI); tolerance 0.1% of delta (geometric nonlinearity).
  const double w = 0.01 * ei / (L * L * L);
  EXPECT_NEAR(SolveCantileverElastica(L, ei, w, 0.0).tip_drop, w * L * L * L * L / (8 * ei),
              1e-3 * w * L * L * L * L / (8 * ei));
  // P L^2 / EI = 0.01: delta = P L^3 / (3 EI).
  const double p = 0.01 * ei / (L * L);
  EXPECT_NEAR(SolveCantileverElastica(L, ei, 0.0, p).tip_drop, p * L * L * L / (3 * ei),
              1e-3 * p * L * L * L / (3 * ei));
}

TEST(Elastica, LargeDeflectionMatchesIndependentShooting) {
  const double L = 0.2, ei = 3.55e-4;
  for (double alpha : {1.0, 10.0, 20.0}) {
    const double w = alpha * ei / (L * L * L);
    const auto a = SolveCantileverElastica(L, ei, w, 0.2 * w * L);
    const auto b = testing::ElasticaByBackwardShooting(L, ei, w, 0.2 * w * L);
    EXPECT_NEAR(a.tip_drop, b.drop, 1e-5 * L) << alpha;
    EXPECT_NEAR(a.tip_reach, b.reach, 1e-5 * L) << alpha;
  }
}

// The end-loaded cantilever's elastica by quadrature (independent of both shootings): with the tip
// slope t0, EI theta'^2 / 2 = P (sin t0 - sin theta), so sqrt(P L^2 / EI) = I0(t0) with
// I_f(t0) = int_0^t0 f(theta) d theta / sqrt(2 (sin t0 - sin theta)); the tip's drop is
// L I_sin(t0) / sqrt(alpha) and its reach L sqrt(2 sin t0 / alpha). theta = t0 (1 - tau^2) takes
// the root's singularity away (midpoints in tau); t0 by bisection.
struct EndLoad {
  double drop_over_l, reach_over_l;
};
EndLoad EndLoadElastica(double alpha) {
  const int n = 200000;
  auto integral = [&](double t0, bool sine) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const double tau = (i + 0.5) / n, th = t0 * (1 - tau * tau);
      sum += 2 * t0 * tau * (sine ? std::sin(th) : 1.0) / std::sqrt(2 * (std::sin(t0) - std::sin(th)));
    }
    return sum / n;
  };
  double lo = 1e-9, hi = 1.5707963267948966 - 1e-9;
  for (int it = 0; it < 60; ++it) (integral(0.5 * (lo + hi), false) < std::sqrt(alpha) ? lo : hi) = 0.5 * (lo + hi);
  const double t0 = 0.5 * (lo + hi);
  return {integral(t0, true) / std::sqrt(alpha), std::sqrt(2 * std::sin(t0) / alpha)};
}

TEST(Elastica, FarBeyondItsRangeRightOrRefusedNeverAnotherBranch) {
  // Loads far beyond w L^3 / EI = 20 once gave a tip above the clamp (P L^2 / EI = 563: a drop of
  // -34 mm for a 100 mm cantilever), a drop that fell as EI fell, or NaN.
  const double L = 0.1, ei = 3.55e-4;
  // End loads up to P L^2 / EI = 100 (the tip at 88.6 deg): the quadrature's tip within 1e-5 L.
  ASSERT_NEAR(EndLoadElastica(10.0).drop_over_l, 0.8106, 1e-4);  // the textbook value
  for (double alpha : {30.0, 56.0, 100.0}) {
    const ElasticaSolution a = SolveCantileverElastica(L, ei, 0.0, alpha * ei / (L * L));
    const EndLoad b = EndLoadElastica(alpha);
    EXPECT_NEAR(a.tip_drop, b.drop_over_l * L, 1e-5 * L) << alpha;
    EXPECT_NEAR(a.tip_reach, b.reach_over_l * L, 1e-5 * L) << alpha;
  }
  // Self-weight up to w L^3 / EI = 2613: each the cantilever's own branch (the tangent below
  // vertical: drop + reach >= L; the drop growing with the load) or a std::domain_error.
  double last_drop = 0.0;
  for (double alpha : {30.0, 100.0, 300.0, 1045.0, 2613.0}) {
    try {
      const ElasticaSolution a = SolveCantileverElastica(L, ei, alpha * ei / (L * L * L), 0.0);
      EXPECT_GE(a.tip_drop + a.tip_reach, L * (1 - 1e-9)) << alpha;
      EXPECT_GT(a.tip_drop, last_drop) << alpha;
      EXPECT_LT(a.tip_drop, L) << alpha;
      last_drop = a.tip_drop;
    } catch (const std::domain_error& e) {
      EXPECT_NE(std::string(e.what()).find("no solution resolved"), std::string::npos) << e.what();
      EXPECT_GE(alpha, 100.0) << "refused within a range it resolves";
    }
  }
  EXPECT_THROW(SolveCantileverElastica(L, 7.5e-7, 0.784, 0.0), std::domain_error);  // w L^3 / EI = 1045
  EXPECT_THROW(SolveCantileverElastica(1e300, 1e-300, 1e300, 0.0), std::domain_error);
}

TEST(Elastica, RejectsBadParameters) {
  EXPECT_THROW(SolveCantileverElastica(0.0, 1.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(SolveCantileverElastica(0.1, -1.0, 1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace cablepath
