// The closed-form segment-box distance against FCL's GJK distance (an independent solution) and
// against brute-force sampling of the segment.
#include <gtest/gtest.h>

#include <random>

#include <fcl/fcl.h>

#include "collision/segment_box.h"

namespace cablepath {
namespace {

TEST(SegmentBox, MatchesFclAndSamplingOnRandomSegments) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 half(0.15, 0.05, 0.02);
  auto box = std::make_shared<fcl::Boxd>(2 * half.x(), 2 * half.y(), 2 * half.z());
  fcl::CollisionObjectd box_obj(box);
  int compared = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 a(0.3 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    const Vec3 b = a + Vec3(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    const SegmentBoxResult r = SegmentBoxDistance(a, b, half);
    // The reported points are consistent with the distance.
    EXPECT_NEAR((r.on_segment - r.on_box).norm(), r.distance, 1e-12);
    // Sampling: never below the exact minimum, and close to it.
    double sampled = INFINITY;
    for (int k = 0; k <= 2000; ++k) {
      const Vec3 p = a + (b - a) * (k / 2000.0);
      sampled = std::min(sampled, (p - p.cwiseMax(-half).cwiseMin(half)).norm());
    }
    EXPECT_LE(r.distance, sampled + 1e-12) << trial;
    EXPECT_NEAR(r.distance, sampled, 1e-4) << trial;
    if (r.distance <= 1e-6) continue;  // FCL's unsigned distance says -1 inside
    // FCL: the segment as a thin capsule along z.
    const double len = (b - a).norm();
    auto cap = std::make_shared<fcl::Capsuled>(1e-9, len);
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.linear() = Quat::FromTwoVectors(Vec3::UnitZ(), (b - a) / len).toRotationMatrix();
    t.translation() = 0.5 * (a + b);
    fcl::CollisionObjectd cap_obj(cap, t);
    fcl::DistanceRequestd req(true);
    fcl::DistanceResultd res;
    fcl::distance(&cap_obj, &box_obj, req, res);
    EXPECT_NEAR(r.distance, res.min_distance, 1e-6) << trial;
    ++compared;
  }
  EXPECT_GT(compared, 300);
}

TEST(SegmentCylinder, MatchesSamplingOnRandomSegments) {
  // Reference: the segment sampled at 2001 points, each point's distance to the solid cylinder
  // computed here. (FCL's GJK distance to a cylinder is not a usable reference: on these cases it
  // is up to 1.5 mm above the true distance, which is why contacts use this search instead.)
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 0.04, hz = 0.045;
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 a(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    const Vec3 b = a + Vec3(0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng));
    const SegmentBoxResult res = SegmentCylinderDistance(a, b, r, hz);
    EXPECT_NEAR((res.on_segment - res.on_box).norm(), res.distance, 1e-12);
    double sampled = INFINITY;
    for (int k = 0; k <= 2000; ++k) {
      const Vec3 p = a + (b - a) * (k / 2000.0);
      const double radial = std::max(0.0, std::hypot(p.x(), p.y()) - r);
      const double axial = std::max(0.0, std::abs(p.z()) - hz);
      sampled = std::min(sampled, std::hypot(radial, axial));
    }
    EXPECT_LE(res.distance, sampled + 1e-9) << trial;
    EXPECT_NEAR(res.distance, sampled, 1e-6) << trial;  // 17 um sample spacing
  }
}

TEST(SegmentBox, TouchingAndInsideGiveZero) {
  const Vec3 half(1, 1, 1);
  EXPECT_EQ(SegmentBoxDistance(Vec3(0, 0, 0), Vec3(0.5, 0, 0), half).distance, 0.0);
  EXPECT_NEAR(SegmentBoxDistance(Vec3(-3, 0, 1), Vec3(3, 0, 1), half).distance, 0.0, 1e-15);
  // Parallel to a face, 0.25 above it.
  const SegmentBoxResult r = SegmentBoxDistance(Vec3(-3, 0.2, 1.25), Vec3(3, 0.2, 1.25), half);
  EXPECT_NEAR(r.distance, 0.25, 1e-15);
  EXPECT_NEAR(r.on_box.z(), 1.0, 1e-15);
}

}  // namespace
}  // namespace cablepath
