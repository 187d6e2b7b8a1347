// cablepath engine: the static equilibrium of a chain (the start state of a simulation).
//
// Equilibrate() finds the state where every free body's forces and torques balance: gravity and
// constant loads, the joints' Hooke springs (paper, Eq. 1, without its damping term: an
// equilibrium has no velocity) and contacts, with the kinematic bodies held where they are. It is
// a sequence of implicit (backward Euler) steps of the undamped chain, each from rest:
//   x_{k+1} = argmin_x  1/(2 h^2) |x - x_k|_M^2 + U(x),
//   U = 1/2 sum_j C_j^T K_j C_j - sum_i m_i g . x_i + sum_c U_c(x),
// a proximal Newton iteration on the potential energy U with the pseudo-step h as its step
// length. Each step is `inner_iterations` direct block-tridiagonal solves of all joints
// (engine/solver.h, SolveJoints) with the loads linearised about the current state, the joints'
// tension as a rotational stiffness (their geometric stiffness, as in the dynamic step) and the
// contacts inside them as stiff springs at their points on the bodies (U_c: quadratic in the
// depth, linear beyond contact_huber_depth; a contact's force and its moment, so each body's
// inverse mass is a 6x6 matrix). h grows after every accepted step (aiming each step's move at
// the trust radius), is cut when a step moves a body farther than the trust radius or raises U
// (a line search on the energy), and is shortened when successive moves swing back. A mode of stiffness k and mass m loses the factor 1 / (1 + k h^2 / m) per
// step, so the soft modes that creep for seconds under the paper's damping converge in a few
// steps (docs/MODEL.md, "The start state").
#pragma once

#include <limits>

#include "engine/chain.h"
#include "engine/solver.h"

namespace cablepath {

struct EquilibriumOptions {
  double first_step = 0.005;  // s, pseudo-time of the first implicit step
  double max_step = 0.5;      // s, largest pseudo-time step
  double max_time = 60.0;     // s, upper bound on the summed pseudo-time of the accepted steps
  int max_iterations = 400;   // implicit steps, accepted or retried
  // Converged when, after an accepted step, every free body's residual force (N) is below
  // force_tolerance and no point of any body within spin_radius of its axis moved more than
  // move_tolerance (m) in that step.
  double force_tolerance = 1e-6;  // N
  double move_tolerance = 1e-7;   // m
  double spin_radius = 0.005;     // m
  // m, a step that moves any body farther is retried with a shorter step: trust_radius while a
  // contact plane is in the step (at most the contact margin), free_trust_radius otherwise.
  double trust_radius = 0.002;
  double free_trust_radius = 0.008;
  // N/m, contacts as springs along their normals where a body is inside an obstacle's plane
  // (a weight of 4e-3 N, one sub-segment's, then sinks 4e-9 m).
  int inner_iterations = 2;  // joint solves per implicit step (Gauss-Newton iterations)
  double contact_stiffness = 1e6;
  double contact_huber_depth = 5e-4;  // m, beyond this depth the contact's push stays k * this
  void Validate() const;              // throws std::invalid_argument naming the field and value
};

struct EquilibriumReport {
  bool converged = false;
  int iterations = 0;  // implicit steps taken, accepted or retried
  int accepted = 0;
  double time = 0.0;  // s, summed pseudo-time of the accepted steps
  // Of the last accepted step: the largest residual force M dx / h^2 (N) and torque
  // I dtheta / h^2 (N m) over the free bodies (the net force on each body at the new state, to
  // the step's linearisation error), and the largest move (m).
  double residual_force = std::numeric_limits<double>::infinity();
  double residual_torque = std::numeric_limits<double>::infinity();
  double last_move = std::numeric_limits<double>::infinity();
};

// Potential energy U of the chain (J): joint springs plus gravity and constant forces.
double PotentialEnergy(const ChainModel& model, const ChainState& state);

// Moves `state` to the static equilibrium with its kinematic bodies fixed at their current poses;
// leaves velocities zero and the kinematic targets at the current poses. A non-finite state sets
// state.status (as Step does). `contacts` may be null. Throws std::invalid_argument for invalid
// options.
EquilibriumReport Equilibrate(const ChainModel& model, ChainState& state, const EquilibriumOptions& options,
                              ChainWorkspace& ws, ContactSource* contacts = nullptr);

}  // namespace cablepath
