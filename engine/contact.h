// cablepath engine: contacts, the engine's extension point for obstacles.
//
// A ContactSource is called once per substep, after the prediction, with the predicted state; it
// appends one ContactPlane per contact (a plane through the obstacle's nearest point, the body's
// point on the other side or within a speculative margin). The step then keeps every body on
// the positive side of its planes with Coulomb friction (docs/MODEL.md, "Contacts"). The planes
// are inputs only: what the solver did with them (the normal and friction impulses) is returned
// in the StepResult (engine/solver.h). collision/'s CableContacts (FCL against a robot cell) is
// one implementation; a simulator embedding the solver supplies its own from its own geometry.
#pragma once

#include <vector>

#include "engine/chain.h"
#include "engine/math.h"

namespace cablepath {

// One contact against a static or moving obstacle, linearised as a plane for one substep.
struct ContactPlane {
  int body = -1;                          // dynamic body index
  Vec3 r_local = Vec3::Zero();            // m, contact point on the body, body frame
  Vec3 point = Vec3::Zero();              // m, closest point on the obstacle surface, world
  Vec3 normal = Vec3::UnitZ();            // unit, world, pointing from the obstacle to the body
  Vec3 obstacle_velocity = Vec3::Zero();  // m/s, world, of the obstacle surface point
  double friction = 0.0;                  // Coulomb coefficient mu
};

// Signed distance (m) of the contact point of `c` on its body from the contact plane: < 0 inside.
inline double ContactDepth(const ChainState& s, const ContactPlane& c) {
  return (s.p[c.body] + s.q[c.body] * c.r_local - c.point).dot(c.normal);
}

// Supplies contacts for the predicted state of a substep. One virtual call per substep (not per
// body): an implementation loops over the bodies itself.
class ContactSource {
 public:
  virtual ~ContactSource() = default;
  // Appends the contacts of `state` to `out` (which the caller has cleared). Each plane's body
  // must be a dynamic body of `model` (the step throws std::invalid_argument naming the plane and
  // the body otherwise). Must not allocate once warmed up if the step is to stay allocation-free
  // (`out` keeps its capacity from step to step).
  virtual void Detect(const ChainModel& model, const ChainState& state, std::vector<ContactPlane>& out) = 0;
};

}  // namespace cablepath
