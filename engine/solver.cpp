#include "engine/solver.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cablepath {

void StepOptions::Validate() const {
  auto fail = [](const char* name, double v) {
    std::ostringstream os;
    os << "invalid step option " << name << " = " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(dt) && dt > 0.0)) fail("dt [s]", dt);
  if (substeps < 1) fail("substeps", substeps);
  if (iterations < 1) fail("iterations", iterations);
  if (!(std::isfinite(max_speed) && max_speed > 0.0)) fail("max_speed [m/s]", max_speed);
  if (!(std::isfinite(max_distance) && max_distance > 0.0)) fail("max_distance [m]", max_distance);
}

ChainWorkspace::ChainWorkspace(const ChainModel& model) {
  const int nb = model.num_bodies();
  const int nj = model.num_joints();
  p_prev.resize(nb);
  q_prev.resize(nb);
  kin_start.resize(nb);
  inv_inertia_world.resize(nb);
  impulse.assign(nb, 0.0);
  lambda.resize(nj);
  constraint.resize(nj);
  jac_a.resize(nj);
  jac_b.resize(nj);
  diag.resize(nj);
  off.resize(nj);
  schur_solve.resize(nj);
  factor.resize(nj);
  rhs.resize(nj);
  y.resize(nj);
  dlambda.resize(nj);
  force.assign(nj, Vec6::Zero());
  contacts.reserve(4 * static_cast<size_t>(nb));
}

namespace {

// World-frame inverse inertia R diag(I^-1) R^T.
inline Mat3 InvInertiaWorld(const ChainModel& m, const ChainState& s, int i) {
  const Mat3 r = s.q[i].toRotationMatrix();
  return r * m.inv_inertia_[i].asDiagonal() * r.transpose();
}

// --- Stage 1: predict ---------------------------------------------------------------------
void Predict(const ChainModel& m, ChainState& s, ChainWorkspace& ws, double h, double frac) {
  const int nb = m.num_bodies();
  for (int i = 0; i < nb; ++i) {
    ws.p_prev[i] = s.p[i];
    ws.q_prev[i] = s.q[i];
    if (m.kinematic(i)) {
      // Prescribed pose: linear in position, slerp in orientation over the step.
      const Pose& a = ws.kin_start[i];
      const Pose& b = s.kinematic_target[i];
      s.p[i] = a.p + frac * (b.p - a.p);
      s.q[i] = a.q.slerp(frac, b.q).normalized();
      continue;
    }
    // Symplectic Euler prediction (XPBD, Macklin et al. 2016, Alg. 1 line 3).
    s.v[i] += h * (m.gravity_ + m.inv_mass_[i] * m.force_[i]);
    // Torque of the constant loads about the centre of mass, the force's lever arm following the body.
    const Vec3 torque = m.torque_[i] + (s.q[i] * m.force_point_[i]).cross(m.force_[i]);
    if (torque.squaredNorm() > 0.0) s.w[i] += h * (InvInertiaWorld(m, s, i) * torque);
    s.p[i] += h * s.v[i];
    ApplyRotation(s.q[i], h * s.w[i]);
  }
}

}  // namespace

// Eq. 1's relative configuration: C_pos = R_a^T (x_b - x_a), C_rot = 2 vec(q_rest^* q_a^* q_b).
void EvaluateJoint(const ChainModel& m, const ChainState& s, int j, Vec6& c, Mat6* jac_a,
                   Mat6* jac_b) {
  const int a = j, b = j + 1;
  const Mat3 ra = s.q[a].toRotationMatrix();
  const Mat3 rat = ra.transpose();
  const Vec3 arm_a = ra * m.anchor_a_[j];
  const Vec3 arm_b = s.q[b] * m.anchor_b_[j];
  const Vec3 xb = s.p[b] + arm_b;
  const Vec3 d = xb - (s.p[a] + arm_a);
  c.head<3>() = rat * d;
  Quat qrel = m.rest_rotation_conj_[j] * s.q[a].conjugate() * s.q[b];
  if (qrel.w() < 0.0) qrel.coeffs() = -qrel.coeffs();
  c.tail<3>() = 2.0 * qrel.vec();
  if (jac_a == nullptr) return;
  // d(2 vec(q))/d(left perturbation in the rest frame) = w I - [v]x (exact for this measure).
  const Mat3 g = qrel.w() * Mat3::Identity() - Skew(qrel.vec());
  const Mat3 rrest = m.rest_rotation_conj_[j].toRotationMatrix();
  const Mat3 grot = g * rrest * rat;
  Mat6& ja = *jac_a;
  Mat6& jb = *jac_b;
  ja.block<3, 3>(0, 0) = -rat;
  ja.block<3, 3>(0, 3) = rat * Skew(xb - s.p[a]);
  ja.block<3, 3>(3, 0).setZero();
  ja.block<3, 3>(3, 3) = -grot;
  jb.block<3, 3>(0, 0) = rat;
  jb.block<3, 3>(0, 3) = -rat * Skew(arm_b);
  jb.block<3, 3>(3, 0).setZero();
  jb.block<3, 3>(3, 3) = grot;
}

namespace {

// J * W for a body's block-diagonal inverse mass W = diag(w I, I_world^-1).
inline Mat6 TimesInvMass(const Mat6& jac, double w, const Mat3& iinv) {
  Mat6 out;
  out.leftCols<3>() = jac.leftCols<3>() * w;
  out.rightCols<3>() = jac.rightCols<3>() * iinv;
  return out;
}

inline Vec6 BodyDelta(const ChainState& s, const ChainWorkspace& ws, int i) {
  Vec6 d;
  d.head<3>() = s.p[i] - ws.p_prev[i];
  d.tail<3>() = RotationDelta(s.q[i], ws.q_prev[i]);
  return d;
}

// --- Stage 3: all joints at once, direct block-tridiagonal solve ----------------------------
void SolveJoints(const ChainModel& m, ChainState& s, ChainWorkspace& ws, double h) {
  const int nj = m.num_joints();
  const int nb = m.num_bodies();
  std::vector<Mat3>& iinv = ws.inv_inertia_world;
  for (int i = 0; i < nb; ++i) iinv[i] = InvInertiaWorld(m, s, i);
  const double inv_h2 = 1.0 / (h * h);
  // Assemble D_j, E_j and the right-hand side.
  for (int j = 0; j < nj; ++j) {
    const int a = j, b = j + 1;
    EvaluateJoint(m, s, j, ws.constraint[j], &ws.jac_a[j], &ws.jac_b[j]);
    const Mat6& ja = ws.jac_a[j];
    const Mat6& jb = ws.jac_b[j];
    Mat6 dj = Mat6::Zero();
    if (!m.kinematic(a)) dj.noalias() += TimesInvMass(ja, m.inv_mass_[a], iinv[a]) * ja.transpose();
    if (!m.kinematic(b)) {
      const Mat6 jbw = TimesInvMass(jb, m.inv_mass_[b], iinv[b]);
      dj.noalias() += jbw * jb.transpose();
    }
    // XPBD with damping (Macklin et al. 2016, Eqs. 18 and 26), rows scaled by (1 + gamma)^-1:
    // alpha~ = alpha / h^2, gamma = alpha~ zeta h = alpha zeta / h.
    const Vec6& alpha = m.compliance_[j];
    const Vec6 alpha_t = alpha * inv_h2;
    const Vec6 gamma = alpha.cwiseProduct(m.damping_[j]) / h;
    const Vec6 scale = (Vec6::Ones() + gamma).cwiseInverse();
    dj.diagonal() += alpha_t.cwiseProduct(scale);
    ws.diag[j] = dj;
    // Relative motion this substep (kinematic bodies included) for Eq. 1's damping term.
    Vec6 jdx;
    jdx.noalias() = ja * BodyDelta(s, ws, a);
    jdx.noalias() += jb * BodyDelta(s, ws, b);
    ws.rhs[j] = (-ws.constraint[j] - alpha_t.cwiseProduct(ws.lambda[j]) - gamma.cwiseProduct(jdx))
                    .cwiseProduct(scale);
  }
  for (int j = 0; j + 1 < nj; ++j) {
    const int b = j + 1;
    if (m.kinematic(b)) {
      ws.off[j].setZero();
    } else {
      ws.off[j].noalias() =
          TimesInvMass(ws.jac_b[j], m.inv_mass_[b], iinv[b]) * ws.jac_a[j + 1].transpose();
    }
  }
  // Block Thomas / block LDL^T: S_0 = D_0; S_j = D_j - E_{j-1}^T S_{j-1}^{-1} E_{j-1}.
  for (int j = 0; j < nj; ++j) {
    Mat6 sj = ws.diag[j];
    Vec6 yj = ws.rhs[j];
    if (j > 0) {
      const Mat6& x = ws.schur_solve[j - 1];
      sj.noalias() -= ws.off[j - 1].transpose() * x;
      yj.noalias() -= x.transpose() * ws.y[j - 1];
    }
    ws.factor[j].compute(sj);
    ws.y[j] = yj;
    if (j + 1 < nj) ws.schur_solve[j] = ws.factor[j].solve(ws.off[j]);
  }
  for (int j = nj - 1; j >= 0; --j) {
    Vec6 r = ws.y[j];
    if (j + 1 < nj) r.noalias() -= ws.off[j] * ws.dlambda[j + 1];
    ws.dlambda[j] = ws.factor[j].solve(r);
  }
  // Apply dx_i = W_i (J_{i-1,b}^T dl_{i-1} + J_{i,a}^T dl_i).
  for (int i = 0; i < nb; ++i) {
    if (m.kinematic(i)) continue;
    Vec6 g = Vec6::Zero();
    if (i > 0) g.noalias() += ws.jac_b[i - 1].transpose() * ws.dlambda[i - 1];
    if (i < nj) g.noalias() += ws.jac_a[i].transpose() * ws.dlambda[i];
    s.p[i] += m.inv_mass_[i] * g.head<3>();
    ApplyRotation(s.q[i], iinv[i] * g.tail<3>());
  }
  for (int j = 0; j < nj; ++j) ws.lambda[j] += ws.dlambda[j];
}

// --- Stage 4: contacts, position-level non-penetration and Coulomb friction -----------------
// (Mueller et al. 2020, "Detailed rigid body simulation with extended position based dynamics",
// Sec. 3.5: normal correction with zero compliance, static friction clamped by mu lambda_n.)
void SolveContacts(const ChainModel& m, ChainState& s, ChainWorkspace& ws, double h) {
  for (ContactPlane& c : ws.contacts) {
    const int i = c.body;
    const Mat3 iinv = InvInertiaWorld(m, s, i);
    const Vec3 r = s.q[i] * c.r_local;
    const Vec3 x = s.p[i] + r;
    const double depth = (x - c.point).dot(c.normal);
    if (depth >= 0.0 && c.lambda_n == 0.0) continue;
    // Normal: push out to the plane; accumulated multiplier stays >= 0 (no adhesion).
    const Vec3 rn = r.cross(c.normal);
    const double w_n = m.inv_mass_[i] + rn.dot(iinv * rn);
    double dl = -depth / w_n;
    if (c.lambda_n + dl < 0.0) dl = -c.lambda_n;
    c.lambda_n += dl;
    s.p[i] += m.inv_mass_[i] * dl * c.normal;
    ApplyRotation(s.q[i], iinv * (rn * dl));
    if (c.friction <= 0.0 || c.lambda_n <= 0.0) continue;
    // Friction: tangential slip of the contact point relative to the obstacle this substep.
    const Vec3 r2 = s.q[i] * c.r_local;
    const Vec3 x_prev = ws.p_prev[i] + ws.q_prev[i] * c.r_local;
    Vec3 slip = (s.p[i] + r2) - x_prev - h * c.obstacle_velocity;
    slip -= slip.dot(c.normal) * c.normal;
    const double slip_len = slip.norm();
    if (slip_len < 1e-15) continue;
    const Vec3 t = slip / slip_len;
    const Vec3 rt = r2.cross(t);
    const double w_t = m.inv_mass_[i] + rt.dot(iinv * rt);
    double dlt = slip_len / w_t;
    const double limit = c.friction * c.lambda_n;
    if (dlt > limit) dlt = limit;  // kinetic: slide, friction bounded by mu * normal
    s.p[i] -= m.inv_mass_[i] * dlt * t;
    ApplyRotation(s.q[i], -(iinv * (rt * dlt)));
  }
}

// --- Stage 5: velocities from positions ----------------------------------------------------
void UpdateVelocities(const ChainModel& m, ChainState& s, const ChainWorkspace& ws, double h) {
  const double inv_h = 1.0 / h;
  for (int i = 0; i < m.num_bodies(); ++i) {
    s.v[i] = (s.p[i] - ws.p_prev[i]) * inv_h;
    s.w[i] = RotationDelta(s.q[i], ws.q_prev[i]) * inv_h;
  }
}

// --- Stage 6: finite and bounded -------------------------------------------------------------
void CheckState(const ChainModel& m, ChainState& s, const StepOptions& o) {
  for (int i = 0; i < m.num_bodies(); ++i) {
    const bool finite = s.p[i].allFinite() && s.q[i].coeffs().allFinite() && s.v[i].allFinite() &&
                        s.w[i].allFinite();
    if (!finite) {
      s.status = {SimCode::kNonFinite, s.step, i,
                  "non-finite state at step " + std::to_string(s.step) + ", body " +
                      std::to_string(i)};
      return;
    }
    if (s.v[i].norm() > o.max_speed || s.p[i].norm() > o.max_distance) {
      std::ostringstream os;
      os << "diverged at step " << s.step << ", body " << i << ": speed " << s.v[i].norm()
         << " m/s, distance " << s.p[i].norm() << " m";
      s.status = {SimCode::kDiverged, s.step, i, os.str()};
      return;
    }
  }
}

}  // namespace

const SimStatus& Step(const ChainModel& m, ChainState& s, const StepOptions& o, ChainWorkspace& ws,
                      ContactSource* source) {
  if (!s.status.ok()) return s.status;
  const int nb = m.num_bodies();
  const double h = o.dt / o.substeps;
  for (int i = 0; i < nb; ++i) {
    ws.kin_start[i] = Pose{s.p[i], s.q[i]};
    ws.impulse[i] = 0.0;
  }
  for (int sub = 0; sub < o.substeps; ++sub) {
    Predict(m, s, ws, h, static_cast<double>(sub + 1) / o.substeps);
    ws.contacts.clear();
    if (source != nullptr) source->Detect(m, s, ws.contacts);
    for (int j = 0; j < m.num_joints(); ++j) ws.lambda[j].setZero();
    for (int it = 0; it < o.iterations; ++it) {
      SolveJoints(m, s, ws, h);
      if (!ws.contacts.empty()) SolveContacts(m, s, ws, h);
    }
    UpdateVelocities(m, s, ws, h);
    // Joint reactions (Eq. 1's force and torque) from the multipliers: f = lambda / h^2.
    const double inv_h2 = 1.0 / (h * h);
    for (int j = 0; j < m.num_joints(); ++j) ws.force[j] = ws.lambda[j] * inv_h2;
    for (const ContactPlane& c : ws.contacts) ws.impulse[c.body] += c.lambda_n / h;
  }
  s.time += o.dt;
  CheckState(m, s, o);
  ++s.step;
  return s.status;
}

}  // namespace cablepath
