#include "sim/cable_run.h"
#include "engine/settle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace cablepath {

const char* RunStatusName(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kFailed:
      return "failed";
    case RunStatus::kTooShort:
      return "too_short";
    case RunStatus::kNotSettled:
      return "not_settled";
    case RunStatus::kContactQueryFailed:
      return "contact_query_failed";
    case RunStatus::kCrashed:
      return "crashed";
  }
  return "unknown";
}

bool ParseRunStatus(const std::string& name, RunStatus* s) {
  for (RunStatus c : {RunStatus::kOk, RunStatus::kDiverged, RunStatus::kFailed, RunStatus::kTooShort,
                      RunStatus::kNotSettled, RunStatus::kContactQueryFailed, RunStatus::kCrashed})
    if (name == RunStatusName(c)) {
      *s = c;
      return true;
    }
  return false;
}

void RunOptions::Validate() const {
  step.Validate();
  contact.Validate();
  equilibrium.Validate();
  if (!(std::isfinite(settle_time) && settle_time >= 0.0)) {
    std::ostringstream os;
    os << "invalid settle_time [s] = " << settle_time;
    throw std::invalid_argument(os.str());
  }
  if (!gravity.allFinite()) {
    std::ostringstream os;
    os << "invalid gravity [m/s^2] = (" << gravity.transpose() << ")";
    throw std::invalid_argument(os.str());
  }
  if (guide_exclusion < 0) throw std::invalid_argument("invalid guide_exclusion = " + std::to_string(guide_exclusion));
}

namespace {

std::vector<Pose> GuidePoses(const std::vector<Pose>& X_WL, const std::vector<GuideFrame>& g) {
  std::vector<Pose> out(g.size());
  for (size_t i = 0; i < g.size(); ++i) out[i] = X_WL[g[i].link] * g[i].X_LG;
  return out;
}

// Which sub-segment may touch which obstacle: sub-segments next to a guide never touch that
// guide's own link, and the scenario's ignored obstacles touch nothing.
void ConfigureContacts(const CollisionWorld& world, const std::vector<GuideFrame>& guides,
                       const std::vector<int>& sub_segments, const RunOptions& options, CableContacts& contacts) {
  int total = 0;
  for (int s : sub_segments) total += s;
  const int num_segments = static_cast<int>(sub_segments.size());
  for (int g = 0; g < static_cast<int>(guides.size()); ++g) {
    const std::vector<int> obstacles = world.ObstaclesOfLink(guides[g].link);
    int first = 0;
    for (int m = 0; m < g; ++m) first += sub_segments[m];
    for (int e = 0; e < options.guide_exclusion; ++e) {
      for (int o : obstacles) {
        if (g > 0 && first - 1 - e >= 0) contacts.Exclude(first - 1 - e, o);  // arriving segment
        if (g < num_segments && first + e < total) contacts.Exclude(first + e, o);
      }
    }
  }
  for (int o = 0; o < world.num_obstacles(); ++o)
    for (const std::string& ignored : options.ignored_obstacles)
      if (world.obstacles()[o].owner == ignored)
        for (int k = 0; k < total; ++k) contacts.Exclude(k, o);
}

struct SettleResult {
  bool settled = false;
  int iterations = 0;
  double residual = 0.0, last_move = 0.0;
  int touching = 0;  // sub-segments inside an obstacle's contact plane where settling ended
};

// The start state of one cable at rest between its guides (docs/MODEL.md, "The start state"):
// the initial curve laid around the obstacles, then the static equilibrium (Equilibrate); where
// that does not converge, the damped dynamics for a tenth of settle_s and the static solve again;
// where that still does not converge, the damped dynamics for at most settle_s, until no point
// moves more than the move tolerance in a step. Leaves the state at rest with time and step 0.
// `last_step` (may be null) receives the outputs of the dynamics' last step.
SettleResult SettleStart(const Cable& cable, const Pose& X_WA, const Pose& X_WB, ChainState& state, ChainWorkspace& ws,
                         CableContacts& contacts, const RunOptions& options, StepResult* last_step) {
  SettleResult r;
  std::vector<ContactPlane> planes;
  // The initial curve: of the bulge turned about the chord in steps of 45 deg, the first that
  // penetrates the obstacles least (summed depth), so that the cable is laid around the arm
  // rather than through it, where the equilibrium solve could not free it.
  double best_depth = INFINITY;
  for (int k = 0; k < 8 && best_depth > 0.0; ++k) {
    ChainState trial = ChainState::AtRest(cable.InitialPoses({X_WA, X_WB}, {k * M_PI / 4}));
    planes.clear();
    contacts.Detect(cable.model(), trial, planes);
    double depth = 0.0;
    for (const ContactPlane& c : planes) depth += std::max(0.0, -ContactDepth(trial, c));
    if (depth < best_depth) {
      best_depth = depth;
      state = std::move(trial);
    }
  }
  // 1. The static solve from the initial curve.
  EquilibriumReport eq = Equilibrate(cable.model(), state, options.equilibrium, ws, &contacts);
  r.iterations = eq.iterations;
  StepOptions settle_step = options.step;
  settle_step.dt = options.equilibrium.first_step;
  // 2. Far from equilibrium (a long cable's initial curve turned and twisted between its guides,
  // or laid against the arm) the static solve's linearisation holds only for short steps: the
  // damped dynamics first take out the large motion, for a tenth of settle_s, and the static
  // solve then finishes from there.
  if (!eq.converged && state.status.ok()) {
    Settle(cable.model(), state, settle_step, ws, 0.1 * options.settle_time, 0.0, 1, &contacts,
           options.equilibrium.spin_radius, last_step);
    r.iterations += static_cast<int>(state.step);
    state.step = 0;
    if (state.status.ok()) {
      eq = Equilibrate(cable.model(), state, options.equilibrium, ws, &contacts);
      r.iterations += eq.iterations;
    }
  }
  r.residual = eq.residual_force;
  r.last_move = eq.last_move;
  r.settled = eq.converged;
  // 3. Still not converged: the damped dynamics until no point moves more than the move
  // tolerance in a step, for at most settle_s.
  if (!r.settled && state.status.ok()) {
    r.settled = Settle(cable.model(), state, settle_step, ws, options.settle_time,
                       options.equilibrium.move_tolerance / settle_step.dt, 20, &contacts,
                       options.equilibrium.spin_radius, last_step);
    r.iterations += static_cast<int>(state.step);
  }
  if (!r.settled) {
    planes.clear();
    contacts.Detect(cable.model(), state, planes);
    std::vector<char> touches(cable.model().num_bodies(), 0);
    for (const ContactPlane& c : planes)
      if (ContactDepth(state, c) <= 0.0) touches[c.body] = 1;
    for (char t : touches) r.touching += t;
  }
  for (int i = 0; i < cable.model().num_bodies(); ++i) {
    state.v[i].setZero();
    state.w[i].setZero();
  }
  state.time = 0.0;
  state.step = 0;
  return r;
}

}  // namespace

std::vector<std::vector<Pose>> LinkPosesOverMotion(const RobotModel& robot, const Motion& motion) {
  std::vector<std::vector<Pose>> out;
  out.reserve(motion.q.size());
  for (const Eigen::VectorXd& q : motion.q) out.push_back(robot.ForwardKinematics(q));
  return out;
}

RunRecord RunCable(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                   const CableProperties& props, const std::vector<GuideFrame>& guides,
                   const std::vector<int>& sub_segments, const Motion& motion, const RunOptions& options,
                   const StepObserver& observer, const std::vector<std::vector<Pose>>* link_poses, StartState* start) {
  options.Validate();
  if (guides.size() != sub_segments.size() + 1)
    throw std::invalid_argument("cable run: " + std::to_string(guides.size()) + " guides for " +
                                std::to_string(sub_segments.size()) + " segments");
  if (motion.q.size() < 2) throw std::invalid_argument("cable run: motion '" + motion.name + "' is empty");
  if (std::abs(motion.dt - options.step.dt) > 1e-12) {
    std::ostringstream os;
    os << "cable run: motion '" << motion.name << "' is sampled at " << motion.dt << " s, the step is "
       << options.step.dt << " s";
    throw std::invalid_argument(os.str());
  }
  for (const GuideFrame& g : guides)
    if (g.link < 0 || g.link >= static_cast<int>(robot.links.size()))
      throw std::invalid_argument("cable run: guide '" + g.name + "' has no link");
  if (link_poses && link_poses->size() != motion.q.size())
    throw std::invalid_argument("cable run: link poses for " + std::to_string(link_poses->size()) +
                                " samples, motion '" + motion.name + "' has " + std::to_string(motion.q.size()));

  const Cable cable = Cable::ThroughGuides(props, sub_segments, options.gravity);
  CableContacts contacts(world, cable, options.contact);
  ConfigureContacts(*world, guides, sub_segments, options, contacts);
  // Queries FCL could not answer in the start states of the segments settled on their own.
  int64_t settle_failed_queries = 0;
  RunRecord rec;
  // Every return passes here: a run in which a contact query failed (no impulse where there may
  // have been one) is not trusted (kContactQueryFailed), whatever else it recorded.
  auto finish = [&](RunRecord& r) -> RunRecord& {
    r.failed_contact_queries = contacts.failed_queries() + settle_failed_queries;
    if (r.failed_contact_queries > 0 && r.status != RunStatus::kContactQueryFailed) {
      std::ostringstream os;
      os << r.failed_contact_queries << " contact queries failed (FCL gave an exception or a non-finite result)";
      if (r.status != RunStatus::kOk) os << "; then " << RunStatusName(r.status) << ": " << r.message;
      r.status = RunStatus::kContactQueryFailed;
      r.message = os.str();
    }
    return r;
  };
  rec.min_curvature.value = std::numeric_limits<double>::infinity();
  const double dt = options.step.dt;
  std::vector<Pose> X_WL = link_poses ? link_poses->front() : robot.ForwardKinematics(motion.q.front());
  {
    const std::vector<Pose> X_WG = GuidePoses(X_WL, guides);
    for (size_t m = 0; m < sub_segments.size(); ++m) {
      const double stretch = (X_WG[m + 1].p - X_WG[m].p).norm() / (sub_segments[m] * props.pitch);
      if (stretch > rec.max_stretch.value) rec.max_stretch = {stretch, 0.0, -1};
    }
    if (rec.max_stretch.value >= 1.0) {
      rec.status = RunStatus::kTooShort;
      rec.stopped_early = true;
      rec.message = "too short to reach between its guides at Theta(0)";
      return finish(rec);
    }
    rec.max_stretch = Extreme{};
  }
  const std::vector<Pose> X_WG0 = GuidePoses(X_WL, guides);
  ChainState state = ChainState::AtRest(cable.InitialPoses(X_WG0));
  ChainWorkspace ws(cable.model());
  StepResult step(cable.model());  // the outputs of the last step
  contacts.SetLinkPoses(X_WL, dt);
  contacts.SetLinkPoses(X_WL, dt);  // twice: no obstacle velocity at rest
  auto fail = [&](const SimStatus& st, const char* phase) {
    rec.status = RunStatus::kDiverged;
    rec.message = std::string(phase) + ": " + st.message;
    rec.steps = state.step;
    return finish(rec);
  };
  // The start state: the static equilibrium at Theta(0), contacts included. The guides are
  // kinematic, so segments do not act on each other: each is settled on its own, and a cable of
  // several segments (Sec. 5.2's whole cable) starts from exactly its segments' start states.
  const bool reuse = start != nullptr && start->valid && start->q0.size() == motion.q.front().size() &&
                     start->q0 == motion.q.front() &&
                     static_cast<int>(start->poses.size()) == cable.model().num_bodies();
  SettleResult settle;
  if (reuse) {
    for (int i = 0; i < cable.model().num_bodies(); ++i) {
      state.p[i] = start->poses[i].p;
      state.q[i] = start->poses[i].q;
    }
    settle.settled = start->settled;
    settle.iterations = start->settle_iterations;
    settle.residual = start->settle_residual;
    settle_failed_queries = start->failed_contact_queries;
    if (start->diverged) {
      rec.settle_iterations = settle.iterations;
      rec.settle_residual = settle.residual;
      rec.status = RunStatus::kDiverged;
      rec.message = start->message;
      return finish(rec);
    }
  } else {
    if (cable.num_segments() == 1) {
      settle = SettleStart(cable, X_WG0[0], X_WG0[1], state, ws, contacts, options, &step);
    } else {
      settle.settled = true;
      int first = 0;
      for (int m = 0; m < cable.num_segments() && settle.settled; ++m) {
        const Cable one = Cable::ThroughGuides(props, {sub_segments[m]}, options.gravity);
        CableContacts one_contacts(world, one, options.contact);
        ConfigureContacts(*world, {guides[m], guides[m + 1]}, {sub_segments[m]}, options, one_contacts);
        one_contacts.SetLinkPoses(X_WL, dt);
        one_contacts.SetLinkPoses(X_WL, dt);
        ChainState one_state;
        ChainWorkspace one_ws(one.model());
        const SettleResult r = SettleStart(one, X_WG0[m], X_WG0[m + 1], one_state, one_ws, one_contacts, options,
                                           nullptr);
        settle_failed_queries += one_contacts.failed_queries();
        if (!one_state.status.ok()) state.status = one_state.status;
        settle.settled = r.settled && one_state.status.ok();
        settle.iterations += r.iterations;
        settle.residual = std::max(settle.residual, r.residual);
        settle.last_move = std::max(settle.last_move, r.last_move);
        settle.touching += r.touching;
        for (int k = 0; k < sub_segments[m]; ++k) {
          state.p[cable.BodyOf(first + k)] = one_state.p[one.BodyOf(k)];
          state.q[cable.BodyOf(first + k)] = one_state.q[one.BodyOf(k)];
        }
        first += sub_segments[m];
      }
    }
  }
  rec.settle_iterations = settle.iterations;
  rec.settle_residual = settle.residual;
  if (start != nullptr && !reuse) {
    start->valid = true;
    start->q0 = motion.q.front();
    start->settled = settle.settled && state.status.ok();
    start->diverged = !state.status.ok();
    start->settle_iterations = settle.iterations;
    start->settle_residual = settle.residual;
    // So far only the settle has queried: the whole cable's own contacts, or its segments'.
    start->failed_contact_queries = contacts.failed_queries() + settle_failed_queries;
    start->poses.resize(cable.model().num_bodies());
    for (int i = 0; i < cable.model().num_bodies(); ++i) start->poses[i] = Pose{state.p[i], state.q[i]};
  }
  if (!state.status.ok()) {
    fail(state.status, "settling");
    if (start != nullptr && !reuse) start->message = rec.message;
    return finish(rec);
  }
  if (!settle.settled) {
    std::ostringstream os;
    os << "start state not settled: " << settle.iterations << " iterations, residual " << settle.residual
       << " N, last move " << settle.last_move << " m, " << settle.touching << " sub-segments against an obstacle";
    rec.status = RunStatus::kNotSettled;
    rec.message = reuse ? start->message : os.str();
    if (start != nullptr && !reuse) start->message = rec.message;
    // The observer sees where settling stopped (a cable laid through the arm shows as such).
    if (observer) observer(0.0, cable, state, step, MeasureCable(cable, state, step));
    return finish(rec);
  }
  // Conditions at t = 0 (Theta(0)), then over the motion.
  auto measure = [&](double t) {
    const CableMetrics m = MeasureCable(cable, state, step);
    if (m.max_impulse > rec.max_impulse.value || rec.max_impulse.time < 0)
      rec.max_impulse = {m.max_impulse, t, m.max_impulse_sub_segment};
    if (m.max_stretch > rec.max_stretch.value || rec.max_stretch.time < 0)
      rec.max_stretch = {m.max_stretch, t, m.max_stretch_joint};
    if (m.min_curvature_radius < rec.min_curvature.value || rec.min_curvature.time < 0)
      rec.min_curvature = {m.min_curvature_radius, t, m.min_curvature_joint};
    if (observer) observer(t, cable, state, step, m);
    const bool stop = m.max_impulse > options.stop_impulse || m.max_stretch >= options.stop_stretch ||
                      m.min_curvature_radius < options.stop_curvature;
    if (stop) rec.stopped_early = true;
    return stop;
  };
  // Impulses are per step: a contact of the start state shows at the first step of the motion.
  // (Cleared here: settling by the dynamics leaves its last step's outputs, and a start state
  // reused from another motion has none.)
  step = StepResult(cable.model());
  if (measure(0.0)) {
    rec.steps = state.step;
    return finish(rec);
  }
  // The motion.
  for (size_t k = 1; k < motion.q.size(); ++k) {
    if (!link_poses) X_WL = robot.ForwardKinematics(motion.q[k]);
    const std::vector<Pose>& X = link_poses ? (*link_poses)[k] : X_WL;
    for (int g = 0; g < cable.num_guides(); ++g)
      state.kinematic_target[cable.GuideBody(g)] = X[guides[g].link] * guides[g].X_LG;
    contacts.SetLinkPoses(X, dt);
    if (!Step(cable.model(), state, options.step, ws, step, &contacts).ok()) return fail(state.status, "motion");
    if (measure(k * dt)) break;
  }
  rec.steps = state.step;
  return finish(rec);
}

}  // namespace cablepath
