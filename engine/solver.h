// cablepath engine: the XPBD step of a chain with a direct (linear-time) joint solve.
//
// Step(model, state, options, workspace) advances one time step dt as `substeps` substeps, each
// a fixed sequence of named stages (docs/MODEL.md, "The step"; each body's rotational inertia
// includes its joints' tension, docs/MODEL.md, "The joints' tension in the rotational inertia"):
//   1. Predict          explicit velocity/position update under gravity and constant loads;
//                       kinematic bodies move toward their targets.
//   2. DetectContacts   the optional ContactSource fills contact planes (engine/contact.h).
//   3. SolveJoints      all joint rows at once: the block-tridiagonal system of XPBD
//                       (J W J^T + alpha~) dlambda = rhs solved directly (Deul et al. 2018),
//   4. SolveContacts    non-penetration and Coulomb friction, projected per contact;
//                       stages 3 and 4 repeated `iterations` times (`contact_iterations` while
//                       contacts are active, then a final SolveJoints).
//   5. UpdateVelocities v = (x - x_prev) / h.
//   6. CheckState       finite and bounded, else a status naming step and body.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "engine/chain.h"
#include "engine/contact.h"

namespace cablepath {

// Options of a step. Units in comments; Validate() throws std::invalid_argument naming the field.
struct StepOptions {
  double dt = 1e-3;    // s, one step
  int substeps = 1;    // substeps per step, 1 to 1000
  int iterations = 1;  // joint+contact iterations per substep, 1 to 1000
  // Iterations per substep while any contact is active, >= iterations: joints and contacts are
  // alternated this many times and the substep ends with a joint solve, so that contact pushes
  // do not leave the stiff joints stretched. At most 1000.
  int contact_iterations = 4;
  double max_speed = 50.0;      // m/s, a body faster than this is reported as diverged
  double max_distance = 100.0;  // m, a body farther than this from the origin is diverged
  // m/s, the fastest a contact may push a body out of an obstacle (deep initial penetration is
  // resolved over several steps instead of at once).
  double max_depenetration_speed = 0.5;
  void Validate() const;
};

// Per contact of the last substep: what the solver applied (N s): the normal impulse lambda_n / h
// and the friction impulse lambda_t / h (bounded by mu times the normal multiplier at each of its
// updates, docs/MODEL.md), h the substep.
struct ContactImpulse {
  double normal = 0.0;
  double friction = 0.0;
};

// The outputs of a step, owned by the caller; Step sizes it for the model on first use and after
// that writes it in place (no allocation while the contact count stays within what it has seen).
struct StepResult {
  StepResult() = default;
  explicit StepResult(const ChainModel& model);  // sized for `model`, all zero

  SimStatus status;  // as returned by Step (and kept in the state)
  // [num_joints] N and N m: joint reaction (Eq. 1's force and torque) of the last substep,
  // f = lambda / h^2. Rotation part in body a's frame; translation part in body a's frame, or in
  // the world frame for joints with equal x, y, z springs (ChainModel::isotropic_translation).
  std::vector<Vec6> joint_force;
  // [num_bodies] N s: normal contact impulse each body received over the step (all substeps).
  std::vector<double> impulse;
  // The contact planes of the last substep, and what the solver applied to each.
  std::vector<ContactPlane> contacts;
  std::vector<ContactImpulse> contact_impulse;
};

class ChainWorkspace;
namespace internal {
struct Scratch;
Scratch& ScratchOf(ChainWorkspace& ws);  // engine/scratch.h (not installed)
}  // namespace internal

// The solver's scratch memory for one simulation, sized once for one model: no allocation inside
// Step. Opaque: its contents are the solver's business. One per simulation (per thread); a
// workspace is refused (std::invalid_argument) with a model other than the one it was built for.
class ChainWorkspace {
 public:
  ChainWorkspace();  // for no model: to be assigned one built for a model before use
  explicit ChainWorkspace(const ChainModel& model);
  ~ChainWorkspace();
  ChainWorkspace(ChainWorkspace&&) noexcept;
  ChainWorkspace& operator=(ChainWorkspace&&) noexcept;
  ChainWorkspace(const ChainWorkspace&) = delete;
  ChainWorkspace& operator=(const ChainWorkspace&) = delete;

  uint64_t model_id() const { return model_id_; }  // ChainModel::id() it was built for; 0 none
  // Throws std::invalid_argument unless this workspace was built for `model` and `state` has one
  // entry per body of it (naming the ids or the sizes).
  void CheckMatch(const ChainModel& model, const ChainState& state) const;

 private:
  friend internal::Scratch& internal::ScratchOf(ChainWorkspace& ws);
  std::unique_ptr<internal::Scratch> scratch_;
  uint64_t model_id_ = 0;
};

// Advances `state` by options.dt. Returns state.status (also stored in the state). Once the status
// is not ok, further calls do nothing. `contacts` may be null (no obstacles). Throws
// std::invalid_argument for a workspace built for another model, a state of another size, or a
// contact plane on a body that is not a dynamic body of the model.
const SimStatus& Step(const ChainModel& model, ChainState& state, const StepOptions& options, ChainWorkspace& work,
                      ContactSource* contacts = nullptr);
// The same step, also filling `result` (joint forces, contact impulses, status). The state it
// leaves is bit for bit the one of the call above.
const SimStatus& Step(const ChainModel& model, ChainState& state, const StepOptions& options, ChainWorkspace& work,
                      StepResult& result, ContactSource* contacts = nullptr);

// Chains stepped together: up to kBatchLanes chains of one model, their joint solves done at once
// in SIMD lanes (one chain per lane; AVX2 where the CPU has it, else SSE2). Each chain's step is
// bit for bit what Step gives it alone, on any CPU: a chain's result does not depend on the batch
// it was stepped in nor on the others in it.
inline constexpr int kBatchLanes = 4;

class BatchWorkspace;
namespace internal {
struct BatchScratch;
}  // namespace internal

// The scratch memory of one batch (kBatchLanes chains' worth), sized once for one model. Opaque.
// One per thread; refused with another model.
class BatchWorkspace {
 public:
  BatchWorkspace();  // for no model
  explicit BatchWorkspace(const ChainModel& model);
  ~BatchWorkspace();
  BatchWorkspace(BatchWorkspace&&) noexcept;
  BatchWorkspace& operator=(BatchWorkspace&&) noexcept;
  BatchWorkspace(const BatchWorkspace&) = delete;
  BatchWorkspace& operator=(const BatchWorkspace&) = delete;

  uint64_t model_id() const { return model_id_; }

 private:
  friend void StepBatch(const ChainModel&, std::span<ChainState* const>, const StepOptions&, BatchWorkspace&,
                        std::span<ContactSource* const>, std::span<StepResult* const>);
  std::unique_ptr<internal::BatchScratch> scratch_;
  uint64_t model_id_ = 0;
};

// Advances each of `states` (1 to kBatchLanes distinct chains of `model`) by options.dt, as Step
// does each alone; a state whose status is not ok is left as it is. `sources` and `results`: empty,
// or one per state (an entry may be null: no obstacles, no outputs). Throws std::invalid_argument
// (before any state changes) for 0 or more than kBatchLanes states, spans of other lengths, a null
// or repeated state, a state of another size or a workspace of another model; a contact source's
// plane on a body that is not a dynamic body throws as in Step (the batch's states are then
// part-way through the step). A batch with one chain to step (the others stopped, or none given)
// steps it with Step's one-chain kernels: the same bits, in less time than four lanes with one busy.
void StepBatch(const ChainModel& model, std::span<ChainState* const> states, const StepOptions& options,
               BatchWorkspace& work, std::span<ContactSource* const> sources = {},
               std::span<StepResult* const> results = {});

// Joint constraint C_j (6) for the current poses: relative position (m; in body a's frame, or in the
// world frame when the joint's x, y, z springs are equal) and 2 vec(q_rest^* q_a^* q_b) (about
// 1 rad per rad for small angles).
void EvaluateJoint(const ChainModel& model, const ChainState& state, int j, Vec6& c);

}  // namespace cablepath
