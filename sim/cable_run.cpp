#include "sim/cable_run.h"
#include "engine/settle.h"

#include <algorithm>
#include <deque>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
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
//
// In stages, so that the damped dynamics of several cables of one build can be stepped together
// (RunCables): Advance() runs the static stages up to the next damped dynamics and returns true,
// or to the end and returns false; the caller then steps dynamics() (a SettleLoop, with
// dynamics_step() and the cable's contacts, each step as Step alone would) until it is done, and
// calls Advance() again. SettleStart below runs it alone.
class StartSettle {
 public:
  StartSettle(const Cable& cable, const Pose& X_WA, const Pose& X_WB, ChainState& state, ChainWorkspace& ws,
              CableContacts& contacts, const RunOptions& options)
      : cable_(cable), X_WA_(X_WA), X_WB_(X_WB), state_(state), ws_(ws), contacts_(contacts), options_(options) {
    dynamics_step_ = options.step;
    dynamics_step_.dt = options.equilibrium.first_step;
  }

  bool Advance() {
    switch (stage_) {
      case Stage::kStart:
        Lay();
        // 1. The static solve from the initial curve.
        eq_ = Equilibrate(cable_.model(), state_, options_.equilibrium, ws_, &contacts_);
        r_.iterations = eq_.iterations;
        // 2. Far from equilibrium (a long cable's initial curve turned and twisted between its
        // guides, or laid against the arm) the static solve's linearisation holds only for short
        // steps: the damped dynamics first take out the large motion, for a tenth of settle_s,
        // and the static solve then finishes from there.
        if (!eq_.converged && state_.status.ok()) {
          loop_.emplace(cable_.model(), state_, 0.1 * options_.settle_time, 0.0, 1, options_.equilibrium.spin_radius);
          stage_ = Stage::kFirstDynamics;
          return true;
        }
        return AfterStatic();
      case Stage::kFirstDynamics:
        r_.iterations += static_cast<int>(state_.step);
        state_.step = 0;
        if (state_.status.ok()) {
          eq_ = Equilibrate(cable_.model(), state_, options_.equilibrium, ws_, &contacts_);
          r_.iterations += eq_.iterations;
        }
        return AfterStatic();
      case Stage::kLastDynamics:
        r_.settled = loop_->settled();
        r_.iterations += static_cast<int>(state_.step);
        Finish();
        return false;
      case Stage::kDone:
        break;
    }
    return false;
  }
  // Whether Advance's last call left damped dynamics to step (dynamics()).
  bool pending() const { return stage_ == Stage::kFirstDynamics || stage_ == Stage::kLastDynamics; }
  SettleLoop& dynamics() { return *loop_; }
  const StepOptions& dynamics_step() const { return dynamics_step_; }
  const SettleResult& result() const { return r_; }

 private:
  enum class Stage { kStart, kFirstDynamics, kLastDynamics, kDone };

  // The initial curve: of the bulge turned about the chord in steps of 45 deg, the first that
  // penetrates the obstacles least (summed depth), so that the cable is laid around the arm
  // rather than through it, where the equilibrium solve could not free it. A curve without a
  // bulge (straight, or short enough to need none) is the same at every turn: laid once.
  void Lay() {
    double best_depth = INFINITY;
    bool bulged = true;
    for (int k = 0; k < 8 && best_depth > 0.0 && bulged; ++k) {
      ChainState trial = ChainState::AtRest(cable_.InitialPoses({X_WA_, X_WB_}, {k * M_PI / 4}, &bulged));
      planes_.clear();
      contacts_.Detect(cable_.model(), trial, planes_);
      double depth = 0.0;
      for (const ContactPlane& c : planes_) depth += std::max(0.0, -ContactDepth(trial, c));
      if (depth < best_depth) {
        best_depth = depth;
        state_ = std::move(trial);
      }
    }
  }
  bool AfterStatic() {
    r_.residual = eq_.residual_force;
    r_.last_move = eq_.last_move;
    r_.settled = eq_.converged;
    // 3. Still not converged: the damped dynamics until no point moves more than the move
    // tolerance in a step, for at most settle_s.
    if (!r_.settled && state_.status.ok()) {
      loop_.emplace(cable_.model(), state_, options_.settle_time,
                    options_.equilibrium.move_tolerance / dynamics_step_.dt, 20, options_.equilibrium.spin_radius);
      stage_ = Stage::kLastDynamics;
      return true;
    }
    Finish();
    return false;
  }
  void Finish() {
    stage_ = Stage::kDone;
    if (!r_.settled) {
      planes_.clear();
      contacts_.Detect(cable_.model(), state_, planes_);
      std::vector<char> touches(cable_.model().num_bodies(), 0);
      for (const ContactPlane& c : planes_)
        if (ContactDepth(state_, c) <= 0.0) touches[c.body] = 1;
      for (char t : touches) r_.touching += t;
    }
    for (int i = 0; i < cable_.model().num_bodies(); ++i) {
      state_.v[i].setZero();
      state_.w[i].setZero();
    }
    state_.time = 0.0;
    state_.step = 0;
  }

  const Cable& cable_;
  const Pose X_WA_, X_WB_;
  ChainState& state_;
  ChainWorkspace& ws_;
  CableContacts& contacts_;
  const RunOptions& options_;
  StepOptions dynamics_step_;
  Stage stage_ = Stage::kStart;
  EquilibriumReport eq_;
  std::optional<SettleLoop> loop_;
  std::vector<ContactPlane> planes_;
  SettleResult r_;
};

// A StartSettle's stages run alone to their end, its damped dynamics stepped by Step (`last_step`,
// may be null, receives the outputs of their last step).
void SettleAlone(StartSettle& settle, const Cable& cable, ChainState& state, ChainWorkspace& ws,
                 CableContacts& contacts, StepResult* last_step) {
  while (settle.Advance()) {
    SettleLoop& loop = settle.dynamics();
    while (!loop.Done()) {
      loop.Hold();
      if (last_step != nullptr)
        Step(cable.model(), state, settle.dynamics_step(), ws, *last_step, &contacts);
      else
        Step(cable.model(), state, settle.dynamics_step(), ws, &contacts);
      loop.Stepped();
    }
  }
}

SettleResult SettleStart(const Cable& cable, const Pose& X_WA, const Pose& X_WB, ChainState& state, ChainWorkspace& ws,
                         CableContacts& contacts, const RunOptions& options, StepResult* last_step) {
  StartSettle settle(cable, X_WA, X_WB, state, ws, contacts, options);
  SettleAlone(settle, cable, state, ws, contacts, last_step);
  return settle.result();
}

}  // namespace

std::vector<std::vector<Pose>> LinkPosesOverMotion(const RobotModel& robot, const Motion& motion) {
  std::vector<std::vector<Pose>> out;
  out.reserve(motion.q.size());
  for (const Eigen::VectorXd& q : motion.q) out.push_back(robot.ForwardKinematics(q));
  return out;
}

namespace {

// RunCable's checks of its inputs, in its order; throws std::invalid_argument.
void CheckRun(const RobotModel& robot, const std::vector<GuideFrame>& guides, const std::vector<int>& sub_segments,
              const Motion& motion, const RunOptions& options, const std::vector<std::vector<Pose>>* link_poses) {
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
}

// One cable's run over the motion, in the parts RunCable and RunCables share: Start (the start
// state and the conditions at t = 0), then for each step k of the motion PoseAt(k) (the guides and
// the obstacles at Theta(t_k)), the solver's step (by the caller: Step alone, or StepBatch), and
// Stepped(k) (the conditions after it), until one of them says the run is over; then Record().
// The inputs are checked (CheckRun) and `cable` is the cable through `guides`.
class Run {
 public:
  Run(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world, const CableProperties& props,
      const Cable& cable, const std::vector<GuideFrame>& guides, const std::vector<int>& sub_segments,
      const Motion& motion, const RunOptions& options, const StepObserver* observer,
      const std::vector<std::vector<Pose>>* link_poses, StartState* start)
      : robot_(robot),
        world_(world),
        props_(props),
        cable_(cable),
        guides_(guides),
        sub_segments_(sub_segments),
        motion_(motion),
        options_(options),
        observer_(observer != nullptr && *observer ? observer : nullptr),
        link_poses_(link_poses),
        start_(start),
        contacts_(world, cable, options.contact),
        ws_(cable.model()),
        step_(cable.model()) {
    ConfigureContacts(*world, guides, sub_segments, options, contacts_);
    rec_.min_curvature.value = std::numeric_limits<double>::infinity();
  }

  ChainState& state() { return state_; }
  ChainWorkspace& workspace() { return ws_; }
  StepResult& step() { return step_; }
  CableContacts& contacts() { return contacts_; }

  // The start state and the conditions at t = 0: true if the motion is to be stepped.
  bool Start();
  // Start in parts, for a caller that settles several runs together: StartBegin (false: the
  // record is decided); then, where settling() is not null, its stages run to their end (its
  // damped dynamics stepped as Start steps them); then StartEnd, Start's value.
  bool StartBegin();
  StartSettle* settling() { return settling_ ? &*settling_ : nullptr; }
  bool StartEnd();
  // Before the motion's step k (1 ..): the guides and the obstacles at Theta(t_k).
  void PoseAt(size_t k) {
    if (!link_poses_) X_WL_ = robot_.ForwardKinematics(motion_.q[k]);
    const std::vector<Pose>& X = link_poses_ ? (*link_poses_)[k] : X_WL_;
    for (int g = 0; g < cable_.num_guides(); ++g)
      state_.kinematic_target[cable_.GuideBody(g)] = X[guides_[g].link] * guides_[g].X_LG;
    contacts_.SetLinkPoses(X, options_.step.dt);
  }
  // After the motion's step k: true if the motion goes on.
  bool Stepped(size_t k) {
    if (!state_.status.ok()) {
      Fail(state_.status, "motion");
      return false;
    }
    return !Measure(static_cast<double>(k) * options_.step.dt);
  }
  // The record, once the run is over (Start or Stepped returned false, or the motion ended).
  RunRecord Record() {
    if (!over_) rec_.steps = state_.step;
    // A run in which a contact query failed (no impulse where there may have been one) is not
    // trusted (kContactQueryFailed), whatever else it recorded.
    rec_.failed_contact_queries = contacts_.failed_queries() + settle_failed_queries_;
    if (rec_.failed_contact_queries > 0 && rec_.status != RunStatus::kContactQueryFailed) {
      std::ostringstream os;
      os << rec_.failed_contact_queries << " contact queries failed (FCL gave an exception or a non-finite result)";
      if (rec_.status != RunStatus::kOk) os << "; then " << RunStatusName(rec_.status) << ": " << rec_.message;
      rec_.status = RunStatus::kContactQueryFailed;
      rec_.message = os.str();
    }
    return rec_;
  }

 private:
  void Fail(const SimStatus& st, const char* phase) {
    rec_.status = RunStatus::kDiverged;
    rec_.message = std::string(phase) + ": " + st.message;
    rec_.steps = state_.step;
    over_ = true;
  }
  // The conditions of the state at time t (s); true if a stop limit is crossed.
  bool Measure(double t) {
    const CableMetrics m = MeasureCable(cable_, state_, step_);
    if (m.max_impulse > rec_.max_impulse.value || rec_.max_impulse.time < 0)
      rec_.max_impulse = {m.max_impulse, t, m.max_impulse_sub_segment};
    if (m.max_stretch > rec_.max_stretch.value || rec_.max_stretch.time < 0)
      rec_.max_stretch = {m.max_stretch, t, m.max_stretch_joint};
    if (m.min_curvature_radius < rec_.min_curvature.value || rec_.min_curvature.time < 0)
      rec_.min_curvature = {m.min_curvature_radius, t, m.min_curvature_joint};
    if (observer_) (*observer_)(t, cable_, state_, step_, m);
    const bool stop = m.max_impulse > options_.stop_impulse || m.max_stretch >= options_.stop_stretch ||
                      m.min_curvature_radius < options_.stop_curvature;
    if (stop) {
      rec_.stopped_early = true;
      rec_.steps = state_.step;
      over_ = true;
    }
    return stop;
  }

  const RobotModel& robot_;
  const std::shared_ptr<const CollisionWorld>& world_;
  const CableProperties& props_;
  const Cable& cable_;
  const std::vector<GuideFrame>& guides_;
  const std::vector<int>& sub_segments_;
  const Motion& motion_;
  const RunOptions& options_;
  const StepObserver* observer_;
  const std::vector<std::vector<Pose>>* link_poses_;
  StartState* start_;
  CableContacts contacts_;
  ChainState state_;
  ChainWorkspace ws_;
  StepResult step_;  // the outputs of the last step
  std::vector<Pose> X_WL_;
  RunRecord rec_;
  // Queries FCL could not answer in the start states of the segments settled on their own.
  int64_t settle_failed_queries_ = 0;
  bool over_ = false;  // the record's steps are final
  // The start state: reused from `start_`; its settling in stages (a one-segment cable not
  // reused), and what settling gave.
  bool reuse_ = false;
  std::optional<StartSettle> settling_;
  SettleResult settle_;
};

bool Run::Start() {
  if (!StartBegin()) return false;
  if (settling_) SettleAlone(*settling_, cable_, state_, ws_, contacts_, &step_);
  return StartEnd();
}

bool Run::StartBegin() {
  const double dt = options_.step.dt;
  X_WL_ = link_poses_ ? link_poses_->front() : robot_.ForwardKinematics(motion_.q.front());
  {
    const std::vector<Pose> X_WG = GuidePoses(X_WL_, guides_);
    for (size_t m = 0; m < sub_segments_.size(); ++m) {
      const double stretch = (X_WG[m + 1].p - X_WG[m].p).norm() / (sub_segments_[m] * props_.pitch);
      if (stretch > rec_.max_stretch.value) rec_.max_stretch = {stretch, 0.0, -1};
    }
    if (rec_.max_stretch.value >= 1.0) {
      rec_.status = RunStatus::kTooShort;
      rec_.stopped_early = true;
      rec_.message = "too short to reach between its guides at Theta(0)";
      over_ = true;
      return false;
    }
    rec_.max_stretch = Extreme{};
  }
  const std::vector<Pose> X_WG0 = GuidePoses(X_WL_, guides_);
  state_ = ChainState::AtRest(cable_.InitialPoses(X_WG0));
  contacts_.SetLinkPoses(X_WL_, dt);
  contacts_.SetLinkPoses(X_WL_, dt);  // twice: no obstacle velocity at rest
  // The start state: the static equilibrium at Theta(0), contacts included. The guides are
  // kinematic, so segments do not act on each other: each is settled on its own, and a cable of
  // several segments (Sec. 5.2's whole cable) starts from exactly its segments' start states.
  StartState* start = start_;
  reuse_ = start != nullptr && start->valid && start->q0.size() == motion_.q.front().size() &&
           start->q0 == motion_.q.front() && static_cast<int>(start->poses.size()) == cable_.model().num_bodies();
  const bool reuse = reuse_;
  SettleResult& settle = settle_;
  if (reuse) {
    for (int i = 0; i < cable_.model().num_bodies(); ++i) {
      state_.p[i] = start->poses[i].p;
      state_.q[i] = start->poses[i].q;
    }
    settle.settled = start->settled;
    settle.iterations = start->settle_iterations;
    settle.residual = start->settle_residual;
    settle_failed_queries_ = start->failed_contact_queries;
    if (start->diverged) {
      rec_.settle_iterations = settle.iterations;
      rec_.settle_residual = settle.residual;
      rec_.status = RunStatus::kDiverged;
      rec_.message = start->message;
      return false;
    }
  } else {
    if (cable_.num_segments() == 1) {
      // Settled in stages by the caller (Start alone, or RunCables with other runs).
      settling_.emplace(cable_, X_WG0[0], X_WG0[1], state_, ws_, contacts_, options_);
      return true;
    } else {
      settle.settled = true;
      int first = 0;
      for (int m = 0; m < cable_.num_segments() && settle.settled; ++m) {
        const Cable one = Cable::ThroughGuides(props_, {sub_segments_[m]}, options_.gravity);
        CableContacts one_contacts(world_, one, options_.contact);
        ConfigureContacts(*world_, {guides_[m], guides_[m + 1]}, {sub_segments_[m]}, options_, one_contacts);
        one_contacts.SetLinkPoses(X_WL_, dt);
        one_contacts.SetLinkPoses(X_WL_, dt);
        ChainState one_state;
        ChainWorkspace one_ws(one.model());
        const SettleResult r = SettleStart(one, X_WG0[m], X_WG0[m + 1], one_state, one_ws, one_contacts, options_,
                                           nullptr);
        settle_failed_queries_ += one_contacts.failed_queries();
        if (!one_state.status.ok()) state_.status = one_state.status;
        settle.settled = r.settled && one_state.status.ok();
        settle.iterations += r.iterations;
        settle.residual = std::max(settle.residual, r.residual);
        settle.last_move = std::max(settle.last_move, r.last_move);
        settle.touching += r.touching;
        for (int k = 0; k < sub_segments_[m]; ++k) {
          state_.p[cable_.BodyOf(first + k)] = one_state.p[one.BodyOf(k)];
          state_.q[cable_.BodyOf(first + k)] = one_state.q[one.BodyOf(k)];
        }
        first += sub_segments_[m];
      }
    }
  }
  return true;
}

bool Run::StartEnd() {
  StartState* start = start_;
  const bool reuse = reuse_;
  if (settling_) settle_ = settling_->result();
  const SettleResult& settle = settle_;
  rec_.settle_iterations = settle.iterations;
  rec_.settle_residual = settle.residual;
  if (start != nullptr && !reuse) {
    start->valid = true;
    start->q0 = motion_.q.front();
    start->settled = settle.settled && state_.status.ok();
    start->diverged = !state_.status.ok();
    start->settle_iterations = settle.iterations;
    start->settle_residual = settle.residual;
    // So far only the settle has queried: the whole cable's own contacts, or its segments'.
    start->failed_contact_queries = contacts_.failed_queries() + settle_failed_queries_;
    start->poses.resize(cable_.model().num_bodies());
    for (int i = 0; i < cable_.model().num_bodies(); ++i) start->poses[i] = Pose{state_.p[i], state_.q[i]};
  }
  if (!state_.status.ok()) {
    Fail(state_.status, "settling");
    if (start != nullptr && !reuse) start->message = rec_.message;
    return false;
  }
  if (!settle.settled) {
    std::ostringstream os;
    os << "start state not settled: " << settle.iterations << " iterations, residual " << settle.residual
       << " N, last move " << settle.last_move << " m, " << settle.touching << " sub-segments against an obstacle";
    rec_.status = RunStatus::kNotSettled;
    rec_.message = reuse ? start->message : os.str();
    if (start != nullptr && !reuse) start->message = rec_.message;
    // The observer sees where settling stopped (a cable laid through the arm shows as such).
    if (observer_) (*observer_)(0.0, cable_, state_, step_, MeasureCable(cable_, state_, step_));
    return false;
  }
  // Conditions at t = 0 (Theta(0)), then over the motion. Impulses are per step: a contact of the
  // start state shows at the first step of the motion. (Cleared here: settling by the dynamics
  // leaves its last step's outputs, and a start state reused from another motion has none.)
  step_ = StepResult(cable_.model());
  return !Measure(0.0);
}

RunRecord FailedRecord(const std::exception& e) {
  RunRecord r;
  r.status = RunStatus::kFailed;
  r.message = e.what();
  return r;
}

}  // namespace

RunRecord RunCable(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                   const CableProperties& props, const std::vector<GuideFrame>& guides,
                   const std::vector<int>& sub_segments, const Motion& motion, const RunOptions& options,
                   const StepObserver& observer, const std::vector<std::vector<Pose>>* link_poses, StartState* start) {
  CheckRun(robot, guides, sub_segments, motion, options, link_poses);
  const Cable cable = Cable::ThroughGuides(props, sub_segments, options.gravity);
  Run run(robot, world, props, cable, guides, sub_segments, motion, options, &observer, link_poses, start);
  if (run.Start())
    for (size_t k = 1; k < motion.q.size(); ++k) {
      run.PoseAt(k);
      Step(cable.model(), run.state(), options.step, run.workspace(), run.step(), &run.contacts());
      if (!run.Stepped(k)) break;
    }
  return run.Record();
}

void RunCableFeed(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                  const CableProperties& props, const CableJobFeed& feed, const std::vector<int>& sub_segments,
                  const Motion& motion, const RunOptions& options, const std::vector<std::vector<Pose>>* link_poses,
                  const RunWatch& watch) {
  // The jobs given so far (a deque: each Run holds its job's guides), their runs (until their
  // records are decided) and the motion step each stepping job is at.
  std::deque<CableJob> jobs;
  std::vector<std::unique_ptr<Run>> runs;
  std::vector<size_t> motion_step;
  // The cable, built at the first job that passes its checks; if that fails, each such job
  // fails with its reason.
  std::optional<Cable> cable;
  std::optional<RunRecord> cable_failed;
  std::vector<size_t> settling, stepping;
  bool changed = false;  // the jobs settling or stepping changed since the watch was told
  // Records decided and not yet handed to feed.done: handed over between the stages, outside
  // every try block here (a throwing feed is never taken for a failed step).
  std::vector<std::pair<size_t, RunRecord>> decided;
  auto finish = [&](size_t j, RunRecord r) {
    runs[j].reset();
    decided.emplace_back(j, std::move(r));
  };
  auto hand_over = [&] {
    for (auto& [j, r] : decided) feed.done(j, std::move(r));
    decided.clear();
  };
  // Tells the watch what the next step works on, if that changed: the jobs whose motions it
  // steps (kMotion), then every job it steps, those settling first (kStartState), so that the
  // watch's last word names them all.
  std::vector<size_t> together;
  auto tell = [&] {
    if (!changed || !watch) return;
    changed = false;
    if (!stepping.empty()) watch(RunPhase::kMotion, stepping);
    if (settling.empty()) return;
    together = settling;
    together.insert(together.end(), stepping.begin(), stepping.end());
    watch(RunPhase::kStartState, together);
  };
  // Job j joins the motion (CheckRun makes sure it has a step).
  auto to_motion = [&](size_t j) {
    motion_step[j] = 1;
    stepping.push_back(j);
    changed = true;
  };
  // Job j's start state from where it stands: true while its damped dynamics are to be stepped;
  // else its start is over, and it is stepping or has its record.
  auto start_on = [&](size_t j) {
    try {
      if (StartSettle* st = runs[j]->settling())
        for (;;) {
          if (st->pending() && !st->dynamics().Done()) return true;
          if (!st->Advance()) break;
        }
      if (runs[j]->StartEnd())
        to_motion(j);
      else
        finish(j, runs[j]->Record());
    } catch (const std::exception& e) {
      finish(j, FailedRecord(e));
    }
    return false;
  };
  // Job j's checks (as RunCable makes them: a job that fails them fails alone), then its start
  // state's static stages.
  auto admit = [&](size_t j) {
    try {
      CheckRun(robot, jobs[j].guides, sub_segments, motion, options, link_poses);
    } catch (const std::exception& e) {
      finish(j, FailedRecord(e));
      return;
    }
    if (!cable && !cable_failed) try {
        cable.emplace(Cable::ThroughGuides(props, sub_segments, options.gravity));
      } catch (const std::exception& e) {
        cable_failed = FailedRecord(e);
      }
    if (cable_failed) {
      finish(j, *cable_failed);
      return;
    }
    try {
      if (watch) watch(RunPhase::kStartState, std::span<const size_t>(&j, 1));
      changed = true;
      runs[j] = std::make_unique<Run>(robot, world, props, *cable, jobs[j].guides, sub_segments, motion, options,
                                      nullptr, link_poses, jobs[j].start);
      if (!runs[j]->StartBegin()) {
        finish(j, runs[j]->Record());
        return;
      }
    } catch (const std::exception& e) {
      finish(j, FailedRecord(e));
      return;
    }
    if (start_on(j)) settling.push_back(j);
  };
  // One step of the runs `which`, kBatchLanes per StepBatch, each with its state, contacts and
  // outputs. (One workspace serves settling and motion: a step reads nothing an earlier step
  // left in it.)
  std::optional<BatchWorkspace> work;
  std::vector<ChainState*> states;
  std::vector<ContactSource*> sources;
  std::vector<StepResult*> results;
  auto step_all = [&](const std::vector<size_t>& which, const StepOptions& step_options) {
    if (!work) work.emplace(cable->model());
    for (size_t first = 0; first < which.size(); first += kBatchLanes) {
      const size_t n = std::min<size_t>(kBatchLanes, which.size() - first);
      states.clear();
      sources.clear();
      results.clear();
      for (size_t l = first; l < first + n; ++l) {
        Run& r = *runs[which[l]];
        states.push_back(&r.state());
        sources.push_back(&r.contacts());
        results.push_back(&r.step());
      }
      StepBatch(cable->model(), states, step_options, *work, sources, results);
    }
  };
  // A batch step that threw left its lanes part-way through the step: the jobs `which` run
  // again by RunCable, one at a time (`phase` told to the watch), each failing (or not) as it
  // would have alone; a job keeping its start state reuses it.
  auto run_alone = [&](std::vector<size_t>& which, RunPhase phase) {
    const std::vector<size_t> again = std::move(which);
    which.clear();
    work.reset();
    for (size_t j : again) {
      RunRecord r;
      try {
        if (watch) watch(phase, std::span<const size_t>(&j, 1));
        r = RunCable(robot, world, props, jobs[j].guides, sub_segments, motion, options, nullptr, link_poses,
                     jobs[j].start);
      } catch (const std::exception& e) {
        r = FailedRecord(e);
      }
      finish(j, std::move(r));
    }
    changed = true;
  };
  std::vector<char> goes_on;  // per stepping job, after a motion step
  for (;;) {
    // New jobs while fewer than kCablesAtOnce are running.
    while (settling.size() + stepping.size() < kCablesAtOnce) {
      CableJob job;
      if (!feed.next(job)) break;
      jobs.push_back(std::move(job));
      runs.emplace_back();
      motion_step.push_back(0);
      admit(jobs.size() - 1);
      hand_over();
    }
    if (settling.empty() && stepping.empty()) break;
    // One step of the start states' damped dynamics (each job's own, as Start steps it alone),
    // then each job whose dynamics are done goes on to its next stage...
    if (!settling.empty()) {
      tell();
      bool threw = false;
      try {
        for (size_t j : settling) runs[j]->settling()->dynamics().Hold();
        step_all(settling, runs[settling.front()]->settling()->dynamics_step());
        for (size_t j : settling) runs[j]->settling()->dynamics().Stepped();
      } catch (const std::exception&) {
        threw = true;
      }
      if (threw) {
        run_alone(settling, RunPhase::kStartState);
      } else {
        std::erase_if(settling, [&](size_t j) {
          if (!runs[j]->settling()->dynamics().Done() || start_on(j)) return false;
          changed = true;
          return true;
        });
      }
      hand_over();
    }
    // ... and one step of the motions, each at its own step k (each lane steps as Step steps its
    // chain alone, so each record is the one RunCable gives).
    if (!stepping.empty()) {
      tell();
      bool threw = false;
      goes_on.assign(stepping.size(), 0);
      try {
        for (size_t j : stepping) runs[j]->PoseAt(motion_step[j]);
        step_all(stepping, options.step);
        for (size_t i = 0; i < stepping.size(); ++i) {
          const size_t j = stepping[i];
          goes_on[i] = runs[j]->Stepped(motion_step[j]) && ++motion_step[j] < motion.q.size();
        }
      } catch (const std::exception&) {
        threw = true;
      }
      if (threw) {
        run_alone(stepping, RunPhase::kMotion);
      } else {
        size_t kept = 0;
        for (size_t i = 0; i < stepping.size(); ++i) {
          const size_t j = stepping[i];
          if (goes_on[i]) {
            stepping[kept++] = j;
          } else {
            finish(j, runs[j]->Record());
            changed = true;
          }
        }
        stepping.resize(kept);
      }
      hand_over();
    }
  }
}

std::vector<RunRecord> RunCables(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                                 const CableProperties& props, std::span<const CableJob> jobs,
                                 const std::vector<int>& sub_segments, const Motion& motion, const RunOptions& options,
                                 const std::vector<std::vector<Pose>>* link_poses, const RunWatch& watch) {
  std::vector<RunRecord> out(jobs.size());
  size_t given = 0;
  CableJobFeed feed;
  feed.next = [&](CableJob& job) {
    if (given == jobs.size()) return false;
    job = jobs[given++];
    return true;
  };
  feed.done = [&](size_t j, RunRecord r) { out[j] = std::move(r); };
  RunCableFeed(robot, world, props, feed, sub_segments, motion, options, link_poses, watch);
  return out;
}

}  // namespace cablepath
