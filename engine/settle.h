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

}  // namespace cablepath
