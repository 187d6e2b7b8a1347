// cablepath collision: distances between a line segment and a box or a cylinder, in the shape's
// frame (closed form for the box), and the deepest point of a segment inside one (closed form).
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

// The deepest point of a segment that touches or enters the shape (shape frame). The signed
// distance of a point to a convex shape, sd(p) (< 0 inside), is convex, so along the segment
// g(t) = sd(a + t (b - a)) is convex; inside a box it is the largest of six linear pieces
// (|p_i| - h_i), inside a cylinder of a radial piece (rho - r, convex) and two linear ones
// (|z| - h_z). Its minimum lies at an end, at a crossing of two pieces or at the radial piece's
// own minimum: a handful of candidates, each evaluated exactly. This is the continuation inside
// the shape of SegmentBoxDistance's nearest point (g = the distance outside): the depth is
// continuous as the segment enters (the normal turns from an edge's to a face's where it enters
// across an edge). Where g is constant (an axis parallel to a face) the first candidate, an end,
// is kept.
//
// `face` names the face a normal belongs to: for a box 2 i + (0 for +, 1 for -) along axis i; for
// a cylinder 0 the curved face, 1 the top (+z), 2 the bottom (-z); -1 for a point outside whose
// nearest point is on an edge or a corner (a box's edge, a cylinder's rim).
struct SegmentPenetration {
  double depth = 0.0;           // m, -min g (>= 0): how far the deepest point is inside
  Vec3 on_segment;              // that point
  Vec3 normal = Vec3::UnitZ();  // outward unit normal of the nearest face there
  Vec3 on_surface;              // on_segment + depth * normal, on the shape's surface
  int face = -1;                // that face (above)
};
// The nearest point of the shape's surface to a point p (shape frame), inside or outside, and the
// surface's outward normal there: sd = (p - on_surface) . normal is p's signed distance (< 0
// inside). Outside, the normal points from the nearest point to p; inside (or on the surface),
// it is the nearest face's (for a box the first of equally near faces, x before y before z).
struct PointNearest {
  double signed_distance = 0.0;  // m
  Vec3 on_surface;
  Vec3 normal = Vec3::UnitZ();
  int face = -1;  // the face of on_surface (SegmentPenetration's numbering), -1 on an edge
};
PointNearest PointBoxNearest(const Vec3& p, const Vec3& half);
PointNearest PointCylinderNearest(const Vec3& p, double radius, double half_length);

SegmentPenetration SegmentBoxPenetration(const Vec3& a, const Vec3& b, const Vec3& half);
SegmentPenetration SegmentCylinderPenetration(const Vec3& a, const Vec3& b, double radius, double half_length);

}  // namespace cablepath
