// cablepath cable: a cable (one or more segments through guides, or a cantilever) as a chain
// model, its initial geometry, and its metrics.
//
// Discretisation (docs/MODEL.md, "Where the clamps sit"): a segment of S sub-segments spans the
// cable length S * l_ss between two clamp faces (the guide frames). The S sub-segments are
// dynamic bodies tiling that length; the guides are kinematic bodies at the clamp faces. Each
// internal joint lumps the compliance of one pitch of cable; a joint at a clamp face lumps half a
// pitch (the other half is held), so its springs and dampers are twice as stiff. This makes the
// chain a trapezoid-rule discretisation of the rod: its error against the continuum falls as 1/S^2.
//
// Frames: a sub-segment's x-axis runs along the cable; a guide's x-axis is the direction in which
// the cable passes through it (leaving guide A into the segment, arriving at guide B from it).
#pragma once

#include <vector>

#include "cable/properties.h"
#include "engine/chain.h"
#include "engine/solver.h"

namespace cablepath {

class Cable {
 public:
  // One segment between two guides (bodies 0 and S+1 kinematic). Throws std::invalid_argument
  // for S < 2.
  static Cable BetweenGuides(const CableProperties& props, int sub_segments, const Vec3& gravity);
  // Segments m = 0..k-1 of S_m sub-segments through k+1 guides: guide g is a kinematic body, and
  // segment m runs from guide m to guide m+1 (the paper's whole cable, Sec. 5.2).
  static Cable ThroughGuides(const CableProperties& props, const std::vector<int>& sub_segments, const Vec3& gravity);
  // Cantilever: a clamp (body 0) and S free sub-segments; an optional tip force (N, world) at
  // the free end and a tip torque (N m, world) on the last sub-segment.
  static Cable Cantilever(const CableProperties& props, int sub_segments, const Vec3& gravity,
                          const Vec3& tip_force = Vec3::Zero(), const Vec3& tip_torque = Vec3::Zero());

  const ChainModel& model() const { return model_; }
  const CableProperties& properties() const { return props_; }
  // Total number of sub-segments (all segments).
  int sub_segments() const { return static_cast<int>(sub_body_.size()); }
  int num_segments() const { return static_cast<int>(segment_sizes_.size()); }
  int num_guides() const { return static_cast<int>(guide_body_.size()); }
  const std::vector<int>& segment_sizes() const { return segment_sizes_; }
  // Body index of sub-segment k (0-based over the whole cable) and of guide g.
  int BodyOf(int sub_segment) const { return sub_body_[sub_segment]; }
  int GuideBody(int guide) const { return guide_body_[guide]; }
  // Rest centre distance and lumped cable length of joint j (m).
  double joint_rest_distance(int j) const { return rest_distance_[j]; }
  double joint_lumped_length(int j) const { return lumped_length_[j]; }

  // Initial poses of all bodies for guide poses X_WG (one per guide): each segment a smooth curve
  // of its arc length leaving guide m along +x and reaching guide m+1 along +x, twist spread
  // evenly. A segment whose guides are farther apart than its length is laid straight and
  // stretched (the stretch metric then reports it).
  // `bulge_roll` (rad, one per segment, or empty = 0): the bulge's direction turned by this angle
  // about the chord (to lay a segment around an obstacle instead of through it). Only a segment
  // long enough to need a bulge has one: `bulged` (may be null) is set to whether any segment
  // does, i.e. whether another bulge_roll could lay the cable differently.
  std::vector<Pose> InitialPoses(const std::vector<Pose>& X_WG, const std::vector<double>& bulge_roll = {},
                                 bool* bulged = nullptr) const;
  std::vector<Pose> InitialPoses(const Pose& X_WA, const Pose& X_WB) const {
    return InitialPoses(std::vector<Pose>{X_WA, X_WB});
  }
  // Initial poses of a cantilever clamped at X_WC: straight along +x_C.
  std::vector<Pose> StraightPoses(const Pose& X_WC) const;

 private:
  Cable(const CableProperties& props, std::vector<int> sizes, ChainModel model, std::vector<double> rest,
        std::vector<double> lumped, std::vector<int> sub_body, std::vector<int> guide_body);
  // Poses of one segment's sub-segments between two guide poses.
  // Returns whether the curve has a bulge (so depends on bulge_roll).
  bool LaySegment(const Pose& X_WA, const Pose& X_WB, int s, double bulge_roll, Pose* out) const;
  CableProperties props_;
  std::vector<int> segment_sizes_;
  ChainModel model_;
  std::vector<int> sub_body_, guide_body_;
  std::vector<double> rest_distance_;
  std::vector<double> lumped_length_;
};

// Per-step measurements along a cable (paper, Conditions 1-3).
struct CableMetrics {
  double max_stretch = 0.0;  // ratio (1 = rest), max over joints: centre distance / rest
  int max_stretch_joint = -1;
  double min_curvature_radius = 0.0;  // m, min over joints (infinity when straight)
  int min_curvature_joint = -1;
  double max_impulse = 0.0;  // N s, max over sub-segments of the normal contact impulse
  int max_impulse_sub_segment = -1;
};

// Stretch rate of joint j: |c_b - c_a| / rest distance (Condition 2).
double JointStretch(const Cable& seg, const ChainState& s, int j);
// Curvature radius at joint j: lumped length / turning angle between the x-axes of its two bodies
// (Condition 3); +infinity for a straight joint.
double JointCurvatureRadius(const Cable& seg, const ChainState& s, int j);
// All three conditions' quantities for the current state; impulses from the last step's result
// (none, i.e. zero, when `last_step` holds no impulses yet).
CableMetrics MeasureCable(const Cable& seg, const ChainState& s, const StepResult& last_step);

}  // namespace cablepath
