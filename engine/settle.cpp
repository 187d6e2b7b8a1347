#include "engine/settle.h"

#include <algorithm>

namespace cablepath {

bool Settle(const ChainModel& model, ChainState& state, const StepOptions& options, ChainWorkspace& ws, double max_time,
            double speed_tol, int calm_steps, ContactSource* contacts, double spin_radius, StepResult* result) {
  int calm = 0;
  const double t_end = state.time + max_time;
  while (state.time < t_end) {
    for (int i = 0; i < model.num_bodies(); ++i)
      if (model.kinematic(i)) state.kinematic_target[i] = Pose{state.p[i], state.q[i]};
    const SimStatus& st = result != nullptr ? Step(model, state, options, ws, *result, contacts)
                                            : Step(model, state, options, ws, contacts);
    if (!st.ok()) return false;
    // Speed of a body: its centre's, or a point one body radius off its axis spinning, if larger.
    double vmax = 0.0;
    for (int i = 0; i < model.num_bodies(); ++i)
      vmax = std::max({vmax, state.v[i].norm(), state.w[i].norm() * spin_radius});
    calm = vmax < speed_tol ? calm + 1 : 0;
    if (calm >= calm_steps) return true;
  }
  return false;
}

}  // namespace cablepath
