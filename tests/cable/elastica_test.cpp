// The library's elastica (used by `cablepath cantilever`) against the small-deflection closed
// form and against the tests' own backward-shooting solution.
#include <gtest/gtest.h>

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

TEST(Elastica, RejectsBadParameters) {
  EXPECT_THROW(SolveCantileverElastica(0.0, 1.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(SolveCantileverElastica(0.1, -1.0, 1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace cablepath
