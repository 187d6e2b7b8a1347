#include "engine/settle.h"

#include <algorithm>

namespace cablepath {

SettleLoop::SettleLoop(const ChainModel& model, ChainState& state, double max_time, double speed_tol, int calm_steps,
                       double spin_radius)
    : model_(model),
      state_(state),
      t_end_(state.time + max_time),
      speed_tol_(speed_tol),
      calm_steps_(calm_steps),
      spin_radius_(spin_radius) {}

void SettleLoop::Hold() {
  for (int i = 0; i < model_.num_bodies(); ++i)
    if (model_.kinematic(i)) state_.kinematic_target[i] = Pose{state_.p[i], state_.q[i]};
}

void SettleLoop::Stepped() {
  if (!state_.status.ok()) {
    over_ = true;
    return;
  }
  // Speed of a body: its centre's, or a point one body radius off its axis spinning, if larger.
  double vmax = 0.0;
  for (int i = 0; i < model_.num_bodies(); ++i)
    vmax = std::max({vmax, state_.v[i].norm(), state_.w[i].norm() * spin_radius_});
  calm_ = vmax < speed_tol_ ? calm_ + 1 : 0;
  if (calm_ >= calm_steps_) over_ = settled_ = true;
}

bool Settle(const ChainModel& model, ChainState& state, const StepOptions& options, ChainWorkspace& ws, double max_time,
            double speed_tol, int calm_steps, ContactSource* contacts, double spin_radius, StepResult* result) {
  SettleLoop loop(model, state, max_time, speed_tol, calm_steps, spin_radius);
  while (!loop.Done()) {
    loop.Hold();
    if (result != nullptr)
      Step(model, state, options, ws, *result, contacts);
    else
      Step(model, state, options, ws, contacts);
    loop.Stepped();
  }
  return loop.settled();
}

}  // namespace cablepath
