#include "engine/equilibrium.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "engine/stages.h"

namespace cablepath {
namespace {
// Growth of the pseudo-step after an accepted step.
constexpr double kGrow = 2.0;
}  // namespace

void EquilibriumOptions::Validate() const {
  auto fail = [](const char* name, double v) {
    std::ostringstream os;
    os << "invalid equilibrium option " << name << " = " << v;
    throw std::invalid_argument(os.str());
  };
  auto positive = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) fail(name, v);
  };
  positive("first_step [s]", first_step);
  positive("max_step [s]", max_step);
  if (max_step < first_step) fail("max_step [s] (must be >= first_step)", max_step);
  if (!(std::isfinite(max_time) && max_time >= 0.0)) fail("max_time [s]", max_time);
  if (max_iterations < 1) fail("max_iterations", max_iterations);
  positive("force_tolerance [N]", force_tolerance);
  positive("move_tolerance [m]", move_tolerance);
  positive("spin_radius [m]", spin_radius);
  positive("trust_radius [m]", trust_radius);
  if (contact_iterations < 1) fail("contact_iterations", contact_iterations);
  positive("max_push [m]", max_push);
}

double PotentialEnergy(const ChainModel& m, const ChainState& s) {
  double u = 0.0;
  Vec6 c;
  // Eq. 1's springs: 1/2 C^T K C with K = diag(1 / compliance).
  for (int j = 0; j < m.num_joints(); ++j) {
    EvaluateJoint(m, s, j, c);
    u += 0.5 * c.cwiseProduct(c).cwiseQuotient(m.compliance_[j]).sum();
  }
  // Gravity and constant forces (their points follow the bodies).
  for (int i = 0; i < m.num_bodies(); ++i) {
    if (m.kinematic(i)) continue;
    u -= m.gravity_.dot(s.p[i]) / m.inv_mass_[i];
    u -= m.force_[i].dot(s.p[i] + s.q[i] * m.force_point_[i]);
  }
  return u;
}

EquilibriumReport Equilibrate(const ChainModel& m, ChainState& s, const EquilibriumOptions& o,
                              ChainWorkspace& ws, ContactSource* source) {
  o.Validate();
  const int nb = m.num_bodies();
  EquilibriumReport rep;
  for (int i = 0; i < nb; ++i) {
    s.v[i].setZero();
    s.w[i].setZero();
    if (m.kinematic(i)) s.kinematic_target[i] = Pose{s.p[i], s.q[i]};
  }
  // Constant world torques do no work along a path-independent potential: with them the energy
  // test is skipped and the trust radius alone guards the step.
  bool has_torque = false;
  for (int i = 0; i < nb; ++i) has_torque = has_torque || m.torque_[i].squaredNorm() > 0.0;
  std::vector<Vec6> external(nb, Vec6::Zero());
  auto set_external = [&](double h) {
    for (int i = 0; i < nb; ++i) {
      if (m.kinematic(i)) continue;
      // dp = h^2 (g + F / m); dtheta = h^2 I^-1 (tau + r_F x F), world frame.
      external[i].head<3>() = h * h * (m.gravity_ + m.inv_mass_[i] * m.force_[i]);
      const Vec3 torque = m.torque_[i] + (s.q[i] * m.force_point_[i]).cross(m.force_[i]);
      const Mat3 r = s.q[i].toRotationMatrix();
      external[i].tail<3>() = h * h * (r * m.inv_inertia_[i].asDiagonal() * r.transpose() * torque);
    }
  };
  std::vector<Vec3> p_keep(s.p);
  std::vector<Quat> q_keep(s.q);
  double u_old = PotentialEnergy(m, s);
  double h = o.first_step;
  while (rep.iterations < o.max_iterations && rep.time < o.max_time) {
    ++rep.iterations;
    p_keep = s.p;
    q_keep = s.q;
    for (int i = 0; i < nb; ++i) ws.kin_start[i] = Pose{s.p[i], s.q[i]};
    // Contacts at the current state: the step's prediction lies h^2 g away, far beyond the
    // contact margin once h is large, while the solved state stays within the trust radius.
    ws.contacts.clear();
    if (source != nullptr) source->Detect(m, s, ws.contacts);
    // Frictionless: static friction makes the equilibrium depend on the path that reached it;
    // the start state is the frictionless one (friction acts from the first step of the motion).
    for (ContactPlane& c : ws.contacts) c.friction = 0.0;
    const bool touching = !ws.contacts.empty();
    set_external(h);
    // One implicit step from rest: the loads' move h^2 M^-1 F_ext is linearised about the current
    // state instead of predicted (a predicted state lies h^2 g away, and the clamp joints' levers
    // there would be metres long once h is large).
    for (int i = 0; i < nb; ++i) {
      ws.p_prev[i] = s.p[i];
      ws.q_prev[i] = s.q[i];
    }
    for (int j = 0; j < m.num_joints(); ++j) ws.lambda[j].setZero();
    const int passes = touching ? o.contact_iterations : 1;
    for (int it = 0; it < passes; ++it) {
      stages::SolveJoints(m, s, ws, h, false, it == 0 ? &external : nullptr);
      if (touching) stages::SolveContacts(m, s, ws, h, o.max_push);
    }
    if (touching) stages::SolveJoints(m, s, ws, h, false);
    // What the step did.
    double move = 0.0, force = 0.0, torque = 0.0;
    bool finite = true;
    const double inv_h2 = 1.0 / (h * h);
    for (int i = 0; i < nb; ++i) {
      if (m.kinematic(i)) continue;
      const Vec3 dp = s.p[i] - ws.p_prev[i];
      const Vec3 dth = RotationDelta(s.q[i], ws.q_prev[i]);
      finite = finite && dp.allFinite() && dth.allFinite();
      move = std::max({move, dp.norm(), dth.norm() * o.spin_radius});
      force = std::max(force, dp.norm() * inv_h2 / m.inv_mass_[i]);
      const Mat3 r = s.q[i].toRotationMatrix();
      const Vec3 inertia = m.inv_inertia_[i].cwiseInverse();
      torque = std::max(torque, (r * inertia.asDiagonal() * r.transpose() * dth).norm() * inv_h2);
    }
    const double u_new = finite ? PotentialEnergy(m, s) : INFINITY;
    // Line search: retry with a shorter step if the step went too far or raised the energy
    // (a contact push may raise it legitimately: there the trust radius alone decides).
    const bool too_far = !finite || move > o.trust_radius;
    const bool uphill = !touching && !has_torque && u_new > u_old + 1e-12 * std::max(1.0, std::abs(u_old));
    if (too_far || uphill) {
      s.p = p_keep;
      s.q = q_keep;
      h *= too_far ? 0.25 : 0.5;
      if (h < 1e-9) break;
      continue;
    }
    ++rep.accepted;
    rep.time += h;
    rep.residual_force = force;
    rep.residual_torque = torque;
    rep.last_move = move;
    u_old = u_new;
    if (force < o.force_tolerance && move < o.move_tolerance) {
      rep.converged = true;
      break;
    }
    h = std::min(kGrow * h, o.max_step);
  }
  for (int i = 0; i < nb; ++i) {
    s.v[i].setZero();
    s.w[i].setZero();
  }
  StepOptions check;
  stages::CheckState(m, s, check);
  return rep;
}

}  // namespace cablepath
