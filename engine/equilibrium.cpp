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
// m, how far a step may carry a body through a contact plane before that contact joins the step.
constexpr double kLandTolerance = 1e-7;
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
  positive("free_trust_radius [m]", free_trust_radius);
  positive("contact_stiffness [N/m]", contact_stiffness);
  if (inner_iterations < 1) fail("inner_iterations", inner_iterations);
  positive("contact_huber_depth [m]", contact_huber_depth);
}

double PotentialEnergy(const ChainModel& m, const ChainState& s) {
  double u = 0.0;
  Vec6 c;
  // Eq. 1's springs: 1/2 C^T K C with K = diag(1 / compliance).
  for (int j = 0; j < m.num_joints(); ++j) {
    EvaluateJoint(m, s, j, c);
    u += 0.5 * c.cwiseProduct(c).cwiseQuotient(m.compliance(j)).sum();
  }
  // Gravity and constant forces (their points follow the bodies).
  for (int i = 0; i < m.num_bodies(); ++i) {
    if (m.kinematic(i)) continue;
    u -= m.gravity().dot(s.p[i]) / m.inv_mass(i);
    u -= m.force(i).dot(s.p[i] + s.q[i] * m.force_point(i));
  }
  return u;
}

EquilibriumReport Equilibrate(const ChainModel& m, ChainState& s, const EquilibriumOptions& o, ChainWorkspace& work,
                              ContactSource* source) {
  o.Validate();
  work.CheckMatch(m, s);
  internal::Scratch& ws = internal::ScratchOf(work);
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
  for (int i = 0; i < nb; ++i) has_torque = has_torque || m.torque(i).squaredNorm() > 0.0;
  std::vector<Vec6> external(nb, Vec6::Zero());
  std::vector<Mat6> inv_mass(nb, Mat6::Zero());
  std::vector<Mat6> contact_stiffness(nb, Mat6::Zero());
  std::vector<Vec6> contact_force(nb, Vec6::Zero());
  std::vector<char> dense(nb, 0);  // W_i has a contact's stiffness in this pass
  std::vector<char> active;
  active.reserve(4 * static_cast<size_t>(nb));
  std::vector<Vec3> p_keep(s.p);
  std::vector<Quat> q_keep(s.q);
  // Contacts as stiff springs along their normals, active where the body is inside the plane:
  // U_c = 1/2 k min(0, depth)^2 (a constraint of compliance 1/k).
  auto depth_of = [&](const ContactPlane& c) { return ContactDepth(s, c); };
  // Huber: quadratic to the depth d0, linear beyond (the push on a body laid deep inside an
  // obstacle is capped at k d0, so that it is freed over several steps instead of at once).
  const double d0 = o.contact_huber_depth, k = o.contact_stiffness;
  auto energy = [&]() {
    double u = PotentialEnergy(m, s);
    for (const ContactPlane& c : ws.contacts) {
      const double d = std::max(0.0, -depth_of(c));
      u += d <= d0 ? 0.5 * k * d * d : k * d0 * (d - 0.5 * d0);
    }
    return u;
  };
  double h = o.first_step;
  std::vector<Vec3> last_dp(nb, Vec3::Zero());  // the last accepted step's moves
  // A step whose joint system failed to factor (a non-positive pivot) is rejected like a
  // non-finite one; if the line search ends on such a step, the status names it.
  int singular_joint = -1, singular_iteration = -1;
  while (rep.iterations < o.max_iterations && rep.time < o.max_time) {
    ++rep.iterations;
    p_keep = s.p;
    q_keep = s.q;
    for (int i = 0; i < nb; ++i) ws.kin_start[i] = Pose{s.p[i], s.q[i]};
    ws.substep_h = h;
    stages::TensionStiffness(m, s, ws);
    // Contacts at the current state (planes through the obstacles' nearest points, up to the
    // contact margin away); frictionless: static friction would make the equilibrium depend on
    // the path that reached it (friction acts from the first step of the motion).
    ws.contacts.clear();
    if (source != nullptr) source->Detect(m, s, ws.contacts);
    const double u_old = energy();
    // The springs acting in this step: the contacts penetrated now, and those the step would
    // carry through their planes (found by solving, then solved again with them: an active set,
    // so that a body landing on a surface stops on it instead of passing through).
    int singular = -1;
    active.assign(ws.contacts.size(), 0);
    for (size_t c = 0; c < ws.contacts.size(); ++c) active[c] = depth_of(ws.contacts[c]) < 0.0;
    for (int pass = 0; pass < 3; ++pass) {
      for (int i = 0; i < nb; ++i) {
        s.p[i] = p_keep[i];
        s.q[i] = q_keep[i];
        ws.p_prev[i] = s.p[i];
        ws.q_prev[i] = s.q[i];
        contact_stiffness[i].setZero();
        contact_force[i].setZero();
        dense[i] = 0;
      }
      // Each active contact as a spring along its normal at its point on the body (lever arm r):
      // its depth changes by J_c [dp; dtheta] with J_c = [n; r x n], so the spring adds
      // k J_c J_c^T to the body's stiffness and k d J_c to its load (a force and its moment).
      for (size_t ci = 0; ci < ws.contacts.size(); ++ci) {
        if (!active[ci]) continue;
        const ContactPlane& c = ws.contacts[ci];
        // d: penetration (m, > 0 inside). Quadratic part: stiffness k, force k d (d < 0 for a
        // contact about to land: the linear model pulls it onto the plane, no further).
        const double d = -depth_of(c);
        Vec6 jc;
        jc << c.normal, (s.q[c.body] * c.r_local).cross(c.normal);
        if (d <= d0) {
          contact_stiffness[c.body].noalias() += k * jc * jc.transpose();
          dense[c.body] = 1;
        }
        contact_force[c.body] += k * std::min(d, d0) * jc;
      }
      // One implicit step from rest, x_{k+1} = x_k + dx with (M/h^2 + K_t + K_c + J^T K J) dx = F:
      // the loads' and contacts' move h^2 W F is linearised about the current state instead of
      // predicted (a predicted state lies h^2 g away, and the clamp joints' levers there would be
      // metres long once h is large). Per body W = (diag(m I, I_w + h^2 K_t) + h^2 K_c)^-1, a 6x6
      // matrix: K_t the joints' tension as a rotational stiffness (their geometric stiffness,
      // engine/stages.h; with it each step is Newton's instead of Gauss-Newton's), K_c the
      // contacts'. Without a contact's stiffness (most bodies) W is block-diagonal,
      // diag(1/m I, (I_w + h^2 K_t)^-1), and the joint solve takes it by its blocks.
      for (int i = 0; i < nb; ++i) {
        if (m.kinematic(i)) {
          inv_mass[i].setZero();
          external[i].setZero();
          continue;
        }
        const double mass = 1.0 / m.inv_mass(i);
        const Mat3 r = s.q[i].toRotationMatrix();
        Mat3 rot_mass = r * m.inv_inertia(i).cwiseInverse().asDiagonal() * r.transpose();
        if (ws.tensioned[i]) rot_mass += h * h * ws.tension_stiffness[i];
        if (dense[i]) {
          Mat6 mass6 = h * h * contact_stiffness[i];
          mass6.topLeftCorner<3, 3>().diagonal().array() += mass;
          mass6.bottomRightCorner<3, 3>() += rot_mass;
          inv_mass[i] = mass6.llt().solve(Mat6::Identity());
        } else {
          inv_mass[i].setZero();
          inv_mass[i].topLeftCorner<3, 3>().diagonal().setConstant(m.inv_mass(i));
          inv_mass[i].bottomRightCorner<3, 3>() = rot_mass.llt().solve(Mat3::Identity());
        }
        Vec6 load = contact_force[i];
        load.head<3>() += mass * m.gravity() + m.force(i);
        load.tail<3>() += m.torque(i) + (s.q[i] * m.force_point(i)).cross(m.force(i));
        external[i] = h * h * (inv_mass[i] * load);
      }
      for (int j = 0; j < m.num_joints(); ++j) ws.lambda[j].setZero();
      const stages::StaticTerms statics{&external, &inv_mass, &dense};
      stages::SolveJoints(m, s, ws, h, false, &statics);
      if (singular < 0) singular = ws.factor_failed;
      // Further solves of the same step, linearised again where the first one left the bodies:
      // a step that turns the sub-segments leaves the stiff joints apart by a |theta|^2 / 2
      // (about 0.1 mm at 0.3 rad), which alone would raise U by tenths of a joule.
      const stages::StaticTerms again{nullptr, &inv_mass, &dense};
      for (int it = 1; it < o.inner_iterations; ++it) {
        stages::SolveJoints(m, s, ws, h, false, &again);
        if (singular < 0) singular = ws.factor_failed;
      }
      bool grew = false;
      for (size_t c = 0; c < ws.contacts.size(); ++c)
        if (!active[c] && depth_of(ws.contacts[c]) < -kLandTolerance) active[c] = grew = true;
      if (!grew) break;
    }
    // What the step did. The residual force at the new state is (M/h^2) dx: the step balances
    // it against every other force, linearised.
    double move = 0.0, force = 0.0, torque = 0.0;
    bool finite = singular < 0;
    const double inv_h2 = 1.0 / (h * h);
    for (int i = 0; i < nb; ++i) {
      if (m.kinematic(i)) continue;
      const Vec3 dp = s.p[i] - ws.p_prev[i];
      const Vec3 dth = RotationDelta(s.q[i], ws.q_prev[i]);
      finite = finite && dp.allFinite() && dth.allFinite();
      move = std::max({move, dp.norm(), dth.norm() * o.spin_radius});
      force = std::max(force, dp.norm() * inv_h2 / m.inv_mass(i));
      const Mat3 r = s.q[i].toRotationMatrix();
      const Vec3 inertia = m.inv_inertia(i).cwiseInverse();
      torque = std::max(torque, (r * inertia.asDiagonal() * r.transpose() * dth).norm() * inv_h2);
    }
    const double u_new = finite ? energy() : INFINITY;
    // Line search: retry with a shorter step if the step went too far or raised the energy.
    // Near an obstacle (a contact plane in this step) no body may move farther than the contact
    // margin, or it could pass a surface the step did not see; away from them, farther.
    const double trust = ws.contacts.empty() ? o.free_trust_radius : o.trust_radius;
    const bool too_far = !finite || move > trust;
    const bool uphill = !has_torque && u_new > u_old + 1e-12 * std::max(1.0, std::abs(u_old));
    singular_joint = singular;
    singular_iteration = rep.iterations;
    if (too_far || uphill) {
      s.p = p_keep;
      s.q = q_keep;
      // A step's move grows as h^2 while it is small: aim the retry at nine tenths of the radius.
      h *= too_far ? std::clamp(0.9 * std::sqrt(trust / move), 0.1, 0.5) : 0.5;
      if (h < 1e-9) break;
      continue;
    }
    ++rep.accepted;
    rep.time += h;
    rep.residual_force = force;
    rep.residual_torque = torque;
    rep.last_move = move;
    if (force < o.force_tolerance && move < o.move_tolerance) {
      rep.converged = true;
      break;
    }
    // Near the equilibrium (moves well inside the trust radius) a long step can still overshoot
    // (the Hessian has the joints' tension but not the parts of the loads' geometric stiffness
    // that soften, nor how a contact's plane changes as the body slides): the bodies then swing
    // back, each move against the one before. Then shorten the step (more of the proximal term
    // M/h^2, as in Levenberg-Marquardt); while the moves keep their direction, however slowly they
    // shrink, lengthen it.
    const bool local = move < 0.1 * trust;
    double dot = 0.0;
    for (int i = 0; i < nb; ++i) {
      const Vec3 dp = s.p[i] - ws.p_prev[i];
      dot += dp.dot(last_dp[i]);
      last_dp[i] = dp;
    }
    if (local && dot < 0.0) {
      h = std::max(0.5 * h, o.first_step);
    } else {
      h = std::min(h * std::clamp(0.9 * std::sqrt(trust / std::max(move, 1e-300)), 1.0, kGrow), o.max_step);
    }
  }
  for (int i = 0; i < nb; ++i) {
    s.v[i].setZero();
    s.w[i].setZero();
  }
  StepOptions check;
  stages::CheckState(m, s, check);
  if (s.status.ok() && !rep.converged && singular_joint >= 0) {
    s.status = {SimCode::kSingular, singular_iteration, singular_joint,
                "singular joint system in the static solve at implicit step " + std::to_string(singular_iteration) +
                    ", joint " + std::to_string(singular_joint)};
  }
  return rep;
}

}  // namespace cablepath
