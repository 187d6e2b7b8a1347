// Exact equality of two RunRecords: every field, doubles compared bit for bit (so that a NaN or a
// signed zero that differs shows), for the determinism tests.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "sim/cable_run.h"

namespace cablepath {

inline bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline void ExpectSameExtreme(const Extreme& a, const Extreme& b, const std::string& what) {
  EXPECT_TRUE(SameBits(a.value, b.value)) << what << ".value " << a.value << " vs " << b.value;
  EXPECT_TRUE(SameBits(a.time, b.time)) << what << ".time " << a.time << " vs " << b.time;
  EXPECT_EQ(a.index, b.index) << what << ".index";
}

inline void ExpectSameRecord(const RunRecord& a, const RunRecord& b, const std::string& where) {
  EXPECT_EQ(a.status, b.status) << where;
  EXPECT_EQ(a.message, b.message) << where;
  ExpectSameExtreme(a.max_impulse, b.max_impulse, where + " max_impulse");
  ExpectSameExtreme(a.max_stretch, b.max_stretch, where + " max_stretch");
  ExpectSameExtreme(a.min_curvature, b.min_curvature, where + " min_curvature");
  EXPECT_EQ(a.steps, b.steps) << where;
  EXPECT_EQ(a.stopped_early, b.stopped_early) << where;
  EXPECT_EQ(a.settle_iterations, b.settle_iterations) << where;
  EXPECT_TRUE(SameBits(a.settle_residual, b.settle_residual)) << where << " settle_residual";
  EXPECT_EQ(a.failed_contact_queries, b.failed_contact_queries) << where << " failed_contact_queries";
}

}  // namespace cablepath
