// cablepath's own solver on the two scenes (engine/solver.h, the same Step the simulator runs).
#include <chrono>
#include <cmath>

#include "bench/peers/scene.h"
#include "cable/cable.h"

namespace cablepath::peers {
namespace {

StepOptions Options(const Setting& s) {
  StepOptions o;
  o.dt = s.dt;
  o.iterations = s.iterations;
  o.contact_iterations = std::max(4, s.iterations);
  return o;
}

Outcome RunCantilever(const CantileverScene& sc, const Setting& set, double cap) {
  const Cable cable = Cable::Cantilever(sc.props, kSubSegments, Vec3(0, 0, -sc.gravity));
  ChainState state = ChainState::AtRest(cable.StraightPoses(Pose{}));
  ChainWorkspace ws(cable.model());
  const StepOptions opt = Options(set);
  const long steps = std::lround(sc.duration / set.dt);
  Outcome out;
  const LoopTimer timer;
  for (long i = 0; i < steps; ++i) {
    if (!Step(cable.model(), state, opt, ws).ok()) {
      out.failure = state.status.message;
      return out;
    }
    if ((i & 255) == 255 && timer.TooSlow(i, steps, cap)) {
      out.failure = "too slow";
      return out;
    }
  }
  out.wall_s = timer.Elapsed();
  out.sim_s = steps * set.dt;
  const int last = cable.BodyOf(kSubSegments - 1);
  out.tip = state.p[last] + state.q[last] * Vec3(0.5 * sc.props.pitch, 0, 0);
  out.ok = true;
  return out;
}

Outcome RunHanging(const HangingScene& sc, const Setting& set, double cap) {
  const Cable cable = Cable::BetweenGuides(sc.props, kSubSegments, Vec3(0, 0, -sc.gravity));
  ChainState state = ChainState::AtRest(sc.start);
  ChainWorkspace ws(cable.model());
  const StepOptions opt = Options(set);
  const int guide_b = cable.GuideBody(1);
  const long steps = std::lround(sc.duration() / set.dt);
  const long per_sample = std::lround(sc.sample_dt / set.dt);
  Outcome out;
  const LoopTimer timer;
  for (long i = 0; i < steps; ++i) {
    state.kinematic_target[guide_b] = sc.GuideB((i + 1) * set.dt);
    if (!Step(cable.model(), state, opt, ws).ok()) {
      out.failure = state.status.message;
      return out;
    }
    if ((i + 1) % per_sample == 0) {
      std::vector<Vec3> c(kSubSegments);
      for (int k = 0; k < kSubSegments; ++k) c[k] = state.p[cable.BodyOf(k)];
      out.samples.push_back(std::move(c));
    }
    if ((i & 255) == 255 && timer.TooSlow(i, steps, cap)) {
      out.failure = "too slow";
      return out;
    }
  }
  out.wall_s = timer.Elapsed();
  out.sim_s = steps * set.dt;
  out.ok = true;
  return out;
}

}  // namespace

Engine CablepathEngine() {
  Engine e;
  e.name = "cablepath";
  for (double dt : {20e-3, 10e-3, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5})
    e.settings.push_back(Setting{dt, 1, 0, "XPBD direct, 1 substep"});
  e.cantilever = RunCantilever;
  e.hanging = RunHanging;
  return e;
}

}  // namespace cablepath::peers
