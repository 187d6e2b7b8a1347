#include "cable/cantilever.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cable/elastica.h"
#include "cable/cable.h"
#include "engine/settle.h"

namespace cablepath {

void CantileverRun::Validate(const CableProperties& props) const {
  auto bad = [](const std::string& name, double v, const char* why) {
    std::ostringstream os;
    os << "invalid cantilever " << name << " = " << v << " (" << why << ")";
    throw std::invalid_argument(os.str());
  };
  props.Validate();
  step.Validate();
  if (!(std::isfinite(length) && length > 0)) bad("length [m]", length, "must be > 0");
  const double n = length / props.pitch;
  if (std::abs(n - std::round(n)) > 1e-6 || std::round(n) < 2)
    bad("length [m]", length, "must be a multiple of the sub-segment pitch, at least 2 pitches");
  // The scenario's bound on a segment (optimize/scenario.h, ScenarioLimits): the cable is
  // allocated before it is stepped.
  if (n > kMaxSubSegmentsPerSegment + 0.5) bad("length [m]", length, "at most 10 000 sub-segment pitches");
  if (!(std::isfinite(tip_load) && tip_load >= 0)) bad("tip load [N]", tip_load, "must be >= 0");
  if (!(std::isfinite(gravity) && gravity >= 0)) bad("gravity [m/s^2]", gravity, "must be >= 0");
  if (!(std::isfinite(max_time) && max_time > 0)) bad("max_time [s]", max_time, "must be > 0");
  if (!(max_time / step.dt <= 1e7)) bad("max_time [s]", max_time, "at most 10^7 steps of dt");
}

CantileverResult RunCantilever(const CableProperties& props, const CantileverRun& run) {
  run.Validate(props);
  // The reference first: loads it cannot resolve are refused before the settling is run.
  const ElasticaSolution ref = SolveCantileverElastica(run.length, props.BendingRigidity(),
                                                       props.mass_per_length * run.gravity, run.tip_load);
  CantileverResult r;
  r.sub_segments = static_cast<int>(std::lround(run.length / props.pitch));
  const Cable seg = Cable::Cantilever(props, r.sub_segments, Vec3(0, 0, -run.gravity), Vec3(0, 0, -run.tip_load));
  ChainState state = ChainState::AtRest(seg.StraightPoses(Pose{}));
  ChainWorkspace ws(seg.model());
  // Settled once every body is slower than speed_tol over 40 ms (20 steps of the default 2 ms):
  // counted in steps, a step of 1e-8 s once "settled" after 0.2 us, before the cable had sagged.
  // (Formed in double and capped at the run's own steps, past which it cannot settle anyway.)
  const double calm = std::min(std::ceil(0.04 / run.step.dt - 1e-9), run.max_time / run.step.dt + 1.0);
  const int calm_steps = std::max(20, static_cast<int>(calm));
  r.settled = Settle(seg.model(), state, run.step, ws, run.max_time, run.speed_tol, calm_steps);
  r.settle_time = state.time;
  r.status = state.status;
  const int last = seg.BodyOf(r.sub_segments - 1);
  const Vec3 tip = state.p[last] + state.q[last] * Vec3(0.5 * props.pitch, 0, 0);
  r.tip_drop = -tip.z();
  r.tip_reach = tip.x();
  r.reference_drop = ref.tip_drop;
  r.reference_reach = ref.tip_reach;
  return r;
}

}  // namespace cablepath
