// Equality of two runs' decisions at the end of the pipeline: |D3| and d* (its lengths,
// configurations, total and margins, the margins compared exactly), for the tests that compare a
// pruned or program run with its reference.
#pragma once

#include <gtest/gtest.h>

#include "optimize/pipeline.h"

namespace cablepath {

inline void ExpectSameChoice(const MotionResult& a, const MotionResult& b) {
  EXPECT_EQ(a.d3, b.d3);
  ASSERT_EQ(a.best.has_value(), b.best.has_value());
  if (!b.best) return;
  EXPECT_EQ(a.best->s_index, b.best->s_index);
  EXPECT_EQ(a.best->config, b.best->config);
  EXPECT_EQ(a.best->total_sub_segments, b.best->total_sub_segments);
  EXPECT_EQ(a.best->margins.impulse, b.best->margins.impulse);
  EXPECT_EQ(a.best->margins.stretch, b.best->margins.stretch);
  EXPECT_EQ(a.best->margins.curvature, b.best->margins.curvature);
}

}  // namespace cablepath
