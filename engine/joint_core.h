// cablepath engine (internal): the core of the dynamic joint solve (stage 3, engine/stages.h),
// written once over a value type V (engine/lanes.h): V = double steps one chain (Step), V = Pack
// steps up to four chains of one model at once, one per lane (StepBatch). The same operations in
// the same order on every lane: a chain's lane of a batch is bit for bit the chain stepped alone.
//
// The linearised XPBD solve of all joint rows at once (Macklin et al. 2016; direct, as Deul et
// al. 2018): (J W J^T + alpha~') dlambda = rhs, block tridiagonal along the chain (6x6 blocks),
// factorised by block Cholesky in one forward sweep and solved back (engine/solver.cpp has the
// Eigen form of the same blocks for the static solve). Its parts:
//   Tension, Bodies   per body, the joints' tension h^2 K from the poses at the substep's start
//                     (formed by the substep's first solve, reused by the others), the rotation,
//                     (I_w + h^2 K)^-1 and the motion this substep;
//   Rows              per joint, C(x) and the Jacobian blocks;
//   AssembleJoint     D_j, r_j and the coupling E_j of joint j from its Jacobian blocks
//                     (J_a = [[-rt, ba], [0, -g]], J_b = [[rt, bb], [0, g]], W = diag(w I, I_w^-1)):
//                       TL = ba Ia ba^T + bb Ib bb^T + (wa + wb) I,  BL = g (Ib bb^T - Ia ba^T),
//                       BR = g (Ia + Ib) g^T,  E_j = J_{j,b} W_{j+1} J_{j+1,a}^T;
//   FactorJoint       L_j L_j^T = D_j - Y_{j-1}^T Y_{j-1}, z_j = L_j^-1 (r_j - Y_{j-1}^T z_{j-1}),
//                     Y_j = L_j^-1 E_j;
//   BackSubstitute    dlambda_j = L_j^-T (z_j - Y_j dlambda_{j+1}), from the last joint back,
//                     and lambda_j += dlambda_j;
//   Corrections       dx_i = W_i (J_{i-1,b}^T dl_{i-1} + J_{i,a}^T dl_i) on every free body.
// Inputs and outputs are flat arrays of V (CoreArrays), filled and read lane by lane by the step.
//
// One chain alone (V = double) of at least ten joints may take its inner joints in four runs side by
// side, one per lane of a Pack (JointRuns): the per-body and per-joint stages (tension, bodies,
// rows, assembly, corrections) run four bodies or joints at a time with the lanes' own constants
// (RunsModel), and only the forward sweep of FactorJoint and the back substitution, sequential
// along the chain, go joint by joint (their Schur updates and forward solves four and two entries
// at a time: namespace `one` below). Each entry takes the same operations in the same order as
// the joint-by-joint loops, so the bits are the same (tests/engine/joint_core_test.cpp). The runs
// need world rows (equal x, y, z springs) at every joint but the first, free inner bodies, and
// every rest rotation but the first joint's the identity or none (RunsApply); any other chain
// goes joint by joint.
// Not installed: not part of the API.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>

#include "engine/chain.h"
#include "engine/lanes.h"
#include "engine/math.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // engine/lanes.h: every Pack helper is always inlined

namespace cablepath::internal {

// 3x3 blocks row-major (element (r, c) at 3 r + c), 6-vectors as (translation, rotation).
template <class V>
using Blk3 = std::array<V, 9>;
template <class V>
using Col6 = std::array<V, 6>;

// A joint's Jacobian blocks (engine/scratch.h's JointRows, row-major).
template <class V>
struct RowsOf {
  Blk3<V> rt, ba, bb, g;
};

// Each element a whole number of Packs (sizeof 32): on Aligned32's boundaries, every Pack is
// 32-byte aligned.
template <class T>
using Array = std::vector<T, lanes::Aligned32<T>>;

// One chain's inner joints four at a time (below), and its factory (null where the chain is too
// short to take them).
struct JointRuns;
inline std::unique_ptr<JointRuns> MakeRuns(int nj);

// The core's flat arrays, sized once for a model.
template <class V>
struct CoreArrays {
  CoreArrays() = default;
  CoreArrays(int nb, int nj)
      : p(nb),
        p_prev(nb),
        q(nb),
        q_prev(nb),
        v(nb),
        w(nb),
        tension(nb),
        rot(nb),
        inv_inertia(nb),
        delta(nb),
        dx(nb),
        rows(nj),
        constraint(nj),
        lambda(nj),
        y_mat(nj),
        l(nj),
        inv_diag(nj),
        y(nj),
        dlambda(nj) {
    // Unit quaternions, so that a lane never filled holds a valid pose.
    for (auto* qs : {&q, &q_prev})
      for (std::array<V, 4>& x : *qs) x = {V{}, V{}, V{}, lanes::Splat<V>(1.0)};
    if constexpr (std::is_same_v<V, double>) runs = MakeRuns(nj);
  }
  // In, per body: pose (p; q as x, y, z, w), pose at the substep's start. Then the joints'
  // tension h^2 K (kg m^2, world; zero where none), from the poses at the substep's start.
  Array<std::array<V, 3>> p, p_prev;
  Array<std::array<V, 4>> q, q_prev;
  // Per body, the step's (engine/body_stages.h; the core neither reads nor writes them):
  // velocity, angular velocity (world).
  Array<std::array<V, 3>> v, w;
  Array<Blk3<V>> tension;
  // Whether `tension` is that of p_prev, q_prev as they are: the step clears it at each substep's
  // start, and the solves that follow in the substep (iterations, or while a contact pushes)
  // reuse the tension the first formed, the poses at the substep's start being the same.
  bool tension_ready = false;
  // Per body: rotation matrix, rotational inverse inertia (I_w + h^2 K)^-1 (world; zero for
  // kinematic bodies), motion this substep (dp, rotation vector); out: the pose moved by dx.
  Array<Blk3<V>> rot, inv_inertia;
  Array<Col6<V>> delta, dx;
  // Per joint: Jacobian blocks and C(x); in: the multipliers so far this substep, out: with dlambda
  // added.
  Array<RowsOf<V>> rows;
  Array<Col6<V>> constraint, lambda;
  // The factorisation, per joint: Y_j row-major, L_j packed by rows (i (i + 1) / 2 + k), 1 / L_ii,
  // the forward-solved right-hand side; out: dlambda.
  Array<std::array<V, 36>> y_mat;
  Array<std::array<V, 21>> l;
  Array<Col6<V>> inv_diag, y, dlambda;
  // One chain's inner joints in four runs (V = double; null for a batch, or a short chain). Where
  // a chain takes them, its inner bodies' tension, rot and delta and its inner joints' rows and
  // constraint are formed in the runs only (here they are stale); every other array above is
  // formed here as without them.
  std::unique_ptr<JointRuns> runs;
};

// One chain's joint solve four joints at a time (SolveCore with V = double): the chain's inner
// joints 1 .. nj - 2 in four runs side by side, one per lane of a Pack. Element e of lane l is
// joint first[l] + e, between bodies first[l] + e and first[l] + e + 1 (element e + 1). A run's
// last element (`count`) is the next run's first joint, for E_j and the corrections of the body
// they share; a lane's spare elements past the chain's end repeat its last joint and body
// (computed, never read). The arrays: each run's bodies (count + 2) and joints (count + 1), with
// the chain's poses, poses at the substep's start and multipliers gathered (the tension formed
// there, TensionRuns); then D_j's lower triangle (s) and r_j (z) of each joint.
struct JointRuns {
  using Pack = lanes::Pack;
  explicit JointRuns(int nj);
  int count = 0;  // elements per lane
  int first[lanes::kLanes] = {};
  int last_joint = 0, last_body = 0;
  int Joint(int l, int e) const { return first[l] + e < last_joint ? first[l] + e : last_joint; }
  int Body(int l, int e) const { return first[l] + e < last_body ? first[l] + e : last_body; }
  // The model's constants lane by lane, formed once for the model they serve (Bind; a copy of a
  // model is the same model): whether its chain takes the runs (RunsApply), the inverse masses and
  // inertias (count + 2), the anchors, compliances, damping and rest rotations (count + 1). A
  // spare element's guide takes a unit inverse inertia, so that nothing computed for it divides
  // by zero.
  void Bind(const ChainModel& m);
  bool bound = false;
  uint64_t model_id = 0;
  bool applies = false, rest_identity_all = true;
  Array<Pack> inv_mass;
  Array<std::array<Pack, 3>> inv_inertia, anchor_a, anchor_b;
  Array<Col6<Pack>> compliance, damping;
  Array<std::array<Pack, 4>> rest_conj;
  // The runs' arrays, their joints' pulls at the substep's start (arms on a and b, F_b; count + 1),
  // and each inner joint's D_j (lower triangle) and r_j.
  CoreArrays<Pack> a;
  Array<std::array<Pack, 3>> pull_arm_a, pull_arm_b, pull_f;
  Array<std::array<Pack, 21>> s;
  Array<Col6<Pack>> z;
};

// Runs of at least two joints per lane: a shorter chain solves joint by joint.
inline std::unique_ptr<JointRuns> MakeRuns(int nj) {
  if (nj - 2 < 2 * lanes::kLanes) return nullptr;
  return std::make_unique<JointRuns>(nj);
}

inline JointRuns::JointRuns(int nj)
    : count((nj - 2 + lanes::kLanes - 1) / lanes::kLanes),
      last_joint(nj - 1),
      last_body(nj),
      inv_mass(count + 2),
      inv_inertia(count + 2),
      anchor_a(count + 1),
      anchor_b(count + 1),
      compliance(count + 1),
      damping(count + 1),
      rest_conj(count + 1),
      a(count + 2, count + 1),
      pull_arm_a(count + 1),
      pull_arm_b(count + 1),
      pull_f(count + 1),
      s(count),
      z(count) {
  for (int l = 0; l < lanes::kLanes; ++l) first[l] = 1 + l * count;
}

namespace core {

using lanes::Holds;
using lanes::Positive;
using lanes::Select;
using lanes::Sqrt;

inline constexpr int Tri(int i, int k) { return i * (i + 1) / 2 + k; }

// a0 b0 + a1 b1 + a2 b2, left to right; kSkip: the term `skip` is known to be a zero product
// (a skew-symmetric matrix's diagonal) and left out, which changes no value (x + 0 = x).
template <bool kSkip, class V>
CABLEPATH_LANE_INLINE V Dot3(const V& a0, const V& a1, const V& a2, const V& b0, const V& b1, const V& b2, int skip) {
  if constexpr (kSkip) {
    if (skip == 0) return a1 * b1 + a2 * b2;
    if (skip == 1) return a0 * b0 + a2 * b2;
    return a0 * b0 + a1 * b1;
  }
  return (a0 * b0 + a1 * b1) + a2 * b2;
}
// The lever blocks ba, bb of a joint with world rows are skew-symmetric ([arm]x): kSkew marks
// that matrix argument, whose zero diagonal the products skip.
// out = A B (kSkew: A).
template <bool kSkew = false, class V>
CABLEPATH_LANE_INLINE void Mul(const Blk3<V>& a, const Blk3<V>& b, Blk3<V>& out) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out[3 * r + c] = Dot3<kSkew>(a[3 * r], a[3 * r + 1], a[3 * r + 2], b[c], b[3 + c], b[6 + c], r);
}
// Row r of A dotted with row c of B: (A B^T)_rc (kSkew: B).
template <bool kSkew = false, class V>
CABLEPATH_LANE_INLINE V RowDot(const Blk3<V>& a, int r, const Blk3<V>& b, int c) {
  return Dot3<kSkew>(a[3 * r], a[3 * r + 1], a[3 * r + 2], b[3 * c], b[3 * c + 1], b[3 * c + 2], c);
}
// out[0..2] = A x (kSkew: A).
template <bool kSkew = false, class V>
CABLEPATH_LANE_INLINE void MulVec(const Blk3<V>& a, const V* x, V* out) {
  for (int r = 0; r < 3; ++r) out[r] = Dot3<kSkew>(a[3 * r], a[3 * r + 1], a[3 * r + 2], x[0], x[1], x[2], r);
}
// out[0..2] += A^T x (sign -1: -=; kSkew: A).
template <bool kSkew = false, class V>
CABLEPATH_LANE_INLINE void AddMulTVec(const Blk3<V>& a, const V* x, V* out, double sign) {
  for (int c = 0; c < 3; ++c) {
    const V t = Dot3<kSkew>(a[c], a[3 + c], a[6 + c], x[0], x[1], x[2], c);
    out[c] = sign > 0.0 ? out[c] + t : out[c] - t;
  }
}

// Quaternions as (x, y, z, w): a b.
template <class V>
CABLEPATH_LANE_INLINE std::array<V, 4> QuatMul(const std::array<V, 4>& a, const std::array<V, 4>& b) {
  return {a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1], a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3], a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}
template <class V>
CABLEPATH_LANE_INLINE std::array<V, 4> Conj(const std::array<V, 4>& a) {
  return {-a[0], -a[1], -a[2], a[3]};
}
// The rotation matrix of a unit quaternion.
template <class V>
CABLEPATH_LANE_INLINE void RotationOf(const std::array<V, 4>& q, Blk3<V>& r) {
  const V x = q[0], y = q[1], z = q[2], w = q[3];
  const V tx = 2.0 * x, ty = 2.0 * y, tz = 2.0 * z;
  const V twx = tx * w, twy = ty * w, twz = tz * w;
  const V txx = tx * x, txy = ty * x, txz = tz * x;
  const V tyy = ty * y, tyz = tz * y, tzz = tz * z;
  r = {1.0 - (tyy + tzz), txy - twz, txz + twy, txy + twz,        1.0 - (txx + tzz),
       tyz - twx,         txz - twy, tyz + twx, 1.0 - (txx + tyy)};
}
// The short-way sign: q or -q, whichever has w >= 0.
template <class V>
CABLEPATH_LANE_INLINE std::array<V, 4> ShortWay(const std::array<V, 4>& q) {
  const auto neg = Positive(-q[3]);
  return {Select(neg, -q[0], q[0]), Select(neg, -q[1], q[1]), Select(neg, -q[2], q[2]), Select(neg, -q[3], q[3])};
}
template <class V>
CABLEPATH_LANE_INLINE void Skew(const V* a, Blk3<V>& s, double sign) {
  const V z{};
  const V x = sign * a[0], y = sign * a[1], w = sign * a[2];
  s = {z, -w, y, w, z, -x, -y, x, z};
}

// The joints' tension as a rotational stiffness per body, h^2 K (engine/solver.cpp's
// TensionStiffness, from the same state: the poses at the substep's start). For each joint with
// equal x, y, z springs, its spring force on b, F = -((x_b - x_a)) / alpha_x, acts at the arm a
// of each free body; under tension (t = F . a > 0) it adds K = t (I - a a^T / |a|^2).
template <class M, class V>
CABLEPATH_LANE_INLINE void AddTension(const M& m, CoreArrays<V>& ca, int i, const V* arm, const V* f) {
  if (m.kinematic(i)) return;
  const V t = (f[0] * arm[0] + f[1] * arm[1]) + f[2] * arm[2];
  const V n2 = (arm[0] * arm[0] + arm[1] * arm[1]) + arm[2] * arm[2];
  const auto pulls = Positive(t);
  const V tt = Select(pulls, t, V{});
  // Pulling implies a non-zero arm; elsewhere divide by 1, not by a zero arm's 0 (no NaN formed).
  const V coef = Select(pulls, t / Select(pulls, n2, lanes::Splat<V>(1.0)), V{});
  Blk3<V>& k = ca.tension[i];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const V aa = coef * (arm[r] * arm[c]);
      k[3 * r + c] = r == c ? (k[3 * r + c] + tt) - aa : k[3 * r + c] - aa;
    }
}

// Joint j's spring pull on body b at the substep's start (rot: the rotations then): its arms on
// a and b and F_b (F_a = -F_b).
template <class M, class V>
CABLEPATH_LANE_INLINE void JointPull(const M& m, const CoreArrays<V>& ca, int j, V* arm_a, V* arm_b, V* f_b) {
  using C = std::decay_t<decltype(m.inv_mass(0))>;
  const int a = j, b = j + 1;
  const Blk3<V>& ra = ca.rot[a];
  const Blk3<V>& rb = ca.rot[b];
  const auto& an_a = m.anchor_a(j);
  const auto& an_b = m.anchor_b(j);
  const C inv_alpha = 1.0 / m.compliance(j)[0];
  for (int k = 0; k < 3; ++k) {
    arm_a[k] = (ra[3 * k] * an_a[0] + ra[3 * k + 1] * an_a[1]) + ra[3 * k + 2] * an_a[2];
    arm_b[k] = (rb[3 * k] * an_b[0] + rb[3 * k + 1] * an_b[1]) + rb[3 * k + 2] * an_b[2];
    f_b[k] = -(((ca.p_prev[b][k] + arm_b[k]) - (ca.p_prev[a][k] + arm_a[k])) * inv_alpha);
  }
}
// The pull of joint j added to its two bodies, b then a (each body: its joint before, then after).
template <class M, class V>
CABLEPATH_LANE_INLINE void AddJointPull(const M& m, CoreArrays<V>& ca, int j) {
  if (!m.isotropic_translation(j)) return;
  V arm_a[3], arm_b[3], f_b[3], f_a[3];
  JointPull(m, ca, j, arm_a, arm_b, f_b);
  for (int k = 0; k < 3; ++k) f_a[k] = -f_b[k];
  AddTension(m, ca, j + 1, arm_b, f_b);
  AddTension(m, ca, j, arm_a, f_a);
}

// Each body's rotation at the substep's start is formed once, into `rot` (which Body then
// fills with the rotation now).
template <class V>
CABLEPATH_LANE_INLINE void Tension(const ChainModel& m, CoreArrays<V>& ca, double h2) {
  const int nb = m.num_bodies();
  for (int i = 0; i < nb; ++i) {
    ca.tension[i].fill(V{});
    RotationOf(ca.q_prev[i], ca.rot[i]);
  }
  for (int j = 0; j < m.num_joints(); ++j) AddJointPull(m, ca, j);
  for (int i = 0; i < nb; ++i)
    for (int k = 0; k < 9; ++k) ca.tension[i][k] = h2 * ca.tension[i][k];
}

// Per body: rotation, rotational inverse inertia (I_w + h^2 K)^-1 with I_w = R diag(I) R^T (the
// joints' tension in the rotational inertia, docs/MODEL.md), motion this substep
// (p - p_prev, 2 vec(q q_prev^*) the short way). M: a ChainModel, or one chain's runs (RunsModel,
// whose constants differ by lane: C a Pack there).
template <class M, class V>
CABLEPATH_LANE_INLINE void Body(const M& m, CoreArrays<V>& ca, int i) {
  using C = std::decay_t<decltype(m.inv_mass(0))>;
  Blk3<V>& r = ca.rot[i];
  RotationOf(ca.q[i], r);
  Col6<V>& d = ca.delta[i];
  for (int k = 0; k < 3; ++k) d[k] = ca.p[i][k] - ca.p_prev[i][k];
  const std::array<V, 4> dq = ShortWay(QuatMul(ca.q[i], Conj(ca.q_prev[i])));
  for (int k = 0; k < 3; ++k) d[3 + k] = 2.0 * dq[k];
  Blk3<V>& inv = ca.inv_inertia[i];
  if (m.kinematic(i)) {
    inv.fill(V{});
    return;
  }
  const auto& inv_i = m.inv_inertia(i);
  const C i0 = 1.0 / inv_i[0], i1 = 1.0 / inv_i[1], i2 = 1.0 / inv_i[2];
  // A = R diag(I) R^T + h^2 K (symmetric), then its inverse by cofactors.
  V a[3][3];
  for (int rr = 0; rr < 3; ++rr)
    for (int c = rr; c < 3; ++c) {
      a[rr][c] = ((r[3 * rr] * i0) * r[3 * c] + (r[3 * rr + 1] * i1) * r[3 * c + 1]) +
                 (r[3 * rr + 2] * i2) * r[3 * c + 2];
      a[rr][c] = a[rr][c] + ca.tension[i][3 * rr + c];
      a[c][rr] = a[rr][c];
    }
  const V c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
  const V c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
  const V c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
  const V c11 = a[0][0] * a[2][2] - a[0][2] * a[2][0];
  const V c12 = a[0][1] * a[2][0] - a[0][0] * a[2][1];
  const V c22 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
  const V inv_det = 1.0 / ((a[0][0] * c00 + a[0][1] * c01) + a[0][2] * c02);
  inv = {c00 * inv_det, c01 * inv_det, c02 * inv_det, c01 * inv_det, c11 * inv_det,
         c12 * inv_det, c02 * inv_det, c12 * inv_det, c22 * inv_det};
}

// A joint's (q_rest)^* and its rotation matrix, as values of V: a ChainModel's splat, or a
// runs' constants lane by lane (RunsModel).
template <class V, class M>
CABLEPATH_LANE_INLINE std::array<V, 4> RestConj(const M& m, int j) {
  if constexpr (std::is_same_v<M, ChainModel>) {
    const Quat& rc = m.rest_rotation_conj(j);
    return {lanes::Splat<V>(rc.x()), lanes::Splat<V>(rc.y()), lanes::Splat<V>(rc.z()), lanes::Splat<V>(rc.w())};
  } else {
    return m.RestConj(j);
  }
}
template <class M, class V>
CABLEPATH_LANE_INLINE void RestMatrix(const M& m, int j, Blk3<V>& out) {
  if constexpr (std::is_same_v<M, ChainModel>) {
    const Mat3 rr_c = m.rest_rotation_conj(j).toRotationMatrix();
    for (int k = 0; k < 9; ++k) out[k] = lanes::Splat<V>(rr_c(k / 3, k % 3));
  } else {
    m.RestMatrix(j, out);
  }
}

// Per joint: Eq. 1's relative configuration C_pos = R_a^T (x_b - x_a) (world rows, x_b - x_a, where
// the joint's x, y, z springs are equal), C_rot = 2 vec(q_rest^* q_a^* q_b) (short way), and its
// Jacobian blocks (columns dp, dtheta in the world frame): rt = R_a^T (I for world rows),
// ba = rt [x_b - p_a]x (world rows: [arm_a]x), bb = -rt [arm_b]x, g = (w I - [v]x) R_rest^T R_a^T
// with (v, w) = q_rel (d(2 vec q)/d(left perturbation in the rest frame), exact for this measure).
template <class M, class V>
CABLEPATH_LANE_INLINE void Row(const M& m, CoreArrays<V>& ca, int j) {
  const int a = j, b = j + 1;
  const Blk3<V>& ra = ca.rot[a];
  const Blk3<V>& rb = ca.rot[b];
  const auto& an_a = m.anchor_a(j);
  const auto& an_b = m.anchor_b(j);
  V arm_a[3], arm_b[3], xb_pa[3], d[3];
  for (int k = 0; k < 3; ++k) {
    arm_a[k] = (ra[3 * k] * an_a[0] + ra[3 * k + 1] * an_a[1]) + ra[3 * k + 2] * an_a[2];
    arm_b[k] = (rb[3 * k] * an_b[0] + rb[3 * k + 1] * an_b[1]) + rb[3 * k + 2] * an_b[2];
    xb_pa[k] = (ca.p[b][k] + arm_b[k]) - ca.p[a][k];
    d[k] = xb_pa[k] - arm_a[k];
  }
  const std::array<V, 4> rest = RestConj<V>(m, j);
  const std::array<V, 4> qrel = ShortWay(QuatMul(QuatMul(rest, Conj(ca.q[a])), ca.q[b]));
  Col6<V>& c = ca.constraint[j];
  for (int k = 0; k < 3; ++k) c[3 + k] = 2.0 * qrel[k];
  RowsOf<V>& r = ca.rows[j];
  Blk3<V> rat;
  for (int rr = 0; rr < 3; ++rr)
    for (int cc = 0; cc < 3; ++cc) rat[3 * rr + cc] = ra[3 * cc + rr];
  if (m.isotropic_translation(j)) {
    for (int k = 0; k < 3; ++k) c[k] = d[k];
    r.rt = {lanes::Splat<V>(1.0), V{}, V{}, V{}, lanes::Splat<V>(1.0), V{}, V{}, V{}, lanes::Splat<V>(1.0)};
    Skew(arm_a, r.ba, 1.0);
    Skew(arm_b, r.bb, -1.0);
  } else {
    MulVec(rat, d, &c[0]);
    r.rt = rat;
    Blk3<V> s;
    Skew(xb_pa, s, 1.0);
    Mul(rat, s, r.ba);
    Skew(arm_b, s, -1.0);
    Mul(rat, s, r.bb);
  }
  Blk3<V> g;
  Skew(&qrel[0], g, -1.0);
  for (int k = 0; k < 3; ++k) g[4 * k] = g[4 * k] + qrel[3];
  if (m.rest_identity(j)) {
    Mul(g, rat, r.g);
  } else {
    Blk3<V> rest_rat, rest_m;
    RestMatrix(m, j, rest_m);
    Mul(rest_m, rat, rest_rat);
    Mul(g, rest_rat, r.g);
  }
}

// AssembleJoint: the lower triangle of D_j into s, r_j into z; E_j into the arrays' y_mat[j] when
// joint j + 1 exists and shares a free body with it (dynamic step: damping on when `damped`).
// M, A: a ChainModel and its CoreArrays, or one chain's runs (RunsModel, JointRuns), whose
// masses, compliances and damping differ by lane (C: Pack there, double for a ChainModel).
template <class V, class M, class A>
CABLEPATH_LANE_INLINE void AssembleJoint(const M& m, A& ca, int j, double h, bool damped, V (&s)[6][6], V (&z)[6]) {
  using C = std::decay_t<decltype(m.inv_mass(0))>;
  const int nj = m.num_joints();
  const int a = j, b = j + 1;
  const RowsOf<V>& r = ca.rows[j];
  const bool dyn_a = !m.kinematic(a), dyn_b = !m.kinematic(b);
  const bool world_rows = m.isotropic_translation(j);
  // ba Ia, bb Ib, 0 + Ia + Ib (zero for a kinematic body). Zeroed only where a body is kinematic
  // (a guide: a chain's ends, and inside a whole cable): a whole block zeroed for every joint
  // took a string store each.
  Blk3<V> xa, xb, inv_i;
  C w{};  // wa + wb
  if (dyn_a) {
    world_rows ? Mul<true>(r.ba, ca.inv_inertia[a], xa) : Mul(r.ba, ca.inv_inertia[a], xa);
    for (int k = 0; k < 9; ++k) inv_i[k] = V{} + ca.inv_inertia[a][k];
    w += m.inv_mass(a);
  } else {
    xa.fill(V{});
    inv_i.fill(V{});
  }
  if (dyn_b) {
    world_rows ? Mul<true>(r.bb, ca.inv_inertia[b], xb) : Mul(r.bb, ca.inv_inertia[b], xb);
    for (int k = 0; k < 9; ++k) inv_i[k] = inv_i[k] + ca.inv_inertia[b][k];
    w += m.inv_mass(b);
  } else {
    xb.fill(V{});
  }
  // TL = (wa + wb) I + ba Ia ba^T + bb Ib bb^T (rt (wa + wb) rt^T = (wa + wb) I: rt is a rotation).
  for (int c = 0; c < 3; ++c)
    for (int rr = c; rr < 3; ++rr) {
      const V t = world_rows ? RowDot<true>(xa, rr, r.ba, c) + RowDot<true>(xb, rr, r.bb, c)
                             : RowDot(xa, rr, r.ba, c) + RowDot(xb, rr, r.bb, c);
      s[rr][c] = rr == c ? t + w : t;
    }
  // BL = g (xb - xa)^T; BR = g (Ia + Ib) g^T.
  Blk3<V> diff, gi;
  for (int k = 0; k < 9; ++k) diff[k] = xb[k] - xa[k];
  Mul(r.g, inv_i, gi);
  for (int rr = 0; rr < 3; ++rr)
    for (int c = 0; c < 3; ++c) {
      s[rr + 3][c] = RowDot(r.g, rr, diff, c);
      if (c <= rr) s[rr + 3][c + 3] = RowDot(gi, rr, r.g, c);
    }
  // Compliance and damping rows (Macklin et al. 2016, Eqs. 18 and 26), scaled by (1 + gamma)^-1
  // to keep the matrix symmetric: alpha~ = alpha / h^2, gamma = alpha~ zeta h = alpha zeta / h.
  const auto& alpha = m.compliance(j);
  const auto& zeta = m.damping(j);
  const double inv_h2 = 1.0 / (h * h);
  C alpha_t[6], gamma[6], scale[6];
  for (int k = 0; k < 6; ++k) {
    alpha_t[k] = alpha[k] * inv_h2;
    gamma[k] = damped ? C(alpha[k] * zeta[k] / h) : C{};
    scale[k] = 1.0 / (1.0 + gamma[k]);
    s[k][k] = s[k][k] + alpha_t[k] * scale[k];
  }
  // J dx: the relative motion this substep (kinematic bodies included), for Eq. 1's damping term.
  const Col6<V>& da = ca.delta[a];
  const Col6<V>& db = ca.delta[b];
  V dp[3] = {db[0] - da[0], db[1] - da[1], db[2] - da[2]};
  V drot[3] = {db[3] - da[3], db[4] - da[4], db[5] - da[5]};
  V jdx[6], t1[3], t2[3];
  if (world_rows) {
    jdx[0] = dp[0], jdx[1] = dp[1], jdx[2] = dp[2];
  } else {
    MulVec(r.rt, dp, jdx);
  }
  if (world_rows) {
    MulVec<true>(r.ba, &da[3], t1);
    MulVec<true>(r.bb, &db[3], t2);
  } else {
    MulVec(r.ba, &da[3], t1);
    MulVec(r.bb, &db[3], t2);
  }
  for (int k = 0; k < 3; ++k) jdx[k] = (jdx[k] + t1[k]) + t2[k];
  MulVec(r.g, drot, jdx + 3);
  const Col6<V>& cj = ca.constraint[j];
  const Col6<V>& lj = ca.lambda[j];
  for (int k = 0; k < 6; ++k) z[k] = ((-cj[k] - alpha_t[k] * lj[k]) - gamma[k] * jdx[k]) * scale[k];
  if (j + 1 == nj || !dyn_b) return;
  // E_j = J_{j,b} W_{j+1} J_{j+1,a}^T:
  //   TL = -wb rt rt1^T + xb ba1^T, TR = -xb g1^T, BL = g Ib ba1^T, BR = -g Ib g1^T.
  const RowsOf<V>& r1 = ca.rows[j + 1];
  const C wb = m.inv_mass(b);
  Blk3<V> gw;
  Mul(r.g, ca.inv_inertia[b], gw);
  const bool world1 = m.isotropic_translation(j + 1);
  const bool both_world = world_rows && world1;
  std::array<V, 36>& e = ca.y_mat[j];
  for (int rr = 0; rr < 3; ++rr)
    for (int c = 0; c < 3; ++c) {
      const V rot_part = both_world ? lanes::Widen<V>(rr == c ? C(-wb) : C{}) : -wb * RowDot(r.rt, rr, r1.rt, c);
      e[6 * rr + c] = rot_part + (world1 ? RowDot<true>(xb, rr, r1.ba, c) : RowDot(xb, rr, r1.ba, c));
      e[6 * rr + c + 3] = -RowDot(xb, rr, r1.g, c);
      e[6 * (rr + 3) + c] = world1 ? RowDot<true>(gw, rr, r1.ba, c) : RowDot(gw, rr, r1.ba, c);
      e[6 * (rr + 3) + c + 3] = -RowDot(gw, rr, r1.g, c);
    }
}

// The one-chain core's products within a joint, four and two entries at a time (engine/lanes.h's
// Pack and Pack2): each entry takes the scalar loops' operations in their order, so one chain's
// bits are those of its lane in a batch.
namespace one {

using lanes::LoadU;
using lanes::Pack;
using lanes::Pack2;
using lanes::StoreU;

CABLEPATH_LANE_INLINE Pack P4(double x) { return Pack{x, x, x, x}; }
CABLEPATH_LANE_INLINE Pack2 P2(double x) { return Pack2{x, x}; }

// S_j -= Y^T Y on the lower triangle, row by row: entry (r, c) = sum over k in order of
// Y_kr Y_kc (row k of Y holds Y_k0..Y_k5 contiguously); z_j -= Y^T z_{j-1} likewise.
CABLEPATH_LANE_INLINE void Schur(const std::array<double, 36>& yp, const Col6<double>& zp, double (&s)[6][6],
                                 double (&z)[6]) {
  _Pragma("GCC unroll 6") for (int r = 0; r < 6; ++r) {
    double acc[6];
    Pack lo = P4(yp[r]) * LoadU<Pack>(&yp[0]);
    _Pragma("GCC unroll 6") for (int k = 1; k < 6; ++k) lo = lo + P4(yp[6 * k + r]) * LoadU<Pack>(&yp[6 * k]);
    StoreU(acc, lo);
    if (r >= 4) {
      Pack2 hi = P2(yp[r]) * LoadU<Pack2>(&yp[4]);
      _Pragma("GCC unroll 6") for (int k = 1; k < 6; ++k) hi = hi + P2(yp[6 * k + r]) * LoadU<Pack2>(&yp[6 * k + 4]);
      StoreU(acc + 4, hi);
    }
    _Pragma("GCC unroll 6") for (int c = 0; c <= r; ++c) s[r][c] = s[r][c] - acc[c];
  }
  Pack lo = LoadU<Pack>(&yp[0]) * P4(zp[0]);
  Pack2 hi = LoadU<Pack2>(&yp[4]) * P2(zp[0]);
  _Pragma("GCC unroll 6") for (int k = 1; k < 6; ++k) {
    lo = lo + LoadU<Pack>(&yp[6 * k]) * P4(zp[k]);
    hi = hi + LoadU<Pack2>(&yp[6 * k + 4]) * P2(zp[k]);
  }
  StoreU(z, LoadU<Pack>(z) - lo);
  StoreU(z + 4, LoadU<Pack2>(z + 4) - hi);
}

// Y_j = L_j^-1 E_j in place, E's six columns at once, row by row.
CABLEPATH_LANE_INLINE void ForwardRows(const std::array<double, 21>& l, const Col6<double>& inv_diag,
                                       std::array<double, 36>& e) {
  _Pragma("GCC unroll 6") for (int i = 0; i < 6; ++i) {
    Pack lo = LoadU<Pack>(&e[6 * i]);
    Pack2 hi = LoadU<Pack2>(&e[6 * i + 4]);
    _Pragma("GCC unroll 6") for (int k = 0; k < i; ++k) {
      const double lik = l[Tri(i, k)];
      lo = lo - P4(lik) * LoadU<Pack>(&e[6 * k]);
      hi = hi - P2(lik) * LoadU<Pack2>(&e[6 * k + 4]);
    }
    StoreU(&e[6 * i], lo * P4(inv_diag[i]));
    StoreU(&e[6 * i + 4], hi * P2(inv_diag[i]));
  }
}

}  // namespace one

// FactorJoint: Schur complement of the joints before, the 6x6 Cholesky factor (a pivot that is
// not positive is replaced by 1 and marks the lane in `failed`), the forward solves of z_j and of
// Y_j = L_j^-1 E_j.
template <class V>
CABLEPATH_LANE_INLINE void FactorJoint(const ChainModel& m, CoreArrays<V>& ca, int j, V (&s)[6][6], V (&z)[6],
                                       lanes::MaskOf<V>& failed) {
  const int nj = m.num_joints();
  if (j > 0) {
    // S_j -= Y^T Y (lower triangle) and z_j -= Y^T z_{j-1}, each entry summed over k in order;
    // the loops run over the entries innermost (independent: SIMD pairs for the scalar build).
    const std::array<V, 36>& yp = ca.y_mat[j - 1];
    const Col6<V>& zp = ca.y[j - 1];
    if constexpr (std::is_same_v<V, double>) {
      one::Schur(yp, zp, s, z);
    } else {
      _Pragma("GCC unroll 6") for (int c = 0; c < 6; ++c) {
        V acc[6];
        _Pragma("GCC unroll 6") for (int rr = c; rr < 6; ++rr) acc[rr] = yp[rr] * yp[c];
        _Pragma("GCC unroll 6") for (int k = 1; k < 6; ++k) _Pragma("GCC unroll 6") for (int rr = c; rr < 6; ++rr)
            acc[rr] = acc[rr] + yp[6 * k + rr] * yp[6 * k + c];
        _Pragma("GCC unroll 6") for (int rr = c; rr < 6; ++rr) s[rr][c] = s[rr][c] - acc[rr];
      }
      V acc[6];
      _Pragma("GCC unroll 6") for (int rr = 0; rr < 6; ++rr) acc[rr] = yp[rr] * zp[0];
      _Pragma("GCC unroll 6") for (int k = 1; k < 6; ++k) _Pragma("GCC unroll 6") for (int rr = 0; rr < 6; ++rr)
          acc[rr] = acc[rr] + yp[6 * k + rr] * zp[k];
      _Pragma("GCC unroll 6") for (int rr = 0; rr < 6; ++rr) z[rr] = z[rr] - acc[rr];
    }
  }
  std::array<V, 21>& l = ca.l[j];
  Col6<V>& inv_diag = ca.inv_diag[j];
  _Pragma("GCC unroll 6") for (int c = 0; c < 6; ++c) {
    V d = s[c][c];
    _Pragma("GCC unroll 6") for (int k = 0; k < c; ++k) d = d - l[Tri(c, k)] * l[Tri(c, k)];
    const auto ok = Positive(d);
    failed = lanes::Or(failed, lanes::Not(ok));
    const V lcc = Sqrt(Select(ok, d, lanes::Splat<V>(1.0)));
    l[Tri(c, c)] = lcc;
    inv_diag[c] = 1.0 / lcc;
    _Pragma("GCC unroll 6") for (int i = c + 1; i < 6; ++i) {
      V t = s[i][c];
      _Pragma("GCC unroll 6") for (int k = 0; k < c; ++k) t = t - l[Tri(i, k)] * l[Tri(c, k)];
      l[Tri(i, c)] = t * inv_diag[c];
    }
  }
  // Forward solves: x <- L^-1 x, for z and for each column of E_j.
  _Pragma("GCC unroll 6") for (int i = 0; i < 6; ++i) {
    V t = z[i];
    _Pragma("GCC unroll 6") for (int k = 0; k < i; ++k) t = t - l[Tri(i, k)] * z[k];
    z[i] = t * inv_diag[i];
  }
  _Pragma("GCC unroll 6") for (int k = 0; k < 6; ++k) ca.y[j][k] = z[k];
  if (j + 1 == nj) return;
  std::array<V, 36>& e = ca.y_mat[j];
  if (m.kinematic(j + 1)) {
    e.fill(V{});  // no shared free body: joints j and j + 1 are uncoupled
    return;
  }
  // E's six columns at once, row by row (each entry: the same operations, in order, as z's).
  if constexpr (std::is_same_v<V, double>) {
    one::ForwardRows(l, inv_diag, e);
    return;
  }
  _Pragma("GCC unroll 6") for (int i = 0; i < 6; ++i) {
    V t[6];
    _Pragma("GCC unroll 6") for (int c = 0; c < 6; ++c) t[c] = e[6 * i + c];
    _Pragma("GCC unroll 6") for (int k = 0; k < i; ++k) _Pragma("GCC unroll 6") for (int c = 0; c < 6; ++c)
        t[c] = t[c] - l[Tri(i, k)] * e[6 * k + c];
    _Pragma("GCC unroll 6") for (int c = 0; c < 6; ++c) e[6 * i + c] = t[c] * inv_diag[i];
  }
}

// BackSubstitute: dlambda from the last joint back, lambda += dlambda.
template <class V>
CABLEPATH_LANE_INLINE void BackSubstitute(const ChainModel& m, CoreArrays<V>& ca) {
  const int nj = m.num_joints();
  for (int j = nj - 1; j >= 0; --j) {
    V x[6];
    _Pragma("GCC unroll 6") for (int k = 0; k < 6; ++k) x[k] = ca.y[j][k];
    if (j + 1 < nj) {
      const std::array<V, 36>& ym = ca.y_mat[j];
      const Col6<V>& dn = ca.dlambda[j + 1];
      _Pragma("GCC unroll 6") for (int rr = 0; rr < 6; ++rr) {
        V d = ym[6 * rr] * dn[0];
        _Pragma("GCC unroll 6") for (int k = 1; k < 6; ++k) d = d + ym[6 * rr + k] * dn[k];
        x[rr] = x[rr] - d;
      }
    }
    const std::array<V, 21>& l = ca.l[j];
    _Pragma("GCC unroll 6") for (int i = 5; i >= 0; --i) {
      V t = x[i];
      _Pragma("GCC unroll 6") for (int k = i + 1; k < 6; ++k) t = t - l[Tri(k, i)] * x[k];
      x[i] = t * ca.inv_diag[j][i];
    }
    _Pragma("GCC unroll 6") for (int k = 0; k < 6; ++k) {
      ca.dlambda[j][k] = x[k];
      ca.lambda[j][k] = ca.lambda[j][k] + x[k];
    }
  }
}

// Body i's correction dx_i = W_i (J_{i-1,b}^T dl_{i-1} + J_{i,a}^T dl_i) (a free body), and its
// pose moved by it. M: as Body's.
template <class M, class V>
CABLEPATH_LANE_INLINE void Correct(const M& m, CoreArrays<V>& ca, int i) {
  using C = std::decay_t<decltype(m.inv_mass(0))>;
  const int nj = m.num_joints();
  if (m.kinematic(i)) return;
  V gp[3] = {}, gr[3] = {};
  if (i > 0) {
    const RowsOf<V>& r = ca.rows[i - 1];
    const Col6<V>& dl = ca.dlambda[i - 1];
    if (m.isotropic_translation(i - 1)) {
      _Pragma("GCC unroll 6") for (int k = 0; k < 3; ++k) gp[k] = gp[k] + dl[k];
    } else {
      AddMulTVec(r.rt, &dl[0], gp, 1.0);
    }
    m.isotropic_translation(i - 1) ? AddMulTVec<true>(r.bb, &dl[0], gr, 1.0) : AddMulTVec(r.bb, &dl[0], gr, 1.0);
    AddMulTVec(r.g, &dl[3], gr, 1.0);
  }
  if (i < nj) {
    const RowsOf<V>& r = ca.rows[i];
    const Col6<V>& dl = ca.dlambda[i];
    if (m.isotropic_translation(i)) {
      _Pragma("GCC unroll 6") for (int k = 0; k < 3; ++k) gp[k] = gp[k] - dl[k];
    } else {
      AddMulTVec(r.rt, &dl[0], gp, -1.0);
    }
    m.isotropic_translation(i) ? AddMulTVec<true>(r.ba, &dl[0], gr, 1.0) : AddMulTVec(r.ba, &dl[0], gr, 1.0);
    AddMulTVec(r.g, &dl[3], gr, -1.0);
  }
  Col6<V>& dx = ca.dx[i];
  const C w = m.inv_mass(i);
  _Pragma("GCC unroll 6") for (int k = 0; k < 3; ++k) dx[k] = w * gp[k];
  MulVec(ca.inv_inertia[i], gr, &dx[3]);
  // The pose moved: p += dp; q <- normalize(q + 0.5 [dtheta, 0] q), the update of engine/math.h's
  // ApplyRotation (its own rounding: ApplyRotation serves the other stages).
  _Pragma("GCC unroll 6") for (int k = 0; k < 3; ++k) ca.p[i][k] = ca.p[i][k] + dx[k];
  const std::array<V, 4> half{0.5 * dx[3], 0.5 * dx[4], 0.5 * dx[5], V{}};
  const std::array<V, 4> prod = QuatMul(half, ca.q[i]);
  std::array<V, 4>& q = ca.q[i];
  _Pragma("GCC unroll 6") for (int k = 0; k < 4; ++k) q[k] = q[k] + prod[k];
  const V inv_norm = 1.0 / Sqrt(((q[0] * q[0] + q[1] * q[1]) + q[2] * q[2]) + q[3] * q[3]);
  _Pragma("GCC unroll 6") for (int k = 0; k < 4; ++k) q[k] = q[k] * inv_norm;
}

// A chain's runs as a model (the M of Body, Row, AssembleJoint and Correct): element e's
// constants lane by lane (body first[l] + e, joint first[l] + e). Every inner joint has world rows
// and two free bodies, and a next joint (RunsApply); the rest rotations are all the identity or
// none is. The constants are the runs' own (JointRuns::Bind).
struct RunsModel {
  using Pack = lanes::Pack;
  const ChainModel& m;
  const JointRuns& r;
  int num_joints() const { return r.count + 1; }
  bool kinematic(int) const { return false; }
  bool isotropic_translation(int) const { return true; }
  bool rest_identity(int) const { return r.rest_identity_all; }
  const Pack& inv_mass(int e) const { return r.inv_mass[e]; }
  const std::array<Pack, 3>& inv_inertia(int e) const { return r.inv_inertia[e]; }
  const std::array<Pack, 3>& anchor_a(int e) const { return r.anchor_a[e]; }
  const std::array<Pack, 3>& anchor_b(int e) const { return r.anchor_b[e]; }
  const Col6<Pack>& compliance(int e) const { return r.compliance[e]; }
  const Col6<Pack>& damping(int e) const { return r.damping[e]; }
  const std::array<Pack, 4>& RestConj(int e) const { return r.rest_conj[e]; }
  // Where no rest rotation is the identity (rest_identity_all false): each lane's matrix.
  CABLEPATH_LANE_INLINE void RestMatrix(int e, Blk3<Pack>& out) const {
    for (int l = 0; l < lanes::kLanes; ++l) {
      const Mat3 rr_c = m.rest_rotation_conj(r.Joint(l, e)).toRotationMatrix();
      for (int k = 0; k < 9; ++k) out[k][l] = rr_c(k / 3, k % 3);
    }
  }
};

// Whether a chain takes runs (JointRuns: long enough), and then whether its rest rotations are
// the identity: each of joints 1 .. nj - 2 with world rows, as its next joint, between two free
// bodies, and joints 1 .. nj - 1 (the runs' rows) all with the identity rest rotation or none.
inline bool RunsApply(const ChainModel& m, const JointRuns* r, bool* rest_identity_all = nullptr) {
  if (r == nullptr) return false;
  const int nj = m.num_joints();
  for (int j = 1; j + 1 < nj; ++j)
    if (!m.isotropic_translation(j) || !m.isotropic_translation(j + 1) || m.kinematic(j) || m.kinematic(j + 1))
      return false;
  for (int j = 2; j < nj; ++j)
    if (m.rest_identity(j) != m.rest_identity(1)) return false;
  if (rest_identity_all != nullptr) *rest_identity_all = m.rest_identity(1);
  return true;
}

// The same N values of every lane's element from the chain's arrays (`at(l)`: lane l's entry),
// into the runs' element: lane l of dst[k] = at(l)[k].
template <int N, class At>
CABLEPATH_LANE_INLINE void GatherElement(At at, lanes::Pack* dst) {
  const double* src[lanes::kLanes];
  for (int l = 0; l < lanes::kLanes; ++l) src[l] = at(l);
  for (int k = 0; k < N; ++k) dst[k] = lanes::Pack{src[0][k], src[1][k], src[2][k], src[3][k]};
}

// Into the runs, from the chain's arrays: at a substep's first solve each body's pose at the
// substep's start; at every solve its pose and each joint's multipliers.
CABLEPATH_LANE_INLINE void GatherSubstepStart(const CoreArrays<double>& ca, JointRuns& r) {
  for (int e = 0; e <= r.count + 1; ++e) {
    GatherElement<3>([&](int l) { return ca.p_prev[r.Body(l, e)].data(); }, r.a.p_prev[e].data());
    GatherElement<4>([&](int l) { return ca.q_prev[r.Body(l, e)].data(); }, r.a.q_prev[e].data());
  }
}

// One chain's joints' tension (Tension) in runs, at a substep's first solve: each run's bodies
// from its joints' pulls, in Tension's order (a body's joint before it, then after). The joint
// before a run's first body is the run before's element count - 1 (a shift of lanes), or joint 0
// for the first run. The chain's own arrays get the tension of the bodies its ends need (1, 2,
// nj - 1 and a free last body nj), from their joints as Tension forms it.
CABLEPATH_LANE_INLINE void TensionRuns(const ChainModel& m, CoreArrays<double>& ca, const RunsModel& rm, double h2) {
  using lanes::Pack;
  JointRuns& r = *ca.runs;
  CoreArrays<Pack>& w = r.a;
  const int nj = m.num_joints();
  const int ends[] = {0, 1, 2, 3, nj - 2, nj - 1, nj};  // bodies 3 and nj - 2: one joint's only, not read
  for (int i : ends) {
    ca.tension[i].fill(0.0);
    RotationOf(ca.q_prev[i], ca.rot[i]);
  }
  for (int j : {0, 1, 2, nj - 2, nj - 1}) AddJointPull(m, ca, j);
  for (int i : ends)
    for (int k = 0; k < 9; ++k) ca.tension[i][k] = h2 * ca.tension[i][k];
  // Joint 0's pull on body 1 (none where its springs differ by axis: no tension, as in Tension).
  double arm_a0[3] = {}, arm_b0[3] = {}, f_b0[3] = {};
  if (m.isotropic_translation(0)) JointPull(m, ca, 0, arm_a0, arm_b0, f_b0);
  for (int e = 0; e <= r.count + 1; ++e) {
    w.tension[e].fill(Pack{});
    RotationOf(w.q_prev[e], w.rot[e]);
  }
  for (int e = 0; e <= r.count; ++e)
    JointPull(rm, w, e, r.pull_arm_a[e].data(), r.pull_arm_b[e].data(), r.pull_f[e].data());
  Pack before_arm[3], before_f[3];
  for (int k = 0; k < 3; ++k) {
    const Pack& arm = r.pull_arm_b[r.count - 1][k];
    const Pack& f = r.pull_f[r.count - 1][k];
    before_arm[k] = Pack{arm_b0[k], arm[0], arm[1], arm[2]};
    before_f[k] = Pack{f_b0[k], f[0], f[1], f[2]};
  }
  for (int e = 0; e <= r.count; ++e) {
    AddTension(rm, w, e, e == 0 ? before_arm : r.pull_arm_b[e - 1].data(), e == 0 ? before_f : r.pull_f[e - 1].data());
    const Pack f_a[3] = {-r.pull_f[e][0], -r.pull_f[e][1], -r.pull_f[e][2]};
    AddTension(rm, w, e, r.pull_arm_a[e].data(), f_a);
    for (int k = 0; k < 9; ++k) w.tension[e][k] = h2 * w.tension[e][k];
  }
}
CABLEPATH_LANE_INLINE void GatherSolve(const CoreArrays<double>& ca, JointRuns& r) {
  for (int e = 0; e <= r.count + 1; ++e) {
    GatherElement<3>([&](int l) { return ca.p[r.Body(l, e)].data(); }, r.a.p[e].data());
    GatherElement<4>([&](int l) { return ca.q[r.Body(l, e)].data(); }, r.a.q[e].data());
  }
  for (int e = 0; e < r.count; ++e)
    GatherElement<6>([&](int l) { return ca.lambda[r.Joint(l, e)].data(); }, r.a.lambda[e].data());
}

// One chain's inner joints in runs, up to their factorisation: each body's and joint's stages on
// all four runs at once, then D_j, r_j and E_j of each inner joint (bit for bit those of the chain
// joint by joint: the same operations on each lane). The chain's own arrays get what the joints
// at its ends need (joint 0 and nj - 1, whose bodies include a guide, are assembled there).
CABLEPATH_LANE_INLINE void AssembleRuns(const ChainModel& m, CoreArrays<double>& ca, const RunsModel& rm, double h,
                                        bool damped) {
  JointRuns& r = *ca.runs;
  const int nj = m.num_joints();
  GatherSolve(ca, r);
  for (int e = 0; e <= r.count + 1; ++e) Body(rm, r.a, e);
  for (int e = 0; e <= r.count; ++e) Row(rm, r.a, e);
  for (int e = 0; e < r.count; ++e) {
    lanes::Pack s[6][6], z[6];
    AssembleJoint(rm, r.a, e, h, damped, s, z);
    for (int rr = 0; rr < 6; ++rr)
      for (int c = 0; c <= rr; ++c) r.s[e][Tri(rr, c)] = s[rr][c];
    for (int k = 0; k < 6; ++k) r.z[e][k] = z[k];
  }
  // The ends (whose bodies may be guides): joints 0, 1 (joint 0's next) and nj - 1, and their bodies.
  for (int i : {0, 1, 2, nj - 1, nj}) Body(m, ca, i);
  for (int j : {0, 1, nj - 1}) Row(m, ca, j);
}

// The bodies' corrections in runs (after the back substitution on the chain's arrays): each
// lane's bodies first[l] + 1 .. first[l] + count, and so every inner body but body 1, whose
// poses, corrections and inverse inertias go back to the chain's arrays; body 1 and the end
// bodies 0 and nj where free are corrected there.
CABLEPATH_LANE_INLINE void CorrectRuns(const ChainModel& m, CoreArrays<double>& ca, const RunsModel& rm) {
  JointRuns& r = *ca.runs;
  const int nj = m.num_joints();
  for (int e = 0; e <= r.count; ++e)
    GatherElement<6>([&](int l) { return ca.dlambda[r.Joint(l, e)].data(); }, r.a.dlambda[e].data());
  for (int e = 1; e <= r.count; ++e) {
    Correct(rm, r.a, e);
    for (int l = 0; l < lanes::kLanes; ++l) {
      const int i = r.first[l] + e;
      if (i >= nj) break;  // the last body (a guide, or free: below) and spare elements
      for (int k = 0; k < 3; ++k) ca.p[i][k] = r.a.p[e][k][l];
      for (int k = 0; k < 4; ++k) ca.q[i][k] = r.a.q[e][k][l];
      for (int k = 0; k < 6; ++k) ca.dx[i][k] = r.a.dx[e][k][l];
      for (int k = 0; k < 9; ++k) ca.inv_inertia[i][k] = r.a.inv_inertia[e][k][l];
    }
  }
  Correct(m, ca, 0);  // a free first body (a guide: nothing to correct)
  Correct(m, ca, 1);
  Correct(m, ca, nj);
}

// One chain's whole core in runs (SolveCore where RunsApply holds): the tension and the inner
// joints' and bodies' stages four at a time, the sweep and the back substitution joint by joint.
CABLEPATH_LANE_INLINE void SolveCoreInRuns(const ChainModel& m, CoreArrays<double>& ca, double h, bool damped,
                                           int* failed_joint) {
  const int nj = m.num_joints();
  JointRuns& r = *ca.runs;
  const RunsModel rm{m, r};
  if (!ca.tension_ready) {
    GatherSubstepStart(ca, r);
    TensionRuns(m, ca, rm, h * h);
    ca.tension_ready = true;
  }
  AssembleRuns(m, ca, rm, h, damped);
  for (int j = 0; j < nj; ++j) {
    double s[6][6], z[6];
    if (j >= 1 && j + 1 < nj) {
      const int l = (j - 1) / r.count, e = (j - 1) - l * r.count;
      for (int rr = 0; rr < 6; ++rr)
        for (int c = 0; c <= rr; ++c) s[rr][c] = r.s[e][Tri(rr, c)][l];
      for (int k = 0; k < 6; ++k) z[k] = r.z[e][k][l];
      for (int k = 0; k < 36; ++k) ca.y_mat[j][k] = r.a.y_mat[e][k][l];
    } else {
      AssembleJoint(m, ca, j, h, damped, s, z);
    }
    bool failed = false;
    FactorJoint(m, ca, j, s, z, failed);
    if (failed && failed_joint[0] < 0) failed_joint[0] = j;
  }
  BackSubstitute(m, ca);
  CorrectRuns(m, ca, rm);
}

// The whole core: every joint assembled and factored in one forward sweep, solved back, the
// bodies' corrections formed. failed_joint[lane] (one entry per lane; -1 on entry): the first
// joint whose pivot was not positive, else left -1. One chain long enough (RunsApply) takes its
// runs (SolveCoreInRuns), the same bits.
template <class V>
CABLEPATH_LANE_INLINE void SolveCore(const ChainModel& m, CoreArrays<V>& ca, double h, bool damped, int* failed_joint) {
  if constexpr (std::is_same_v<V, double>) {
    if (ca.runs != nullptr) {
      if (!ca.runs->bound || ca.runs->model_id != m.id()) ca.runs->Bind(m);
      if (ca.runs->applies) return SolveCoreInRuns(m, ca, h, damped, failed_joint);
    }
  }
  const int nj = m.num_joints();
  const int nb = m.num_bodies();
  if (!ca.tension_ready) Tension(m, ca, h * h);
  ca.tension_ready = true;
  for (int i = 0; i < nb; ++i) Body(m, ca, i);
  for (int j = 0; j < nj; ++j) Row(m, ca, j);
  for (int j = 0; j < nj; ++j) {
    V s[6][6];
    V z[6];
    AssembleJoint(m, ca, j, h, damped, s, z);
    lanes::MaskOf<V> failed{};
    FactorJoint(m, ca, j, s, z, failed);
    for (int l = 0; l < lanes::kWidthOf<V>; ++l)
      if (Holds(failed, l) && failed_joint[l] < 0) failed_joint[l] = j;
  }
  BackSubstitute(m, ca);
  for (int i = 0; i < nb; ++i) Correct(m, ca, i);
}

}  // namespace core

// The constants of the model m (a copy of a model has its id: the same model).
inline void JointRuns::Bind(const ChainModel& m) {
  bound = true;
  model_id = m.id();
  // Runs sized for another chain length (a model these arrays were not made for): joint by joint.
  applies = m.num_joints() == last_joint + 1 && core::RunsApply(m, this, &rest_identity_all);
  if (!applies) return;
  for (int l = 0; l < lanes::kLanes; ++l) {
    for (int e = 0; e <= count + 1; ++e) {
      const int b = Body(l, e);
      inv_mass[e][l] = m.inv_mass(b);
      for (int k = 0; k < 3; ++k) inv_inertia[e][k][l] = m.kinematic(b) ? 1.0 : m.inv_inertia(b)[k];
    }
    for (int e = 0; e <= count; ++e) {
      const int j = Joint(l, e);
      for (int k = 0; k < 3; ++k) anchor_a[e][k][l] = m.anchor_a(j)[k], anchor_b[e][k][l] = m.anchor_b(j)[k];
      for (int k = 0; k < 6; ++k) compliance[e][k][l] = m.compliance(j)[k], damping[e][k][l] = m.damping(j)[k];
      const Quat& q = m.rest_rotation_conj(j);
      rest_conj[e][0][l] = q.x(), rest_conj[e][1][l] = q.y(), rest_conj[e][2][l] = q.z(), rest_conj[e][3][l] = q.w();
    }
  }
}
}  // namespace cablepath::internal

#pragma GCC diagnostic pop
