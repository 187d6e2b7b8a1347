// cablepath collision: contacts between a cable's sub-segments and the obstacles of a
// CollisionWorld, detected with FCL; the engine's ContactSource (engine/contact.h) for one
// simulation, and an example of that extension point.
//
// Each sub-segment is a capsule of the cable's radius around the segment between its two joint
// points (one pitch long), so neighbouring capsules form a continuous tube. A broad phase (the
// cable's bounding box, then each sub-segment's bounding sphere, against every obstacle's world
// AABB) leaves far obstacles at no cost; the narrow phase is the distance of the capsule's axis,
// in closed form for boxes and cylinders (a search for cylinders), an FCL distance query for
// other shapes, with contacts created up to `margin` before touching (speculative, so that a
// moving cable cannot tunnel). An axis inside a box or cylinder gets its deepest point (closed
// form), inside a mesh FCL's collision query; for boxes and cylinders each end of the axis within
// the margin gets a plane too (Detect's stages: broad phase, primitive shapes, FCL, penetration,
// the ends).
#pragma once

#include <memory>
#include <vector>

#include "cable/cable.h"
#include "collision/world.h"
#include "engine/solver.h"

namespace fcl {
template <typename S>
class CollisionObject;
}  // namespace fcl

namespace cablepath {

struct ContactOptions {
  double margin = 0.002;  // m, speculative contact distance
  double friction = 0.3;  // Coulomb coefficient
  // Fault injection for the reliability tests (docs/RELIABILITY.md): every narrow-phase query
  // counts as failed and gives no contact. Never set from a scenario.
  bool inject_query_failures = false;
  void Validate() const;
};

class CableContacts final : public ContactSource {
 public:
  // `world` is shared and read-only; this object owns per-simulation FCL objects and requests.
  CableContacts(std::shared_ptr<const CollisionWorld> world, const Cable& cable, const ContactOptions& options);
  ~CableContacts() override;

  // Sub-segment (cable index k) never touches obstacle o.
  void Exclude(int sub_segment, int obstacle);
  // Poses of the robot links at the end of the coming step (X_WL from ForwardKinematics) and the
  // step length (s), for the obstacles' velocities. Fixtures never move.
  void SetLinkPoses(const std::vector<Pose>& X_WL, double dt);
  void Detect(const ChainModel& model, const ChainState& state, std::vector<ContactPlane>& out) override;

  // Diagnostics of the last Detect: narrow-phase queries run.
  int last_narrow_queries() const { return narrow_queries_; }
  // Queries FCL could not answer (exception or non-finite result), over this object's life.
  int64_t failed_queries() const { return failed_queries_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int narrow_queries_ = 0;
  int64_t failed_queries_ = 0;
};

}  // namespace cablepath
