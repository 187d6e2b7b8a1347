#include "sim/cable_run.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace cablepath {

void RunOptions::Validate() const {
  step.Validate();
  contact.Validate();
  if (!(std::isfinite(settle_time) && settle_time >= 0.0)) {
    std::ostringstream os;
    os << "invalid settle_time [s] = " << settle_time;
    throw std::invalid_argument(os.str());
  }
  if (!(std::isfinite(settle_damping_scale) && settle_damping_scale > 0.0)) {
    std::ostringstream os;
    os << "invalid settle_damping_scale = " << settle_damping_scale;
    throw std::invalid_argument(os.str());
  }
  if (!(std::isfinite(settle_dt) && settle_dt >= 0.0)) {
    std::ostringstream os;
    os << "invalid settle_dt [s] = " << settle_dt;
    throw std::invalid_argument(os.str());
  }
  if (!gravity.allFinite()) {
    std::ostringstream os;
    os << "invalid gravity [m/s^2] = (" << gravity.transpose() << ")";
    throw std::invalid_argument(os.str());
  }
  if (guide_exclusion < 0)
    throw std::invalid_argument("invalid guide_exclusion = " + std::to_string(guide_exclusion));
}

namespace {

std::vector<Pose> GuidePoses(const std::vector<Pose>& X_WL, const std::vector<GuideFrame>& g) {
  std::vector<Pose> out(g.size());
  for (size_t i = 0; i < g.size(); ++i) out[i] = X_WL[g[i].link] * g[i].X_LG;
  return out;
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
                   const std::vector<int>& sub_segments, const Motion& motion,
                   const RunOptions& options, const StepObserver& observer,
                   const std::vector<std::vector<Pose>>* link_poses) {
  options.Validate();
  if (guides.size() != sub_segments.size() + 1)
    throw std::invalid_argument("cable run: " + std::to_string(guides.size()) + " guides for " +
                                std::to_string(sub_segments.size()) + " segments");
  if (motion.q.size() < 2) throw std::invalid_argument("cable run: motion '" + motion.name + "' is empty");
  if (std::abs(motion.dt - options.step.dt) > 1e-12) {
    std::ostringstream os;
    os << "cable run: motion '" << motion.name << "' is sampled at " << motion.dt
       << " s, the step is " << options.step.dt << " s";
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
  // Sub-segments next to a guide never collide with that guide's own link.
  for (int g = 0; g < cable.num_guides(); ++g) {
    const std::vector<int> obstacles = world->ObstaclesOfLink(guides[g].link);
    int first = 0;
    for (int m = 0; m < g; ++m) first += sub_segments[m];
    for (int e = 0; e < options.guide_exclusion; ++e) {
      for (int o : obstacles) {
        if (g > 0 && first - 1 - e >= 0) contacts.Exclude(first - 1 - e, o);  // arriving segment
        if (g < cable.num_segments() && first + e < cable.sub_segments()) contacts.Exclude(first + e, o);
      }
    }
  }

  // Obstacles the scenario takes out of contact altogether.
  for (int o = 0; o < world->num_obstacles(); ++o) {
    for (const std::string& ignored : options.ignored_obstacles)
      if (world->obstacles()[o].owner == ignored)
        for (int k = 0; k < cable.sub_segments(); ++k) contacts.Exclude(k, o);
  }
  RunRecord rec;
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
      return rec;
    }
    rec.max_stretch = Extreme{};
  }
  ChainState state = ChainState::AtRest(cable.InitialPoses(GuidePoses(X_WL, guides)));
  ChainWorkspace ws(cable.model());
  contacts.SetLinkPoses(X_WL, dt);
  contacts.SetLinkPoses(X_WL, dt);  // twice: no obstacle velocity at rest
  auto fail = [&](const SimStatus& st, const char* phase) {
    rec.status = RunStatus::kDiverged;
    rec.message = std::string(phase) + ": " + st.message;
    rec.steps = state.step;
    return rec;
  };
  // Initial geometry: settle at Theta(0).
  StepOptions settle_step = options.step;
  if (options.settle_dt > 0) settle_step.dt = options.settle_dt;
  const int settle_steps = static_cast<int>(std::lround(options.settle_time / settle_step.dt));
  // The settling chain: the same cable, its damping scaled (same bodies, joints and layout, so
  // state and workspace carry over).
  CableProperties settle_props = props;
  settle_props.damping_xyz *= options.settle_damping_scale;
  settle_props.damping_rot *= options.settle_damping_scale;
  const Cable settle_cable = options.settle_damping_scale == 1.0
                                 ? cable
                                 : Cable::ThroughGuides(settle_props, sub_segments, options.gravity);
  for (int k = 0; k < settle_steps; ++k) {
    if (!Step(settle_cable.model(), state, settle_step, ws, &contacts).ok()) return fail(state.status, "settling");
  }
  // The motion starts from rest: the settled state carries no settling velocities.
  for (int i = 0; i < cable.model().num_bodies(); ++i) {
    state.v[i].setZero();
    state.w[i].setZero();
  }
  // The motion.
  for (size_t k = 1; k < motion.q.size(); ++k) {
    if (!link_poses) X_WL = robot.ForwardKinematics(motion.q[k]);
    const std::vector<Pose>& X = link_poses ? (*link_poses)[k] : X_WL;
    for (int g = 0; g < cable.num_guides(); ++g)
      state.kinematic_target[cable.GuideBody(g)] = X[guides[g].link] * guides[g].X_LG;
    contacts.SetLinkPoses(X, dt);
    if (!Step(cable.model(), state, options.step, ws, &contacts).ok()) return fail(state.status, "motion");
    const double t = k * dt;
    const CableMetrics m = MeasureCable(cable, state, ws);
    if (m.max_impulse > rec.max_impulse.value || rec.max_impulse.time < 0)
      rec.max_impulse = {m.max_impulse, t, m.max_impulse_sub_segment};
    if (m.max_stretch > rec.max_stretch.value || rec.max_stretch.time < 0)
      rec.max_stretch = {m.max_stretch, t, m.max_stretch_joint};
    if (m.min_curvature_radius < rec.min_curvature.value || rec.min_curvature.time < 0)
      rec.min_curvature = {m.min_curvature_radius, t, m.min_curvature_joint};
    if (observer) observer(t, cable, state, ws, m);
    if (m.max_impulse > options.stop_impulse || m.max_stretch >= options.stop_stretch ||
        m.min_curvature_radius < options.stop_curvature) {
      rec.stopped_early = true;
      break;
    }
  }
  rec.steps = state.step;
  return rec;
}

}  // namespace cablepath
