// cablepath engine: settling a chain by its own damped dynamics (the kinematic bodies held).
#pragma once

#include "engine/chain.h"
#include "engine/contact.h"
#include "engine/solver.h"

namespace cablepath {

// Runs steps with every kinematic body held at its target until the fastest body is slower than
// `speed_tol` (m/s) for `calm_steps` steps in a row, or `max_time` (s) has passed. A body's speed
// is the larger of its centre's and |omega| * spin_radius (m). Returns whether it settled; the
// state's status tells a divergence. `result`, when given, holds the last step's outputs.
// For the static equilibrium in a few implicit steps instead, see Equilibrate
// (engine/equilibrium.h).
bool Settle(const ChainModel& model, ChainState& state, const StepOptions& options, ChainWorkspace& ws, double max_time,
            double speed_tol = 1e-5, int calm_steps = 20, ContactSource* contacts = nullptr, double spin_radius = 0.005,
            StepResult* result = nullptr);

// Settle's loop for a caller that steps the chain itself, for example with other chains in a
// StepBatch (each lane steps as Step does): while !Done(), Hold(), one step of the state, then
// Stepped(). Settle is this loop with Step; the same steps give the same state and result.
class SettleLoop {
 public:
  SettleLoop(const ChainModel& model, ChainState& state, double max_time, double speed_tol = 1e-5, int calm_steps = 20,
             double spin_radius = 0.005);
  // Whether the loop has ended: the time is up, the chain has settled, or a step failed.
  bool Done() const { return over_ || !(state_.time < t_end_); }
  // Before a step: each kinematic body's target is its pose (held).
  void Hold();
  // After a step: a failed step ends the loop unsettled; else the calm count goes on.
  void Stepped();
  bool settled() const { return settled_; }

 private:
  const ChainModel& model_;
  ChainState& state_;
  double t_end_;
  double speed_tol_;
  int calm_steps_;
  double spin_radius_;
  int calm_ = 0;
  bool over_ = false, settled_ = false;
};

}  // namespace cablepath
