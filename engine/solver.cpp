#include "engine/solver.h"

#include "engine/stages.h"
#include "engine/body_stages.h"
#include "engine/contact_pass.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace cablepath {

using internal::Col6;
using internal::ContactLambda;
using internal::CoreArrays;
using internal::JointRows;
using internal::RowsOf;
using internal::Scratch;
namespace core = internal::core;
namespace bodies = internal::bodies;
namespace contacts = internal::contacts;

void StepOptions::Validate() const {
  auto fail = [](const char* name, double v) {
    std::ostringstream os;
    os << "invalid step option " << name << " = " << v;
    throw std::invalid_argument(os.str());
  };
  auto fail_count = [](const char* name, int v) {
    throw std::invalid_argument(std::string("invalid step option ") + name + " = " + std::to_string(v));
  };
  if (!(std::isfinite(dt) && dt > 0.0)) fail("dt [s]", dt);
  // At most 1000 each (as a scenario's, optimize/scenario.h): a step is at most 10^6 joint solves
  // (substeps=10^9 once made one step run for minutes, deaf to Ctrl-C).
  if (substeps < 1 || substeps > 1000) fail_count("substeps (1 to 1000)", substeps);
  if (iterations < 1 || iterations > 1000) fail_count("iterations (1 to 1000)", iterations);
  if (contact_iterations < iterations) fail_count("contact_iterations (must be >= iterations)", contact_iterations);
  if (contact_iterations > 1000) fail_count("contact_iterations (at most 1000)", contact_iterations);
  if (!(std::isfinite(max_speed) && max_speed > 0.0)) fail("max_speed [m/s]", max_speed);
  if (!(std::isfinite(max_distance) && max_distance > 0.0)) fail("max_distance [m]", max_distance);
  if (!(std::isfinite(max_depenetration_speed) && max_depenetration_speed > 0.0))
    fail("max_depenetration_speed [m/s]", max_depenetration_speed);
}

namespace internal {

Scratch::Scratch(const ChainModel& model) {
  const int nb = model.num_bodies();
  const int nj = model.num_joints();
  p_prev.resize(nb);
  q_prev.resize(nb);
  kin_start.resize(nb);
  inv_inertia_world.resize(nb);
  lambda.resize(nj);
  constraint.resize(nj);
  tension_stiffness.assign(nb, Mat3::Zero());
  tensioned.assign(nb, 0);
  rows.resize(nj);
  schur_solve.resize(nj);
  factor.resize(nj);
  y.resize(nj);
  dlambda.resize(nj);
  core = CoreArrays<double>(nb, nj);
  contacts.reserve(4 * static_cast<size_t>(nb));
  contact_lambda.reserve(4 * static_cast<size_t>(nb));
}

Scratch& ScratchOf(ChainWorkspace& ws) { return *ws.scratch_; }

}  // namespace internal

ChainWorkspace::ChainWorkspace() = default;
ChainWorkspace::ChainWorkspace(const ChainModel& model)
    : scratch_(std::make_unique<internal::Scratch>(model)), model_id_(model.id()) {}
ChainWorkspace::~ChainWorkspace() = default;
ChainWorkspace::ChainWorkspace(ChainWorkspace&&) noexcept = default;
ChainWorkspace& ChainWorkspace::operator=(ChainWorkspace&&) noexcept = default;

namespace {

// "built for model #A, used with model #B (n bodies)", or "" where the ids agree.
std::string ModelMismatch(uint64_t built_for, const ChainModel& model) {
  if (built_for == model.id()) return "";
  std::ostringstream os;
  os << "built for " << (built_for == 0 ? std::string("no model") : "model #" + std::to_string(built_for))
     << ", used with model #" << model.id() << " (" << model.num_bodies() << " bodies)";
  return os.str();
}

// "n positions, ... for a model of N bodies", or "" where every array of the state has one entry
// per body.
std::string StateMismatch(const ChainModel& model, const ChainState& state) {
  const size_t nb = static_cast<size_t>(model.num_bodies());
  if (state.p.size() == nb && state.q.size() == nb && state.v.size() == nb && state.w.size() == nb &&
      state.kinematic_target.size() == nb)
    return "";
  std::ostringstream os;
  os << state.p.size() << " positions, " << state.q.size() << " orientations, " << state.v.size() << " velocities, "
     << state.w.size() << " angular velocities, " << state.kinematic_target.size()
     << " kinematic targets for a model of " << nb << " bodies";
  return os.str();
}

}  // namespace

void ChainWorkspace::CheckMatch(const ChainModel& model, const ChainState& state) const {
  if (const std::string e = ModelMismatch(model_id_, model); !e.empty())
    throw std::invalid_argument("chain workspace: " + e);
  if (const std::string e = StateMismatch(model, state); !e.empty()) throw std::invalid_argument("chain state: " + e);
}

StepResult::StepResult(const ChainModel& model)
    : joint_force(model.num_joints(), Vec6::Zero()), impulse(model.num_bodies(), 0.0) {}

namespace stages {

// World-frame inverse inertia R diag(I^-1) R^T.
inline Mat3 InvInertiaWorld(const ChainModel& m, const ChainState& s, int i) {
  const Mat3 r = s.q[i].toRotationMatrix();
  return r * m.inv_inertia(i).asDiagonal() * r.transpose();
}

// --- Stage 0: the joints' tension in the rotational inertia ---------------------------------
// XPBD's linearised solve keeps C's first derivatives and drops its second: for the translation
// rows, how the torque of a joint's force changes as its body turns (the geometric stiffness).
// A force F at the arm a (world, from the body's centre to its joint point) has the torque a x F;
// the body turned by dtheta, it changes by -K dtheta with K = (F . a) I - a F^T. Under tension
// (F . a > 0: the joint pulls its point away from the centre), F's part along the arm gives
// K = (F . a) (I - a a^T / |a|^2), positive semi-definite; compression and F's part across the
// arm are left out (they only soften: there Gauss-Newton's step is the safe one). The step then
// uses (I_world + h^2 sum K)^-1 as each body's rotational inverse mass, in the prediction and in
// every solve: the linearised implicit step becomes Newton's instead of Gauss-Newton's (Andrews,
// Teichmann, Kry 2017, "Geometric stiffness for real-time constrained multibody dynamics";
// Tournier et al. 2015, "Stable constrained dynamics"). F is the springs' force -kappa C of the
// state at the substep's start, so the step stays a function of the state. Without it, a cable
// pulled taut between its guides (T l h^2 / I ~ 2e3 per kN) overshoots and diverges. Only joints
// with equal x, y, z springs (world rows, whose C = x_b - x_a has exactly this Hessian). A static
// equilibrium is unchanged by it; the dynamic step's rotational inertia becomes I + h^2 K
// (docs/MODEL.md, "The joints' tension in the rotational inertia").
void TensionStiffness(const ChainModel& m, const ChainState& s, Scratch& ws) {
  const int nb = m.num_bodies();
  for (int i = 0; i < nb; ++i) {
    ws.tension_stiffness[i].setZero();
    ws.tensioned[i] = 0;
  }
  auto add = [&](int i, const Vec3& arm, const Vec3& f) {
    const double t = f.dot(arm);
    if (m.kinematic(i) || !(t > 0.0)) return;
    Mat3& k = ws.tension_stiffness[i];
    k.diagonal().array() += t;
    k.noalias() -= (t / arm.squaredNorm()) * (arm * arm.transpose());
    ws.tensioned[i] = 1;
  };
  for (int j = 0; j < m.num_joints(); ++j) {
    if (!m.isotropic_translation(j)) continue;
    const int a = j, b = j + 1;
    const Vec3 arm_a = s.q[a] * m.anchor_a(j), arm_b = s.q[b] * m.anchor_b(j);
    const Vec3 f_b = -((s.p[b] + arm_b) - (s.p[a] + arm_a)) / m.compliance(j)[0];  // on b; -f_b on a
    add(b, arm_b, f_b);
    add(a, arm_a, -f_b);
  }
}

// (I_world + h^2 K)^-1 of a body under tension (ws.substep_h: the substep).
inline Mat3 TensionedInvInertia(const ChainModel& m, const ChainState& s, const Scratch& ws, int i) {
  const Mat3 r = s.q[i].toRotationMatrix();
  const Mat3 inertia = r * m.inv_inertia(i).cwiseInverse().asDiagonal() * r.transpose();
  return (inertia + (ws.substep_h * ws.substep_h) * ws.tension_stiffness[i]).inverse();
}

// Whether free body i's constant loads can have a torque: a torque, or a force off its centre.
inline bool LoadTorque(const ChainModel& m, int i) {
  return !m.kinematic(i) &&
         (m.torque(i).squaredNorm() > 0.0 || (m.force(i).squaredNorm() > 0.0 && m.force_point(i).squaredNorm() > 0.0));
}

// --- Stage 1: predict ---------------------------------------------------------------------
void Predict(const ChainModel& m, ChainState& s, Scratch& ws, double h, double frac) {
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
    s.v[i] += h * (m.gravity() + m.inv_mass(i) * m.force(i));
    // Torque of the constant loads about the centre of mass, the force's lever arm following the body
    // (none in the common case, skipped).
    if (!LoadTorque(m, i)) {
      s.p[i] += h * s.v[i];
      ApplyRotation(s.q[i], h * s.w[i]);
      continue;
    }
    const Vec3 torque = m.torque(i) + (s.q[i] * m.force_point(i)).cross(m.force(i));
    if (torque.squaredNorm() > 0.0) {
      const Mat3 iinv = ws.tensioned[i] ? TensionedInvInertia(m, s, ws, i) : InvInertiaWorld(m, s, i);
      s.w[i] += h * (iinv * torque);
    }
    s.p[i] += h * s.v[i];
    ApplyRotation(s.q[i], h * s.w[i]);
  }
}

}  // namespace stages

// Eq. 1's relative configuration: C_pos = R_a^T (x_b - x_a), C_rot = 2 vec(q_rest^* q_a^* q_b).
// Its Jacobian has the block structure J_a = [[-R_a^T, B_a], [0, -G]], J_b = [[R_a^T, B_b], [0, G]]
// (columns: dp, dtheta in world frame), which the assembly below exploits.
static void EvaluateJointRows(const ChainModel& m, const ChainState& s, int j, Vec6& c, JointRows* rows) {
  const int a = j, b = j + 1;
  const Mat3 ra = s.q[a].toRotationMatrix();
  const Mat3 rat = ra.transpose();
  const Vec3 arm_a = ra * m.anchor_a(j);
  const Vec3 arm_b = s.q[b] * m.anchor_b(j);
  const Vec3 xb = s.p[b] + arm_b;
  const Vec3 d = xb - (s.p[a] + arm_a);
  Quat qrel = m.rest_rotation_conj(j) * s.q[a].conjugate() * s.q[b];
  if (qrel.w() < 0.0) qrel.coeffs() = -qrel.coeffs();
  c.tail<3>() = 2.0 * qrel.vec();
  // With equal translational springs the translation rows may be taken in the world frame
  // instead of frame a (an orthogonal change of rows leaves alpha I, and so the solution, as it
  // is): then R_a^T drops out of the translation blocks.
  const bool world_rows = m.isotropic_translation(j);
  c.head<3>() = world_rows ? d : Vec3(rat * d);
  if (rows == nullptr) return;
  // d(2 vec(q))/d(left perturbation in the rest frame) = w I - [v]x (exact for this measure).
  const Mat3 g = qrel.w() * Mat3::Identity() - Skew(qrel.vec());
  if (world_rows) {
    rows->rt.setIdentity();
    rows->ba = Skew(arm_a);
    rows->bb = -Skew(arm_b);
  } else {
    rows->rt = rat;
    rows->ba.noalias() = rat * Skew(xb - s.p[a]);
    rows->bb.noalias() = -rat * Skew(arm_b);
  }
  if (m.rest_identity(j)) {
    rows->g.noalias() = g * rat;
  } else {
    rows->g.noalias() = g * (m.rest_rotation_conj(j).toRotationMatrix() * rat);
  }
}

void EvaluateJoint(const ChainModel& model, const ChainState& state, int j, Vec6& c) {
  EvaluateJointRows(model, state, j, c, nullptr);
}

namespace stages {

// --- Stage 3: all joints at once, direct block-tridiagonal solve ----------------------------
// XPBD (Macklin et al. 2016) with all six rows of every joint solved together, as in the direct
// solver for stiff rods of Deul et al. 2018: (J W J^T + alpha~') dlambda = rhs is block
// tridiagonal along the chain (6x6 blocks), factorised by block Cholesky in linear time.
// Parts, each a function (inlined: the many small fixed-size Eigen products fold into one loop
// body, flattened):
//   AssembleJoint     D_j, r_j and the coupling E_j of joint j (from its Jacobian blocks);
//   FactorJoint       L_j L_j^T = D_j - Y_{j-1}^T Y_{j-1}, z_j = L_j^{-1} (r_j - Y_{j-1}^T z_{j-1}),
//                     Y_j = L_j^{-1} E_j;
//   BackSubstitute    x_j = L_j^{-T} (z_j - Y_j x_{j+1}), from the last joint back;
//   ApplyCorrections  dx_i = W_i (J_{i-1,b}^T dl_{i-1} + J_{i,a}^T dl_i) on every free body.
// Assembly and factorisation alternate joint by joint in one forward sweep: a joint's Schur
// complement needs the previous joint's factor, and its blocks are used once, at once (none of
// the 6x6 diagonal blocks is stored).

// The static solve's terms as the parts use them (null in the dynamic step).
struct StaticInputs {
  const std::vector<Vec6>* external_move = nullptr;
  const std::vector<Mat6>* inv_mass = nullptr;
  // Per body: W_i is dense (a contact's stiffness couples its translation and rotation); else it
  // is diag(w I, I^-1) and the structured blocks below apply.
  const std::vector<char>* dense = nullptr;
};

// The lower triangle of (J W J^T)_jj for bodies whose W is diag(w I, I^-1), compliance not yet
// added; xb = bb Ib (for the coupling E_j).
// Blocks of J W J^T (J_a = [[-rt, ba], [0, -g]], J_b = [[rt, bb], [0, g]]):
//   TL = ba Ia ba^T + bb Ib bb^T + rt (wa + wb) rt^T     (rt = I for world rows)
//   BL = g (Ib bb^T - Ia ba^T)                          (= TR^T)
//   BR = g (Ia + Ib) g^T
inline void StructuredDiagonal(const JointRows& r, bool dyn_a, bool dyn_b, double wa, const Mat3& ia, double wb,
                               const Mat3& ib, Mat6& sj, Mat3& xb) {
  Mat3 tl = Mat3::Zero(), bl = Mat3::Zero(), inv_i = Mat3::Zero();
  Mat3 xa = Mat3::Zero();  // ba Ia
  xb.setZero();
  if (dyn_a) {
    xa.noalias() = r.ba * ia;
    inv_i += ia;
    tl.diagonal().array() += wa;  // w A A^T = w I (A orthogonal)
  }
  if (dyn_b) {
    xb.noalias() = r.bb * ib;
    inv_i += ib;
    tl.diagonal().array() += wb;
  }
  for (int c = 0; c < 3; ++c)
    for (int rr = c; rr < 3; ++rr) tl(rr, c) += xa.row(rr).dot(r.ba.row(c)) + xb.row(rr).dot(r.bb.row(c));
  bl.noalias() = r.g * (xb - xa).transpose();
  const Mat3 gi = r.g * inv_i;
  for (int c = 0; c < 3; ++c)
    for (int rr = c; rr < 3; ++rr) {
      sj(rr, c) = tl(rr, c);
      sj(rr + 3, c + 3) = gi.row(rr).dot(r.g.row(c));
    }
  sj.bottomLeftCorner<3, 3>() = bl;
}

// E_j = J_{j,b} W_{j+1} J_{j+1,a}^T (shared body j + 1, W_{j+1} = diag(wb I, Ib), xb = bb Ib).
inline void StructuredCoupling(const ChainModel& m, int j, const JointRows& r, const JointRows& r1, double wb,
                               const Mat3& ib, const Mat3& xb, Mat6& e) {
  const Mat3 gw = r.g * ib;
  Mat3 etl;
  if (m.isotropic_translation(j) && m.isotropic_translation(j + 1)) {
    etl = Mat3::Identity() * -wb;
  } else {
    etl.noalias() = -wb * (r.rt * r1.rt.transpose());
  }
  etl.noalias() += xb * r1.ba.transpose();
  e.topLeftCorner<3, 3>() = etl;
  e.topRightCorner<3, 3>().noalias() = -xb * r1.g.transpose();
  e.bottomLeftCorner<3, 3>().noalias() = gw * r1.ba.transpose();
  e.bottomRightCorner<3, 3>().noalias() = -gw * r1.g.transpose();
}

// Joint j's Jacobian blocks for body a and body b as dense 6x6 matrices (columns dp, dtheta).
inline void DenseJacobians(const JointRows& r, Mat6& ja, Mat6& jb) {
  ja << -r.rt, r.ba, Mat3::Zero(), -r.g;
  jb << r.rt, r.bb, Mat3::Zero(), r.g;
}

// The static solve's D_j, r_j and E_j: as AssembleJoint, with each free body's inverse mass W_i
// given as a 6x6 matrix (world frame; engine/equilibrium.cpp). Where neither body's W is dense
// (no contact spring on it in this step: most bodies), W = diag(w I, I^-1) (I with the joints'
// tension) and the structured blocks apply; where one is (a contact's stiffness at its lever arm
// couples the body's translation and rotation), the blocks are formed densely:
// D_j = J_a W_a J_a^T + J_b W_b J_b^T + alpha / h^2, E_j = J_{j,b} W_{j+1} J_{j+1,a}^T;
// r_j = -C - (alpha / h^2) lambda - J dx_ext. No damping (an equilibrium has no velocity).
// Not inlined into the flattened joint solve: the static solve is not the hot loop, and its dense
// 6x6 products, flattened, multiply the file's compile time (several minutes under the sanitizers).
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void
AssembleJointStatic(const ChainModel& m, Scratch& ws, int j, double h, const StaticInputs& st, Mat6& sj, Vec6& zj) {
  const int nj = m.num_joints();
  const int a = j, b = j + 1;
  const std::vector<Mat6>& w = *st.inv_mass;
  const JointRows& r = ws.rows[j];
  const bool dyn_a = !m.kinematic(a), dyn_b = !m.kinematic(b);
  // No per-body flags: every W dense.
  const bool dense_a = dyn_a && (st.dense == nullptr || (*st.dense)[a]);
  const bool dense_b = dyn_b && (st.dense == nullptr || (*st.dense)[b]);
  const Vec6 alpha_t = m.compliance(j) / (h * h);
  const Mat3 ib = w[b].bottomRightCorner<3, 3>();
  Mat3 xb;
  Mat6 ja, jb;  // formed where a body's W is dense
  if (!dense_a && !dense_b) {
    const Mat3 ia = w[a].bottomRightCorner<3, 3>();
    StructuredDiagonal(r, dyn_a, dyn_b, w[a](0, 0), ia, w[b](0, 0), ib, sj, xb);
    sj.diagonal() += alpha_t;
  } else {
    DenseJacobians(r, ja, jb);
    sj = alpha_t.asDiagonal();
    if (dyn_a) sj.noalias() += ja * w[a] * ja.transpose();
    if (dyn_b) sj.noalias() += jb * w[b] * jb.transpose();
    xb.noalias() = r.bb * ib;
  }
  zj = -ws.constraint[j] - alpha_t.cwiseProduct(ws.lambda[j]);
  if (st.external_move) {
    // J_a dx_a + J_b dx_b from the blocks.
    const Vec6& xa_ext = (*st.external_move)[a];
    const Vec6& xb_ext = (*st.external_move)[b];
    Vec6 jdx;
    jdx.head<3>().noalias() = r.rt * (xb_ext.head<3>() - xa_ext.head<3>());
    jdx.head<3>().noalias() += r.ba * xa_ext.tail<3>();
    jdx.head<3>().noalias() += r.bb * xb_ext.tail<3>();
    jdx.tail<3>().noalias() = r.g * (xb_ext.tail<3>() - xa_ext.tail<3>());
    zj -= jdx;
  }
  if (j + 1 == nj || !dyn_b) return;
  if (!dense_b) {
    StructuredCoupling(m, j, r, ws.rows[j + 1], w[b](0, 0), ib, xb, ws.schur_solve[j]);
    return;
  }
  // dense_b: jb was formed above.
  Mat6 ja1, jb1;
  DenseJacobians(ws.rows[j + 1], ja1, jb1);
  ws.schur_solve[j].noalias() = jb * w[b] * ja1.transpose();
}

// The block Cholesky step of joint j: Schur complement of the joints before, factor, forward
// solve of z_j and of Y_j = L_j^{-1} E_j. S_j is SPD (mass-weighted Gram matrix plus positive
// compliance); a failed pivot can only come from a non-finite or degenerate state: recorded in
// ws.factor_failed (the first such joint), and the step reports it.
inline void FactorJoint(const ChainModel& m, Scratch& ws, int j, Mat6& sj, Vec6& zj) {
  const int nj = m.num_joints();
  if (j > 0) {
    const Mat6& y = ws.schur_solve[j - 1];
    for (int c = 0; c < 6; ++c)
      for (int rr = c; rr < 6; ++rr) sj(rr, c) -= y.col(rr).dot(y.col(c));
    zj.noalias() -= y.transpose() * ws.y[j - 1];
  }
  if (!ws.factor[j].Factor(sj) && ws.factor_failed < 0) ws.factor_failed = j;
  ws.factor[j].ForwardSolve(zj.data());
  ws.y[j] = zj;
  if (j + 1 == nj) return;
  if (m.kinematic(j + 1)) {
    ws.schur_solve[j].setZero();  // no shared free body: joints j and j + 1 are uncoupled
    return;
  }
  ws.factor[j].ForwardSolve(ws.schur_solve[j]);
}

inline void BackSubstitute(const ChainModel& m, Scratch& ws) {
  const int nj = m.num_joints();
  for (int j = nj - 1; j >= 0; --j) {
    Vec6 x = ws.y[j];
    if (j + 1 < nj) x.noalias() -= ws.schur_solve[j] * ws.dlambda[j + 1];
    ws.factor[j].BackSolve(x.data());
    ws.dlambda[j] = x;
  }
}

// dx_i = W_i (J_{i-1,b}^T dl_{i-1} + J_{i,a}^T dl_i) on every free body, W_i dense (the static
// solve's), plus its external move; the exact rotation (its steps may turn a body by tenths of a
// radian).
inline void ApplyCorrectionsStatic(const ChainModel& m, ChainState& s, const Scratch& ws, const StaticInputs& st) {
  const std::vector<Vec6>* external_move = st.external_move;
  const std::vector<Mat6>& inv_mass = *st.inv_mass;
  const int nj = m.num_joints();
  const int nb = m.num_bodies();
  for (int i = 0; i < nb; ++i) {
    if (m.kinematic(i)) continue;
    Vec3 gp = Vec3::Zero(), gr = Vec3::Zero();
    if (i > 0) {
      const JointRows& r = ws.rows[i - 1];
      const Vec6& dl = ws.dlambda[i - 1];
      gp.noalias() += r.rt.transpose() * dl.head<3>();
      gr.noalias() += r.bb.transpose() * dl.head<3>();
      gr.noalias() += r.g.transpose() * dl.tail<3>();
    }
    if (i < nj) {
      const JointRows& r = ws.rows[i];
      const Vec6& dl = ws.dlambda[i];
      gp.noalias() -= r.rt.transpose() * dl.head<3>();
      gr.noalias() += r.ba.transpose() * dl.head<3>();
      gr.noalias() -= r.g.transpose() * dl.tail<3>();
    }
    Vec6 g;
    g << gp, gr;
    const Vec6 dx = inv_mass[i] * g;
    s.p[i] += dx.head<3>();
    Vec3 rot = dx.tail<3>();
    if (external_move) {
      s.p[i] += (*external_move)[i].head<3>();
      rot += (*external_move)[i].tail<3>();
    }
    const double angle = rot.norm();
    if (angle > 0.0) s.q[i] = (Quat(Eigen::AngleAxisd(angle, rot / angle)) * s.q[i]).normalized();
  }
}

// The static solve's joint solve (engine/equilibrium.cpp): Eigen blocks, dense where a contact's
// spring couples a body's translation and rotation.
#if defined(__GNUC__)
__attribute__((flatten))
#endif
static void
SolveJointsStatic(const ChainModel& m, ChainState& s, Scratch& ws, double h, const StaticInputs& st) {
  const int nj = m.num_joints();
  for (int j = 0; j < nj; ++j) EvaluateJointRows(m, s, j, ws.constraint[j], &ws.rows[j]);
  ws.factor_failed = -1;
  for (int j = 0; j < nj; ++j) {
    Mat6 sj;
    Vec6 zj;
    AssembleJointStatic(m, ws, j, h, st, sj, zj);
    FactorJoint(m, ws, j, sj, zj);
  }
  BackSubstitute(m, ws);
  ApplyCorrectionsStatic(m, s, ws, st);
  for (int j = 0; j < nj; ++j) ws.lambda[j] += ws.dlambda[j];
}

// Lane `to` of the arrays made a copy of lane `from`: the core's inputs (poses now and at the
// substep's start, multipliers), and with `velocities` the step's velocities too.
template <class V>
void CopyLane(const ChainModel& m, CoreArrays<V>& ca, int from, int to, bool velocities) {
  using lanes::Get;
  using lanes::Put;
  for (int i = 0; i < m.num_bodies(); ++i) {
    for (int k = 0; k < 3; ++k) {
      Put(ca.p[i][k], to, Get(ca.p[i][k], from));
      Put(ca.p_prev[i][k], to, Get(ca.p_prev[i][k], from));
      if (!velocities) continue;
      Put(ca.v[i][k], to, Get(ca.v[i][k], from));
      Put(ca.w[i][k], to, Get(ca.w[i][k], from));
    }
    for (int k = 0; k < 4; ++k) {
      Put(ca.q[i][k], to, Get(ca.q[i][k], from));
      Put(ca.q_prev[i][k], to, Get(ca.q_prev[i][k], from));
    }
  }
  for (int j = 0; j < m.num_joints(); ++j)
    for (int k = 0; k < 6; ++k) Put(ca.lambda[j][k], to, Get(ca.lambda[j][k], from));
}

// A chain's state and lane l of the arrays, one into the other: every body's pose (p, q), with
// `velocities` its velocities (v, w) too.
template <class V>
void PutState(const ChainModel& m, const ChainState& s, CoreArrays<V>& ca, int l, bool velocities) {
  using lanes::Put;
  for (int i = 0; i < m.num_bodies(); ++i) {
    for (int k = 0; k < 3; ++k) Put(ca.p[i][k], l, s.p[i][k]);
    for (int k = 0; k < 4; ++k) Put(ca.q[i][k], l, s.q[i].coeffs()[k]);
    if (!velocities) continue;
    for (int k = 0; k < 3; ++k) {
      Put(ca.v[i][k], l, s.v[i][k]);
      Put(ca.w[i][k], l, s.w[i][k]);
    }
  }
}
template <class V>
void GetState(const ChainModel& m, ChainState& s, const CoreArrays<V>& ca, int l, bool velocities) {
  using lanes::Get;
  for (int i = 0; i < m.num_bodies(); ++i) {
    for (int k = 0; k < 3; ++k) s.p[i][k] = Get(ca.p[i][k], l);
    for (int k = 0; k < 4; ++k) s.q[i].coeffs()[k] = Get(ca.q[i][k], l);
    if (!velocities) continue;
    for (int k = 0; k < 3; ++k) {
      s.v[i][k] = Get(ca.v[i][k], l);
      s.w[i][k] = Get(ca.w[i][k], l);
    }
  }
}
// The poses at the substep's start and, with `lambda`, the multipliers: lane l of the arrays into
// the scratch (`into`) or back.
template <class V>
void MovePrev(const ChainModel& m, Scratch& ws, CoreArrays<V>& ca, int l, bool into, bool lambda) {
  using lanes::Get;
  using lanes::Put;
  for (int i = 0; i < m.num_bodies(); ++i) {
    for (int k = 0; k < 3; ++k)
      into ? void(ws.p_prev[i][k] = Get(ca.p_prev[i][k], l)) : Put(ca.p_prev[i][k], l, ws.p_prev[i][k]);
    for (int k = 0; k < 4; ++k)
      into ? void(ws.q_prev[i].coeffs()[k] = Get(ca.q_prev[i][k], l))
           : Put(ca.q_prev[i][k], l, ws.q_prev[i].coeffs()[k]);
  }
  if (!lambda) return;
  for (int j = 0; j < m.num_joints(); ++j)
    for (int k = 0; k < 6; ++k)
      into ? void(ws.lambda[j][k] = Get(ca.lambda[j][k], l)) : Put(ca.lambda[j][k], l, ws.lambda[j][k]);
}

// Lane l's rotational inverse inertias (with the joints' tension) from the joint solve, into the
// scratch, for the stage form of the contact pass (stages::SolveJoints' dynamic path; the step's
// contact pass reads the arrays).
template <class V>
void GetInvInertia(const ChainModel& m, Scratch& ws, const CoreArrays<V>& ca, int l) {
  for (int i = 0; i < m.num_bodies(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) ws.inv_inertia_world[i](r, c) = lanes::Get(ca.inv_inertia[i][3 * r + c], l);
}

// The step's kernels on the arrays: the joint solve's core (engine/joint_core.h) and the per-body
// stages (engine/body_stages.h). Built for one chain (V = double) and for four lanes, each twice
// (the x86-64 baseline, SSE2, and AVX2, chosen once by the CPU: the same operations, so the same
// bits; tests/engine/solver_test.cpp compares them), each a function that inlines all it calls.
template <class V>
struct Kernels {
  void (*core)(const ChainModel& m, CoreArrays<V>& ca, double h, bool damped, int* failed_joint);
  void (*predict)(const ChainModel& m, CoreArrays<V>& ca, double h);
  void (*velocities)(const ChainModel& m, CoreArrays<V>& ca, double h);
  // unchecked[l]: lane l's state is for CheckState to look at (bodies::Unchecked).
  void (*unchecked)(const ChainModel& m, const CoreArrays<V>& ca, double max_speed, double max_distance,
                    bool* unchecked);
  // Stage 4 on lane `lane` (engine/contact_pass.h, ws.contact_groups scheduled): whether a contact
  // pushes.
  bool (*contacts)(const ChainModel& m, CoreArrays<V>& ca, int lane, Scratch& ws, double h, double max_push);
};

#define CABLEPATH_STEP_KERNELS(NAME, V, ATTRIBUTES)                                                                    \
  ATTRIBUTES void NAME##Core(const ChainModel& m, CoreArrays<V>& ca, double h, bool damped, int* failed) {             \
    core::SolveCore(m, ca, h, damped, failed);                                                                         \
  }                                                                                                                    \
  ATTRIBUTES void NAME##Predict(const ChainModel& m, CoreArrays<V>& ca, double h) { bodies::Predict(m, ca, h); }       \
  ATTRIBUTES void NAME##Velocities(const ChainModel& m, CoreArrays<V>& ca, double h) { bodies::Velocities(m, ca, h); } \
  ATTRIBUTES void NAME##Unchecked(const ChainModel& m, const CoreArrays<V>& ca, double max_speed, double max_distance, \
                                  bool* unchecked) {                                                                   \
    const auto mask = bodies::Unchecked(m, ca, max_speed, max_distance);                                               \
    for (int l = 0; l < lanes::kWidthOf<V>; ++l) unchecked[l] = lanes::Holds(mask, l);                                 \
  }                                                                                                                    \
  ATTRIBUTES bool NAME##Contacts(const ChainModel& m, CoreArrays<V>& ca, int lane, Scratch& ws, double h,              \
                                 double max_push) {                                                                    \
    return contacts::Pass(m, ca, lane, ws.contacts, ws.contact_lambda, ws.contact_groups, h, max_push);                \
  }                                                                                                                    \
  constexpr Kernels<V> NAME{NAME##Core, NAME##Predict, NAME##Velocities, NAME##Unchecked, NAME##Contacts};

CABLEPATH_STEP_KERNELS(kOneChain, double, __attribute__((flatten)) static)
CABLEPATH_STEP_KERNELS(kPackBaseline, lanes::Pack, __attribute__((flatten)) static)
#if defined(__GNUC__) && defined(__x86_64__)
CABLEPATH_STEP_KERNELS(kOneChainAvx2, double, __attribute__((flatten, target("avx2"))) static)
CABLEPATH_STEP_KERNELS(kPackAvx2, lanes::Pack, __attribute__((flatten, target("avx2"))) static)
#endif
#undef CABLEPATH_STEP_KERNELS

}  // namespace stages

namespace internal {

bool Avx2KernelsAvailable() {
#if defined(__GNUC__) && defined(__x86_64__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

namespace {
int forced_build = -1;  // tests only: -1 by the CPU, 0 baseline, 1 AVX2
}
void ForceKernelBuild(int which) { forced_build = which; }
bool UseAvx2Kernels() {
  static const bool cpu_avx2 = Avx2KernelsAvailable();  // asked once
  return forced_build < 0 ? cpu_avx2 : forced_build == 1;
}

// The build of the kernels this CPU runs, for one chain or for four lanes.
template <class V>
const stages::Kernels<V>& ChooseKernels() {
#if defined(__GNUC__) && defined(__x86_64__)
  const bool avx2 = UseAvx2Kernels();
  if constexpr (std::is_same_v<V, double>) {
    if (avx2) return stages::kOneChainAvx2;
    return stages::kOneChain;
  } else {
    if (avx2) return stages::kPackAvx2;
    return stages::kPackBaseline;
  }
#else
  if constexpr (std::is_same_v<V, double>) return stages::kOneChain;
  return stages::kPackBaseline;
#endif
}

}  // namespace internal

namespace stages {

void SolveJoints(const ChainModel& m, ChainState& s, Scratch& ws, double h, bool damped, const StaticTerms* statics) {
  if (statics != nullptr) {
    SolveJointsStatic(m, s, ws, h, StaticInputs{statics->external_move, statics->inv_mass, statics->dense});
    return;
  }
  PutState(m, s, ws.core, 0, false);
  MovePrev(m, ws, ws.core, 0, false, true);
  ws.core.tension_ready = false;
  int failed = -1;
  kOneChain.core(m, ws.core, h, damped, &failed);
  GetState(m, s, ws.core, 0, false);
  MovePrev(m, ws, ws.core, 0, true, true);
  if (!ws.contacts.empty()) GetInvInertia(m, ws, ws.core, 0);
  ws.factor_failed = failed;
}

// --- Stage 4: contacts, position-level non-penetration and Coulomb friction -----------------
// (Mueller et al. 2020, "Detailed rigid body simulation with extended position based dynamics",
// Sec. 3.5: normal correction with zero compliance, static friction clamped by mu lambda_n.)
bool SolveContacts(const ChainModel& m, ChainState& s, Scratch& ws, double h, double max_push) {
  bool pushing = false;
  for (size_t k = 0; k < ws.contacts.size(); ++k) {
    const ContactPlane& c = ws.contacts[k];
    ContactLambda& lam = ws.contact_lambda[k];
    const int i = c.body;
    // The joint solve's rotational inverse inertia (with the joints' tension): a body held taut
    // by its joints is pushed out rather than spun by a contact off its axis.
    const Mat3& iinv = ws.inv_inertia_world[i];
    const Vec3 r = s.q[i] * c.r_local;
    const Vec3 x = s.p[i] + r;
    const double depth = (x - c.point).dot(c.normal);
    if (depth >= 0.0 && lam.n == 0.0) continue;
    // Normal: push out to the plane; accumulated multiplier stays >= 0 (no adhesion).
    const Vec3 rn = r.cross(c.normal);
    const double w_n = m.inv_mass(i) + rn.dot(iinv * rn);
    // Push out by at most max_push per substep beyond what the obstacle's own approach needs
    // (a depenetration speed limit for initial overlaps; a moving link still pushes fully).
    const double push_limit = max_push + std::max(0.0, c.obstacle_velocity.dot(c.normal)) * h;
    double dl = -std::max(depth, -push_limit) / w_n;
    if (lam.n + dl < 0.0) dl = -lam.n;
    lam.n += dl;
    pushing = pushing || lam.n > 0.0;
    s.p[i] += m.inv_mass(i) * dl * c.normal;
    ApplyRotation(s.q[i], iinv * (rn * dl));
    if (c.friction <= 0.0 || lam.n <= 0.0) continue;
    // Friction: tangential slip of the contact point relative to the obstacle this substep.
    const Vec3 r2 = s.q[i] * c.r_local;
    const Vec3 x_prev = ws.p_prev[i] + ws.q_prev[i] * c.r_local;
    Vec3 slip = (s.p[i] + r2) - x_prev - h * c.obstacle_velocity;
    slip -= slip.dot(c.normal) * c.normal;
    const double slip_len = slip.norm();
    if (slip_len < 1e-15) continue;
    const Vec3 t = slip / slip_len;
    const Vec3 rt = r2.cross(t);
    const double w_t = m.inv_mass(i) + rt.dot(iinv * rt);
    double dlt = slip_len / w_t;
    // Kinetic: slide, the friction of the whole substep bounded by mu * normal. The iterations
    // share that bound (each alone allowed mu lambda_n again: `contact_iterations` passes braked a
    // sliding body that many times harder; Friction.InclineSticksBelowTanTheta...).
    const double limit = std::max(0.0, c.friction * lam.n - lam.t);
    if (dlt > limit) dlt = limit;
    lam.t += dlt;
    s.p[i] -= m.inv_mass(i) * dlt * t;
    ApplyRotation(s.q[i], -(iinv * (rt * dlt)));
  }
  return pushing;
}

// --- Stage 5: velocities from positions ----------------------------------------------------
void UpdateVelocities(const ChainModel& m, ChainState& s, const Scratch& ws, double h) {
  const double inv_h = 1.0 / h;
  for (int i = 0; i < m.num_bodies(); ++i) {
    s.v[i] = (s.p[i] - ws.p_prev[i]) * inv_h;
    s.w[i] = RotationDelta(s.q[i], ws.q_prev[i]) * inv_h;
  }
}

// --- Stage 6: finite and bounded -------------------------------------------------------------
void CheckState(const ChainModel& m, ChainState& s, const StepOptions& o) {
  for (int i = 0; i < m.num_bodies(); ++i) {
    const bool finite = s.p[i].allFinite() && s.q[i].coeffs().allFinite() && s.v[i].allFinite() && s.w[i].allFinite();
    if (!finite) {
      s.status = {SimCode::kNonFinite, s.step, i,
                  "non-finite state at step " + std::to_string(s.step) + ", body " + std::to_string(i)};
      return;
    }
    // Squared norms against squared bounds (no square root per body; the norms for the message).
    if (s.v[i].squaredNorm() > o.max_speed * o.max_speed || s.p[i].squaredNorm() > o.max_distance * o.max_distance) {
      std::ostringstream os;
      os << "diverged at step " << s.step << ", body " << i << ": speed " << s.v[i].norm() << " m/s, distance "
         << s.p[i].norm() << " m";
      s.status = {SimCode::kDiverged, s.step, i, os.str()};
      return;
    }
  }
}

}  // namespace stages

using namespace stages;

namespace {

// Planes on bodies the step cannot move are a source's error: named, not run.
void CheckContacts(const ChainModel& m, const std::vector<ContactPlane>& contacts) {
  for (size_t k = 0; k < contacts.size(); ++k) {
    const int b = contacts[k].body;
    if (b < 0 || b >= m.num_bodies() || m.kinematic(b)) {
      std::ostringstream os;
      os << "contact source: contact " << k << " is on body " << b << ", not a dynamic body of the model ("
         << m.num_bodies() << " bodies)";
      throw std::invalid_argument(os.str());
    }
  }
}

// One chain's progress through a step: StepLanes runs the stages for each lane as the step of
// one chain would, and the joint solves of all lanes at once.
struct Lane {
  ChainState* s = nullptr;
  Scratch* ws = nullptr;
  ContactSource* source = nullptr;
  StepResult* out = nullptr;
  bool running = false;  // status ok and not ended by a singular joint system
  // This substep: contact planes; a contact pushed; iterations allowed; joint solves done; the
  // first joint with a failed pivot; kSolve / kLastSolve / kSolved; the lane's arrays kept in
  // its state and scratch while other lanes solve.
  bool planes = false, pushed = false, kept = false;
  int iterations = 1, it = 0, singular = -1;
  enum { kSolve, kLastSolve, kSolved } phase = kSolved;
};

// The step of `n` chains of model m (n = 1 for V = double), each chain's stages in the fixed order
// of engine/solver.h. Through the step each running chain's state is lane l of the arrays `ca`
// (from its ChainState at the start, into it at the end); the per-body stages and the joint
// solve's core (`kernels`) run on all lanes at once, each lane's contact pass on its own lane of
// the arrays (engine/contact_pass.h). A chain's state goes to its ChainState only where a stage
// of its own reads it there: contact detection, a constant load's torque, a stop. Every lane's
// substep alternates joint solves with its contacts exactly as it would alone (while a contact
// pushes, `contact_iterations` passes and a last joint solve); a lane whose solves are done keeps its arrays in its state and scratch while the
// others go on. Lanes without a running chain compute on a copy of a running one's, never on a
// stopped chain's (perhaps non-finite) values.
template <class V>
void StepLanes(const ChainModel& m, const StepOptions& o, Lane* chains, int n, CoreArrays<V>& ca,
               const Kernels<V>& kernels) {
  constexpr int kWidth = lanes::kWidthOf<V>;
  const int nb = m.num_bodies();
  const int nj = m.num_joints();
  const double h = o.dt / o.substeps;
  int first = -1;  // a running lane, the source of the others' copies
  for (int l = 0; l < n; ++l) {
    Lane& ln = chains[l];
    if (ln.out != nullptr) {
      ln.out->joint_force.resize(nj, Vec6::Zero());
      ln.out->impulse.assign(nb, 0.0);
      ln.out->contacts.clear();
      ln.out->contact_impulse.clear();
    }
    ln.running = ln.s->status.ok();
    if (!ln.running) continue;
    for (int i = 0; i < nb; ++i) ln.ws->kin_start[i] = Pose{ln.s->p[i], ln.s->q[i]};
    ln.ws->substep_h = h;
    PutState(m, *ln.s, ca, l, true);
    if (first < 0) first = l;
  }
  auto copy_to_idle = [&](bool velocities) {
    for (int l = 0; l < kWidth; ++l)
      if (l != first && (l >= n || !chains[l].running)) CopyLane(m, ca, first, l, velocities);
  };
  if (first >= 0) copy_to_idle(true);
  // A constant load's torque needs the joints' tension of the chain's own state (Predict's):
  // such chains are predicted by the stage on their ChainState.
  bool load_torque = false;
  for (int i = 0; i < nb && !load_torque; ++i) load_torque = LoadTorque(m, i);
  for (int sub = 0; sub < o.substeps && first >= 0; ++sub) {
    const double frac = static_cast<double>(sub + 1) / o.substeps;
    if (!load_torque) kernels.predict(m, ca, h);
    for (int l = 0; l < n; ++l) {
      Lane& ln = chains[l];
      if (!ln.running) continue;
      ChainState& s = *ln.s;
      Scratch& ws = *ln.ws;
      if (load_torque) {
        GetState(m, s, ca, l, true);
        TensionStiffness(m, s, ws);
        Predict(m, s, ws, h, frac);
        PutState(m, s, ca, l, true);
        MovePrev(m, ws, ca, l, false, false);
      } else {
        // Prescribed poses: linear in position, slerp in orientation over the step (Predict's).
        for (int i = 0; i < nb; ++i) {
          if (!m.kinematic(i)) continue;
          const Pose& a = ws.kin_start[i];
          const Pose& b = s.kinematic_target[i];
          const Vec3 pk = a.p + frac * (b.p - a.p);
          const Quat qk = a.q.slerp(frac, b.q).normalized();
          for (int k = 0; k < 3; ++k) lanes::Put(ca.p[i][k], l, pk[k]);
          for (int k = 0; k < 4; ++k) lanes::Put(ca.q[i][k], l, qk.coeffs()[k]);
        }
      }
      ws.contacts.clear();
      if (ln.source != nullptr) {
        GetState(m, s, ca, l, true);  // the predicted state, velocities too (engine/contact.h)
        ln.source->Detect(m, s, ws.contacts);
        CheckContacts(m, ws.contacts);
      }
      ws.contact_lambda.assign(ws.contacts.size(), ContactLambda{});
      // Planes that no body reaches (speculative ones, within the margin) leave the substep a free one.
      ln.planes = !ws.contacts.empty();
      if (ln.planes) contacts::Schedule(ws.contacts, nb, ws.contact_groups, ws.contact_last);
      ln.iterations = ln.planes ? o.contact_iterations : o.iterations;
      ln.it = 0;
      ln.pushed = false;
      ln.kept = false;
      ln.singular = -1;
      ln.phase = Lane::kSolve;
    }
    for (int j = 0; j < nj; ++j) ca.lambda[j].fill(V{});
    // Joint solves, all lanes that need one at once, until every lane's are done. The first forms
    // the joints' tension from the poses at the substep's start; the others reuse it
    // (CoreArrays::tension_ready): a lane's inputs at the substep's start are the same in each.
    ca.tension_ready = false;
    for (;;) {
      int solver = -1;  // the first lane that solves this round
      bool solving[lanes::kLanes] = {};
      for (int l = 0; l < n; ++l) {
        const Lane& ln = chains[l];
        if (!ln.running || ln.phase == Lane::kSolved) continue;
        solving[l] = true;
        if (solver < 0) solver = l;
      }
      if (solver < 0) break;
      // A lane done with its solves keeps its arrays aside; it and every lane without a running
      // chain then compute on a copy of the first solving lane's inputs.
      for (int l = 0; l < kWidth; ++l) {
        if (solving[l]) continue;
        if (l < n && chains[l].running && !chains[l].kept) {
          GetState(m, *chains[l].s, ca, l, false);
          MovePrev(m, *chains[l].ws, ca, l, true, true);
          chains[l].kept = true;
        }
        CopyLane(m, ca, solver, l, false);
      }
      int failed[lanes::kLanes] = {-1, -1, -1, -1};
      kernels.core(m, ca, h, true, failed);
      for (int l = 0; l < n; ++l) {
        Lane& ln = chains[l];
        if (!solving[l]) continue;
        if (ln.singular < 0) ln.singular = failed[l];
        if (ln.phase == Lane::kLastSolve) {
          ln.phase = Lane::kSolved;
          continue;
        }
        // The contact pass on the lane's arrays, with the joint solve's rotational inverse
        // inertias (with the joints' tension).
        if (ln.planes) ln.pushed = kernels.contacts(m, ca, l, *ln.ws, h, o.max_depenetration_speed * h) || ln.pushed;
        const bool done = (!ln.pushed && ln.it + 1 >= o.iterations) || ln.it + 1 >= ln.iterations;
        ++ln.it;
        if (done) ln.phase = ln.pushed ? Lane::kLastSolve : Lane::kSolved;
      }
    }
    for (int l = 0; l < n; ++l) {
      Lane& ln = chains[l];
      if (!ln.running || !ln.kept) continue;
      PutState(m, *ln.s, ca, l, false);
      MovePrev(m, *ln.ws, ca, l, false, true);
      ln.kept = false;
    }
    // A singular joint system stops its chain, its velocities those of the prediction.
    bool stopped = false;
    for (int l = 0; l < n; ++l) {
      Lane& ln = chains[l];
      if (!ln.running || ln.singular < 0) continue;
      ChainState& s = *ln.s;
      GetState(m, s, ca, l, true);
      ln.running = false;
      stopped = true;
      CheckState(m, s, o);  // a non-finite state (the usual cause) is reported as such
      if (!s.status.ok()) continue;
      s.status = {SimCode::kSingular, s.step, ln.singular,
                  "singular joint system at step " + std::to_string(s.step) + ", joint " + std::to_string(ln.singular)};
    }
    if (stopped) {
      first = -1;
      for (int l = 0; l < n && first < 0; ++l)
        if (chains[l].running) first = l;
      if (first < 0) break;
      copy_to_idle(true);
    }
    kernels.velocities(m, ca, h);
    // Joint reactions (Eq. 1's force and torque) from the multipliers: f = lambda / h^2.
    const double inv_h2 = 1.0 / (h * h);
    for (int l = 0; l < n; ++l) {
      Lane& ln = chains[l];
      if (!ln.running || ln.out == nullptr) continue;
      StepResult& out = *ln.out;
      const Scratch& ws = *ln.ws;
      for (int j = 0; j < nj; ++j)
        for (int k = 0; k < 6; ++k) out.joint_force[j][k] = lanes::Get(ca.lambda[j][k], l) * inv_h2;
      for (size_t k = 0; k < ws.contacts.size(); ++k) out.impulse[ws.contacts[k].body] += ws.contact_lambda[k].n / h;
      if (sub + 1 == o.substeps) {
        out.contacts.assign(ws.contacts.begin(), ws.contacts.end());
        out.contact_impulse.resize(ws.contacts.size());
        for (size_t k = 0; k < ws.contacts.size(); ++k)
          out.contact_impulse[k] = ContactImpulse{ws.contact_lambda[k].n / h, ws.contact_lambda[k].t / h};
      }
    }
  }
  // Stage 6: the state back in each chain, checked where the arrays show a lane near a bound.
  bool unchecked[lanes::kLanes] = {};
  if (first >= 0) kernels.unchecked(m, ca, o.max_speed, o.max_distance, unchecked);  // else no lane runs
  for (int l = 0; l < n; ++l) {
    Lane& ln = chains[l];
    if (ln.running) {
      GetState(m, *ln.s, ca, l, true);
      ln.s->time += o.dt;
      if (unchecked[l]) CheckState(m, *ln.s, o);
      ++ln.s->step;
    }
    if (ln.out != nullptr) ln.out->status = ln.s->status;
  }
}

// The step of one chain, with its outputs written to `out` when given.
const SimStatus& StepImpl(const ChainModel& m, ChainState& s, const StepOptions& o, ChainWorkspace& work,
                          ContactSource* source, StepResult* out) {
  work.CheckMatch(m, s);
  o.Validate();
  Scratch& ws = internal::ScratchOf(work);
  Lane lane;
  lane.s = &s;
  lane.ws = &ws;
  lane.source = source;
  lane.out = out;
  StepLanes<double>(m, o, &lane, 1, ws.core, internal::ChooseKernels<double>());
  return s.status;
}

}  // namespace

namespace internal {

// Up to kLanes chains' scratch, and the core's arrays with one lane per chain.
struct BatchScratch {
  explicit BatchScratch(const ChainModel& model) : arrays(model.num_bodies(), model.num_joints()) {
    scratch.reserve(kBatchLanes);
    for (int l = 0; l < kBatchLanes; ++l) scratch.emplace_back(model);
  }
  std::vector<Scratch> scratch;  // one per lane
  CoreArrays<lanes::Pack> arrays;
};

}  // namespace internal

BatchWorkspace::BatchWorkspace() = default;
BatchWorkspace::BatchWorkspace(const ChainModel& model)
    : scratch_(std::make_unique<internal::BatchScratch>(model)), model_id_(model.id()) {}
BatchWorkspace::~BatchWorkspace() = default;
BatchWorkspace::BatchWorkspace(BatchWorkspace&&) noexcept = default;
BatchWorkspace& BatchWorkspace::operator=(BatchWorkspace&&) noexcept = default;

const SimStatus& Step(const ChainModel& m, ChainState& s, const StepOptions& o, ChainWorkspace& ws,
                      ContactSource* source) {
  return StepImpl(m, s, o, ws, source, nullptr);
}

const SimStatus& Step(const ChainModel& m, ChainState& s, const StepOptions& o, ChainWorkspace& ws, StepResult& result,
                      ContactSource* source) {
  return StepImpl(m, s, o, ws, source, &result);
}

void StepBatch(const ChainModel& m, std::span<ChainState* const> states, const StepOptions& o, BatchWorkspace& work,
               std::span<ContactSource* const> sources, std::span<StepResult* const> results) {
  const int n = static_cast<int>(states.size());
  auto fail = [](const std::string& what) { throw std::invalid_argument("StepBatch: " + what); };
  if (n < 1 || n > kBatchLanes)
    fail(std::to_string(n) + " states (1 to " + std::to_string(kBatchLanes) + " per batch)");
  if (!sources.empty() && static_cast<int>(sources.size()) != n)
    fail(std::to_string(sources.size()) + " contact sources for " + std::to_string(n) + " states (none or one each)");
  if (!results.empty() && static_cast<int>(results.size()) != n)
    fail(std::to_string(results.size()) + " results for " + std::to_string(n) + " states (none or one each)");
  if (!work.scratch_) fail("workspace built for no model (default-constructed or moved from)");
  if (const std::string e = ModelMismatch(work.model_id_, m); !e.empty()) fail("workspace " + e);
  o.Validate();
  internal::BatchScratch& bs = *work.scratch_;
  Lane chains[kBatchLanes];
  for (int l = 0; l < n; ++l) {
    if (states[l] == nullptr) fail("state " + std::to_string(l) + " is null");
    for (int k = 0; k < l; ++k) {
      if (states[k] == states[l]) fail("states " + std::to_string(k) + " and " + std::to_string(l) + " are the same");
      if (!results.empty() && results[l] != nullptr && results[k] == results[l])
        fail("results " + std::to_string(k) + " and " + std::to_string(l) + " are the same");
    }
    if (const std::string e = StateMismatch(m, *states[l]); !e.empty()) fail("state " + std::to_string(l) + ": " + e);
    chains[l].s = states[l];
    chains[l].ws = &bs.scratch[l];
    chains[l].source = sources.empty() ? nullptr : sources[l];
    chains[l].out = results.empty() ? nullptr : results[l];
  }
  // One chain to step: the one-chain kernels take a third less time than four lanes with one
  // busy, and give the same bits (each lane is its chain stepped alone).
  int running = 0;
  for (int l = 0; l < n; ++l) running += states[l]->status.ok();
  if (running <= 1) {
    for (int l = 0; l < n; ++l)
      StepLanes<double>(m, o, &chains[l], 1, chains[l].ws->core, internal::ChooseKernels<double>());
    return;
  }
  StepLanes<lanes::Pack>(m, o, chains, n, bs.arrays, internal::ChooseKernels<lanes::Pack>());
}

}  // namespace cablepath
