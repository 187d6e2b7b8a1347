// The closed-form segment-box distance against FCL's GJK distance (an independent solution) and
// against brute-force sampling of the segment; the deepest point inside a box or a cylinder
// against sampling.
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

// The deepest point of a segment inside a shape against brute force: the segment sampled at 4001
// points, each point's signed distance computed here (outside: the Euclidean distance to the
// solid; inside: minus the distance to the nearest face). Only segments that enter the shape.
double BoxSignedDistance(const Vec3& p, const Vec3& half) {
  const Vec3 outside = (p.cwiseAbs() - half).cwiseMax(0.0);
  if (outside.squaredNorm() > 0.0) return outside.norm();
  return -(half - p.cwiseAbs()).minCoeff();
}

double CylinderSignedDistance(const Vec3& p, double r, double hz) {
  const double radial = std::hypot(p.x(), p.y()) - r, axial = std::abs(p.z()) - hz;
  if (radial > 0.0 || axial > 0.0) return std::hypot(std::max(radial, 0.0), std::max(axial, 0.0));
  return -std::min(-radial, -axial);
}

template <typename Sd, typename Pen>
void CheckPenetration(const char* shape, int seed, const Vec3& scale, const Sd& sd, const Pen& pen) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 2000 && compared < 400; ++trial) {
    const Vec3 a(scale.x() * u(rng), scale.y() * u(rng), scale.z() * u(rng));
    const Vec3 b = a + 0.6 * Vec3(scale.x() * u(rng), scale.y() * u(rng), scale.z() * u(rng));
    double sampled = INFINITY;
    for (int k = 0; k <= 4000; ++k) sampled = std::min(sampled, sd(a + (b - a) * (k / 4000.0)));
    if (!(sampled < 0.0)) continue;  // the segment must enter the shape
    ++compared;
    const SegmentPenetration r = pen(a, b);
    // Never shallower than any sample, and as deep as the samples to their spacing (the
    // function's slope is at most 1, the spacing at most |b - a| / 4000).
    EXPECT_GE(r.depth, -sampled - 1e-12) << shape << " " << trial;
    EXPECT_NEAR(r.depth, -sampled, (b - a).norm() / 4000.0) << shape << " " << trial;
    // The point is on the segment at that depth, the normal a unit vector, and the surface point
    // depth along it on the surface.
    const Vec3 d = b - a;
    const double t = (r.on_segment - a).dot(d) / d.squaredNorm();
    EXPECT_NEAR((a + t * d - r.on_segment).norm(), 0.0, 1e-12) << shape << " " << trial;
    EXPECT_NEAR(sd(r.on_segment), -r.depth, 1e-12) << shape << " " << trial;
    EXPECT_NEAR(r.normal.norm(), 1.0, 1e-12) << shape << " " << trial;
    EXPECT_NEAR(sd(r.on_surface), 0.0, 1e-12) << shape << " " << trial;
    EXPECT_NEAR((r.on_surface - r.on_segment).norm(), r.depth, 1e-12) << shape << " " << trial;
  }
  EXPECT_EQ(compared, 400) << shape;
}

TEST(SegmentBoxPenetration, DeepestPointMatchesSampling) {
  const Vec3 half(0.15, 0.05, 0.02);
  CheckPenetration(
      "box", 7, Vec3(0.2, 0.08, 0.04), [&](const Vec3& p) { return BoxSignedDistance(p, half); },
      [&](const Vec3& a, const Vec3& b) { return SegmentBoxPenetration(a, b, half); });
}

TEST(SegmentCylinderPenetration, DeepestPointMatchesSampling) {
  const double r = 0.04, hz = 0.045;
  CheckPenetration(
      "cylinder", 11, Vec3(0.06, 0.06, 0.07), [&](const Vec3& p) { return CylinderSignedDistance(p, r, hz); },
      [&](const Vec3& a, const Vec3& b) { return SegmentCylinderPenetration(a, b, r, hz); });
}

TEST(SegmentPenetration, KnownCases) {
  // Through a box along x at y = 0.3: the nearest face is +y, 0.7 away, for |x| <= 0.3 (equally
  // deep there; the first candidate at that depth is kept, the middle, where the +-x pieces cross).
  const SegmentPenetration box = SegmentBoxPenetration(Vec3(-3, 0.3, 0), Vec3(3, 0.3, 0), Vec3(1, 1, 1));
  EXPECT_NEAR(box.depth, 0.7, 1e-15);
  EXPECT_EQ(box.normal, Vec3(0, 1, 0));
  EXPECT_NEAR(box.on_surface.y(), 1.0, 1e-15);
  EXPECT_EQ(box.face, 2);  // +y
  // A segment through a long cylinder's axis, across it: deepest on the axis (depth = radius).
  const SegmentPenetration cyl = SegmentCylinderPenetration(Vec3(-1, 0, 0.1), Vec3(1, 0, 0.1), 0.2, 5.0);
  EXPECT_NEAR(cyl.depth, 0.2, 1e-15);
  EXPECT_NEAR(cyl.on_segment.x(), 0.0, 1e-15);
  EXPECT_NEAR(std::abs(cyl.normal.y()), 1.0, 1e-15);  // across the segment, in the cross-section
  // Along the axis of a short cylinder: the ends' faces are nearest; deepest at the middle.
  const SegmentPenetration disc = SegmentCylinderPenetration(Vec3(0, 0, -1), Vec3(0, 0, 1), 1.0, 0.3);
  EXPECT_NEAR(disc.depth, 0.3, 1e-15);
  EXPECT_NEAR(disc.on_segment.z(), 0.0, 1e-15);
}

TEST(PointNearest, MatchesTheSignedDistanceInsideAndOutside) {
  // Random points around a box and a cylinder: the reported signed distance is the test's own,
  // the surface point is on the surface, and p = on_surface + sd * normal with a unit normal.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 half(0.15, 0.05, 0.02);
  const double r = 0.04, hz = 0.045;
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec3 p(0.2 * u(rng), 0.08 * u(rng), 0.06 * u(rng));
    const PointNearest box = PointBoxNearest(p, half);
    EXPECT_NEAR(box.signed_distance, BoxSignedDistance(p, half), 1e-12) << trial;
    EXPECT_NEAR(BoxSignedDistance(box.on_surface, half), 0.0, 1e-12) << trial;
    EXPECT_NEAR((box.on_surface + box.signed_distance * box.normal - p).norm(), 0.0, 1e-12) << trial;
    EXPECT_NEAR(box.normal.norm(), 1.0, 1e-12) << trial;
    const PointNearest cyl = PointCylinderNearest(p, r, hz);
    EXPECT_NEAR(cyl.signed_distance, CylinderSignedDistance(p, r, hz), 1e-12) << trial;
    EXPECT_NEAR(CylinderSignedDistance(cyl.on_surface, r, hz), 0.0, 1e-12) << trial;
    EXPECT_NEAR((cyl.on_surface + cyl.signed_distance * cyl.normal - p).norm(), 0.0, 1e-12) << trial;
    EXPECT_NEAR(cyl.normal.norm(), 1.0, 1e-12) << trial;
  }
}

}  // namespace
}  // namespace cablepath
