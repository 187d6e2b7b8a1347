// cablepath collision: distances between a line segment and a box or a cylinder, in the shape's
// frame (closed form for the box).
// The squared distance from s(t) = a + t (b - a) to the box is a convex, piecewise quadratic
// function of t; its pieces change where a coordinate of s(t) crosses a face plane (at most six
// breakpoints), and each piece is minimised in closed form.
#pragma once

#include "engine/math.h"

namespace cablepath {

struct SegmentBoxResult {
  double distance = 0.0;    // m, 0 when the segment touches or enters the box
  Vec3 on_segment, on_box;  // nearest points (box frame)
};

// Box centred at the origin with half extents `half` (m), segment from a to b (box frame).
SegmentBoxResult SegmentBoxDistance(const Vec3& a, const Vec3& b, const Vec3& half);

// Cylinder of `radius` along z, from -half_length to +half_length (its frame). The distance to a
// convex set is convex along the segment; it is minimised by golden-section search to 1e-9 of
// the segment's length (then exact for that point).
SegmentBoxResult SegmentCylinderDistance(const Vec3& a, const Vec3& b, double radius, double half_length);

}  // namespace cablepath
