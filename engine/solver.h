// cablepath engine: the XPBD step of a chain with a direct (linear-time) joint solve.
//
// Step(model, state, options, workspace) advances one time step dt as `substeps` substeps, each
// a fixed sequence of named stages (docs/MODEL.md, "The step"):
//   1. Predict          explicit velocity/position update under gravity and constant loads;
//                       kinematic bodies move toward their targets.
//   2. DetectContacts   the optional ContactSource fills contact planes (collision module).
//   3. SolveJoints      all joint rows at once: the block-tridiagonal system of XPBD
//                       (J W J^T + alpha~) dlambda = rhs solved directly (Deul et al. 2018),
//   4. SolveContacts    non-penetration and Coulomb friction, projected per contact;
//                       stages 3 and 4 repeated `iterations` times (`contact_iterations` while
//                       contacts are active, then a final SolveJoints).
//   5. UpdateVelocities v = (x - x_prev) / h.
//   6. CheckState       finite and bounded, else a status naming step and body.
#pragma once

#include <vector>

#include "engine/chain.h"
#include "engine/cholesky6.h"

namespace cablepath {

// Options of a step. Units in comments; Validate() throws std::invalid_argument naming the field.
struct StepOptions {
  double dt = 1e-3;    // s, one step
  int substeps = 1;    // substeps per step, >= 1
  int iterations = 1;  // joint+contact iterations per substep, >= 1
  // Iterations per substep while any contact is active, >= iterations: joints and contacts are
  // alternated this many times and the substep ends with a joint solve, so that contact pushes
  // do not leave the stiff joints stretched.
  int contact_iterations = 4;
  double max_speed = 50.0;      // m/s, a body faster than this is reported as diverged
  double max_distance = 100.0;  // m, a body farther than this from the origin is diverged
  // m/s, the fastest a contact may push a body out of an obstacle (deep initial penetration is
  // resolved over several steps instead of at once).
  double max_depenetration_speed = 0.5;
  void Validate() const;
};

// One contact against a static or moving obstacle, linearised as a plane for one substep.
struct ContactPlane {
  int body = -1;                          // dynamic body index
  Vec3 r_local = Vec3::Zero();            // m, contact point on the body, body frame
  Vec3 point = Vec3::Zero();              // m, closest point on the obstacle surface, world
  Vec3 normal = Vec3::UnitZ();            // unit, world, pointing from the obstacle to the body
  Vec3 obstacle_velocity = Vec3::Zero();  // m/s, world, of the obstacle surface point
  double friction = 0.0;                  // Coulomb coefficient mu
  // Filled by the solver:
  double lambda_n = 0.0;  // kg m, accumulated normal multiplier this substep
  double lambda_t = 0.0;  // kg m, accumulated friction multiplier this substep (<= mu lambda_n)
};

// Signed distance (m) of the contact point of `c` on its body from the contact plane: < 0 inside.
inline double ContactDepth(const ChainState& s, const ContactPlane& c) {
  return (s.p[c.body] + s.q[c.body] * c.r_local - c.point).dot(c.normal);
}

// Supplies contacts for the predicted state of a substep (implemented by collision/).
class ContactSource {
 public:
  virtual ~ContactSource() = default;
  // Appends the contacts of `state` to `out` (which the caller has cleared). Must not allocate
  // once warmed up if the step is to stay allocation-free.
  virtual void Detect(const ChainModel& model, const ChainState& state, std::vector<ContactPlane>& out) = 0;
};

// Jacobian blocks of one joint: J_a = [[-rt, ba], [0, -g]], J_b = [[rt, bb], [0, g]] (rows: the
// constraint's translation then rotation; columns: dp then dtheta, world frame).
struct JointRows {
  Mat3 rt, ba, bb, g;
};

// Scratch memory of one simulation, sized once for a model; no allocation inside Step.
struct ChainWorkspace {
  explicit ChainWorkspace(const ChainModel& model);

  // Per body.
  std::vector<Vec3> p_prev;
  std::vector<Quat> q_prev;
  std::vector<Pose> kin_start;          // kinematic body pose at the start of the step
  std::vector<Mat3> inv_inertia_world;  // 1/(kg m^2), refreshed each joint solve
  std::vector<double> impulse;          // N s, normal contact impulse received in the last step
  // Per joint.
  std::vector<Vec6> lambda;       // accumulated multipliers this substep
  std::vector<Vec6> constraint;   // C(x)
  std::vector<Vec6> body_delta;   // (p - p_prev, rotation since substep start) per body
  std::vector<JointRows> rows;    // Jacobian blocks
  std::vector<Mat6> schur_solve;  // Y_j = L_j^{-1} E_j (E_j: off-diagonal block)
  std::vector<Cholesky6> factor;
  std::vector<Vec6> rhs, y, dlambda;  // y: forward-solved right-hand side z_j
  int factor_failed = -1;             // first joint whose S_j had a non-positive pivot, or -1
  // N and N m: joint reaction of the last substep; rotation part in frame a, translation part in
  // frame a, or in the world frame for joints with equal x, y, z springs (see EvaluateJoint).
  std::vector<Vec6> force;
  // Contacts.
  std::vector<ContactPlane> contacts;
};

// Advances `state` by options.dt. Returns state.status (also stored in the state). Once the status
// is not ok, further calls do nothing.
const SimStatus& Step(const ChainModel& model, ChainState& state, const StepOptions& options, ChainWorkspace& work,
                      ContactSource* contacts = nullptr);

// Joint constraint C_j (6) for the current poses: relative position (m; in body a's frame, or in the
// world frame when the joint's x, y, z springs are equal) and 2 vec(q_rest^* q_a^* q_b) (about
// 1 rad per rad for small angles).
void EvaluateJoint(const ChainModel& model, const ChainState& state, int j, Vec6& c);

}  // namespace cablepath
