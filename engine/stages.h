// cablepath engine (internal): the named stages of the step (engine/solver.h), on one ChainState:
// shared by the step and by the static equilibrium solve (engine/equilibrium.h). The step runs
// stage 3's dynamic solve on its arrays (engine/joint_core.h) and stages 1, 4, 5 and 6 there too
// (engine/body_stages.h, engine/contact_pass.h: the same bits), and these forms where a stage
// needs the chain's own state (a constant load's torque, a stop). Not installed: not part
// of the API.
#pragma once

#include "engine/scratch.h"

namespace cablepath::stages {

using internal::Scratch;

// The joints' tension as a rotational stiffness per body (their geometric stiffness,
// engine/solver.cpp), from the state `s`, into ws.tension_stiffness: for Predict (with
// ws.substep_h set, it uses (I_world + h^2 K)^-1 for a constant load's torque) and for the static
// solve (which adds h^2 K into its own W). The dynamic joint solve forms the same K from the
// substep's starting poses itself (engine/joint_core.h), and SolveContacts uses its inverse mass.
void TensionStiffness(const ChainModel& m, const ChainState& s, Scratch& ws);
// Stage 1. Saves the poses as the substep's start; free bodies take an explicit step under
// gravity and constant loads, kinematic bodies move a fraction `frac` of the way to their target.
void Predict(const ChainModel& m, ChainState& s, Scratch& ws, double h, double frac);
// Stage 3. One linearised solve of every joint row at once (block-tridiagonal, direct): per joint
// along the chain, AssembleJoint (S_j's blocks, the right-hand side, the coupling E_j to the next
// joint) then FactorJoint (Schur complement of the joints before, Cholesky, forward solve);
// BackSubstitute (dlambda, back along the chain); the corrections (dx = W J^T dlambda on every
// free body). The dynamic solve is engine/joint_core.h's (its multipliers in ws.core), the
// static one engine/solver.cpp's Eigen blocks (in ws.dlambda).
// `damped` = false drops Eq. 1's damping term (the static solve: equilibrium has no velocity).
// The static solve's terms (engine/equilibrium.cpp). Per body: `external_move`, a move the solve
// adds and linearises about instead of predicting it (dp, then a world rotation vector; zero for
// kinematic bodies); `inv_mass` (required), each body's world-frame 6x6 inverse mass W (columns
// dp, dtheta) that replaces diag(1/m, I^-1): with the joints' tension and the contacts as stiff
// springs at their lever arms, W = (diag(m I, I_w + h^2 K_t) + h^2 sum k J_c J_c^T)^-1.
// `dense`: per body, whether W has a contact's coupling; where not, W must be
// diag(1/m I, (I_w + h^2 K_t)^-1) exactly, and the solve takes its blocks as such (null: every
// W dense).
struct StaticTerms {
  const std::vector<Vec6>* external_move = nullptr;
  const std::vector<Mat6>* inv_mass = nullptr;
  const std::vector<char>* dense = nullptr;
};
// `statics` given: the static solve's step (damping off).
void SolveJoints(const ChainModel& m, ChainState& s, Scratch& ws, double h, bool damped,
                 const StaticTerms* statics = nullptr);
// Stage 4. Non-penetration and Coulomb friction for ws.contacts (multipliers in ws.contact_lambda),
// at most `max_push` (m) of depenetration per substep beyond the obstacle's own approach, with the
// rotational inverse inertias in ws.inv_inertia_world. Returns whether any contact pushes (a
// normal multiplier > 0) after the pass. (The step's is engine/contact_pass.h's Pass; this form
// is the one that is tested against.)
bool SolveContacts(const ChainModel& m, ChainState& s, Scratch& ws, double h, double max_push);
// Stage 5. v = (x - x_prev) / h (the step's is engine/body_stages.h's Velocities; this form is
// the one that is tested against).
void UpdateVelocities(const ChainModel& m, ChainState& s, const Scratch& ws, double h);
// Stage 6. Finite and bounded, else s.status names the step and body.
void CheckState(const ChainModel& m, ChainState& s, const StepOptions& o);

}  // namespace cablepath::stages

namespace cablepath::internal {
// The step's kernels (engine/solver.cpp: the joint solve's core and the per-body stages, for one
// chain and for four lanes) and the initial curve's trace (cable/cable.cpp): whether the CPU runs
// their AVX2 build, and, for tests, which build Step, StepBatch and Cable::InitialPoses use (-1:
// by the CPU, 0: the x86-64 baseline, 1: AVX2; not thread-safe: set it before stepping);
// UseAvx2Kernels says which is in use.
bool Avx2KernelsAvailable();
void ForceKernelBuild(int which);
bool UseAvx2Kernels();
}  // namespace cablepath::internal
