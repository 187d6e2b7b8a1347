#include "bench/peers/scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cable/cable.h"
#include "engine/equilibrium.h"

namespace cablepath::peers {

CantileverScene MakeCantilever() {
  CantileverScene s;
  // Long enough for the paper's damped dynamics to settle the 300 mm cantilever (bending
  // relaxation time zeta/kappa_theta = 0.7 s): the bench prints how far cablepath's run at
  // dt = 1e-4 s ends from the model's static equilibrium.
  s.duration = 8.0;
  return s;
}

int HangingScene::samples() const { return static_cast<int>(std::lround(duration() / sample_dt)); }

Pose HangingScene::GuideB(double t) const {
  const double tau = std::clamp(t / motion_s, 0.0, 1.0);
  // Minimum-jerk profile: zero velocity and acceleration at both ends.
  const double u = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  return Pose{b_start.p + u * (b_end.p - b_start.p), b_start.q.slerp(u, b_end.q).normalized()};
}

HangingScene MakeHanging() {
  HangingScene s;
  const double L = s.length();
  s.guide_a = Pose{};
  // A U: guides 0.7 L apart, both passing the cable along +x (docs/PERFORMANCE.md's "sag").
  s.b_start = Pose{Vec3(0.7 * L, 0, 0), Quat::Identity()};
  // Guide B moves 60 mm back, 60 mm sideways and 40 mm up while turning 60 deg about the vertical
  // and rolling 30 deg about its own axis (bending in 3-D and twist): peak speed about 0.1 m/s.
  const Quat turn = Quat(Eigen::AngleAxisd(M_PI / 3, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(M_PI / 6, Vec3::UnitX()));
  s.b_end = Pose{Vec3(0.7 * L - 0.06, 0.06, 0.04), turn.normalized()};
  const Cable cable = Cable::BetweenGuides(s.props, kSubSegments, Vec3(0, 0, -s.gravity));
  // Laid bulging down (the initial curve's bulge turned half a turn about the chord): a cable
  // laid bulging up settles in a standing arch, which snaps through when the guide moves.
  ChainState state = ChainState::AtRest(cable.InitialPoses({s.guide_a, s.b_start}, std::vector<double>{M_PI}));
  ChainWorkspace ws(cable.model());
  EquilibriumOptions eo;
  eo.force_tolerance = 1e-8;
  eo.move_tolerance = 1e-9;
  const EquilibriumReport rep = Equilibrate(cable.model(), state, eo, ws);
  if (!rep.converged) throw std::runtime_error("hanging scene: start state did not converge");
  s.start.resize(state.p.size());
  for (size_t i = 0; i < state.p.size(); ++i) s.start[i] = Pose{state.p[i], state.q[i]};
  return s;
}

Vec3 EulerXYZ(const Mat3& r) {
  const double b = std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  const double a = std::atan2(-r(1, 2), r(2, 2));
  const double c = std::atan2(-r(0, 1), r(0, 0));
  return Vec3(a, b, c);
}

}  // namespace cablepath::peers
