// cablepath engine (internal): stage 4, the contact pass (engine/stages.h's SolveContacts, the
// form it is tested against), on lane l of the core's arrays (engine/joint_core.h), four contacts
// at a time, one per lane of a Pack.
//
// A contact reads and moves its own body only (its pose, the pose at the substep's start, the
// joint solve's inverse inertia) and its own multipliers, so contacts on different bodies are
// independent: the pass gives SolveContacts' bits when each body's contacts run in their order.
// Schedule puts the substep's contacts in groups of at most four on four different bodies, each
// body's contacts in later groups than the ones before them; Pass runs the groups in order, the
// four contacts of a group at once, each with the operations of SolveContacts in its order
// (Eigen's, for its quaternion rotation, cross and dot products and norms; engine/body_stages.h's
// ApplyRotation). Pass reads and writes lane l of the arrays only: V = double for one chain
// (Step), V = Pack for a lane of StepBatch. Not installed: not part of the API.
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include "engine/body_stages.h"
#include "engine/contact.h"
#include "engine/joint_core.h"
#include "engine/lanes.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // engine/lanes.h: every Pack helper is always inlined

namespace cablepath::internal {

// Accumulated multipliers of one contact this substep (kg m): normal, and friction
// (<= mu lambda_n).
struct ContactLambda {
  double n = 0.0;
  double t = 0.0;
};

namespace contacts {

// Four contact indices, -1 where the group has fewer.
using Group = std::array<int, lanes::kLanes>;

// The groups of `planes` (bodies 0 .. nb - 1): each contact in the first group after its body's
// last one that has room. `last` is scratch (one entry per body).
inline void Schedule(const std::vector<ContactPlane>& planes, int nb, std::vector<Group>& groups,
                     std::vector<int>& last) {
  groups.clear();
  last.assign(nb, -1);
  std::vector<int>::size_type open = 0;  // groups before it are full
  auto full = [&](size_t g) { return groups[g][lanes::kLanes - 1] >= 0; };
  for (int k = 0; k < static_cast<int>(planes.size()); ++k) {
    const int body = planes[k].body;
    size_t g = std::max<size_t>(static_cast<size_t>(last[body] + 1), open);
    while (g < groups.size() && full(g)) ++g;
    if (g == groups.size()) groups.push_back({-1, -1, -1, -1});
    int slot = 0;
    while (groups[g][slot] >= 0) ++slot;
    groups[g][slot] = k;
    last[body] = static_cast<int>(g);
    while (open < groups.size() && full(open)) ++open;
  }
}

using lanes::Pack;
using lanes::PackMask;
using lanes::Select;
using P3 = std::array<Pack, 3>;
using P4 = std::array<Pack, 4>;

CABLEPATH_LANE_INLINE P3 Cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
// Eigen's dot product (and squared norm) of two 3-vectors.
CABLEPATH_LANE_INLINE Pack EigenDot(const P3& a, const P3& b) {
  return EigenSum3(a[0] * b[0], a[1] * b[1], a[2] * b[2]);
}
// Eigen's q * v (Quaternion::_transformVector): uv = 2 (vec x v), v + w uv + vec x uv.
CABLEPATH_LANE_INLINE P3 EigenRotate(const P4& q, const P3& v) {
  const P3 vec{q[0], q[1], q[2]};
  P3 uv = Cross(vec, v);
  for (int k = 0; k < 3; ++k) uv[k] = uv[k] + uv[k];
  const P3 c = Cross(vec, uv);
  return {(v[0] + q[3] * uv[0]) + c[0], (v[1] + q[3] * uv[1]) + c[1], (v[2] + q[3] * uv[2]) + c[2]};
}
// Eigen's Matrix3d * Vector3d (a row-major here): with SSE2 or on ARM64 rows 0 and 1 as one
// two-double packet, the columns' terms added left to right, and row 2 as a reduction of its
// terms by halves, t0 + (t1 + t2) (a row of a column-major matrix has no packet access; not
// EigenSum3's order; Eigen/src/Core/ProductEvaluators.h); else every row by halves.
CABLEPATH_LANE_INLINE P3 EigenMulVec(const std::array<Pack, 9>& a, const P3& v) {
  P3 out;
  for (int r = 0; r < 3; ++r) {
    const Pack t0 = a[3 * r] * v[0], t1 = a[3 * r + 1] * v[1], t2 = a[3 * r + 2] * v[2];
#if defined(EIGEN_VECTORIZE_SSE) || EIGEN_ARCH_ARM64
    out[r] = r < 2 ? (t0 + t1) + t2 : t0 + (t1 + t2);
#else
    out[r] = t0 + (t1 + t2);
#endif
  }
  return out;
}

// One group: `slot[g]` its contact in lane g (-1 for none: lane g then computes on the group's
// first contact and writes nothing). Returns the lanes whose contact pushes after it.
template <class V>
CABLEPATH_LANE_INLINE PackMask PassGroup(const ChainModel& m, CoreArrays<V>& ca, int l,
                                         const std::vector<ContactPlane>& planes, std::vector<ContactLambda>& lambda,
                                         const Group& slot, double h, double max_push) {
  using lanes::Get;
  using lanes::Put;
  constexpr int kN = lanes::kLanes;
  int k[kN], body[kN];
  bool real[kN];
  for (int g = 0; g < kN; ++g) {
    real[g] = slot[g] >= 0;
    k[g] = real[g] ? slot[g] : slot[0];
    body[g] = planes[k[g]].body;
  }
  const auto gather = [&](auto&& value) __attribute__((always_inline)) {
    return Pack{value(0), value(1), value(2), value(3)};
  };
  P3 p, p_prev, r_local, point, normal, ov;
  P4 q, q_prev;
  std::array<Pack, 9> iinv;
  for (int c = 0; c < 3; ++c) {
    p[c] = gather([&](int g) { return Get(ca.p[body[g]][c], l); });
    p_prev[c] = gather([&](int g) { return Get(ca.p_prev[body[g]][c], l); });
    r_local[c] = gather([&](int g) { return planes[k[g]].r_local[c]; });
    point[c] = gather([&](int g) { return planes[k[g]].point[c]; });
    normal[c] = gather([&](int g) { return planes[k[g]].normal[c]; });
    ov[c] = gather([&](int g) { return planes[k[g]].obstacle_velocity[c]; });
  }
  for (int c = 0; c < 4; ++c) {
    q[c] = gather([&](int g) { return Get(ca.q[body[g]][c], l); });
    q_prev[c] = gather([&](int g) { return Get(ca.q_prev[body[g]][c], l); });
  }
  for (int c = 0; c < 9; ++c) iinv[c] = gather([&](int g) { return Get(ca.inv_inertia[body[g]][c], l); });
  const Pack mu = gather([&](int g) { return planes[k[g]].friction; });
  const Pack inv_mass = gather([&](int g) { return m.inv_mass(body[g]); });
  const Pack lam_n = gather([&](int g) { return lambda[k[g]].n; });
  const Pack lam_t = gather([&](int g) { return lambda[k[g]].t; });
  const PackMask real_mask{real[0] ? -1 : 0, real[1] ? -1 : 0, real[2] ? -1 : 0, real[3] ? -1 : 0};
  const Pack zero{};

  // SolveContacts, line by line. Normal: push out to the plane, the multiplier kept >= 0.
  const P3 r = EigenRotate(q, r_local);
  const P3 x{p[0] + r[0], p[1] + r[1], p[2] + r[2]};
  const Pack depth = EigenDot(P3{x[0] - point[0], x[1] - point[1], x[2] - point[2]}, normal);
  const PackMask active = real_mask & ~((depth >= zero) & (lam_n == zero));
  const P3 rn = Cross(r, normal);
  const Pack w_n = inv_mass + EigenDot(rn, EigenMulVec(iinv, rn));
  const Pack approach = EigenDot(ov, normal);
  const Pack push_limit = max_push + Select(zero < approach, approach, zero) * h;
  const Pack neg_limit = -push_limit;
  Pack dl = -Select(depth < neg_limit, neg_limit, depth) / w_n;  // -std::max(depth, -push_limit) / w_n
  dl = Select(lam_n + dl < zero, -lam_n, dl);
  const Pack n_new = lam_n + dl;
  const PackMask pushing = active & (n_new > zero);
  const Pack step_n = inv_mass * dl;
  const P3 p1{p[0] + step_n * normal[0], p[1] + step_n * normal[1], p[2] + step_n * normal[2]};
  P4 q1 = q;
  {
    const P3 dth = EigenMulVec(iinv, P3{rn[0] * dl, rn[1] * dl, rn[2] * dl});
    bodies::ApplyRotation(q1, dth.data());
  }
  // Friction: the contact point's slip relative to the obstacle this substep, bounded by mu lambda_n
  // over the substep's iterations together.
  PackMask sliding = active & ~((mu <= zero) | (n_new <= zero));
  const P3 r2 = EigenRotate(q1, r_local);
  const P3 r_prev = EigenRotate(q_prev, r_local);
  P3 slip;
  for (int c = 0; c < 3; ++c) slip[c] = ((p1[c] + r2[c]) - (p_prev[c] + r_prev[c])) - h * ov[c];
  const Pack along = EigenDot(slip, normal);
  for (int c = 0; c < 3; ++c) slip[c] = slip[c] - along * normal[c];
  const Pack slip_len = lanes::Sqrt(EigenDot(slip, slip));
  sliding = sliding & ~(slip_len < Pack{1e-15, 1e-15, 1e-15, 1e-15});
  const P3 t{slip[0] / slip_len, slip[1] / slip_len, slip[2] / slip_len};
  const P3 rt = Cross(r2, t);
  const Pack w_t = inv_mass + EigenDot(rt, EigenMulVec(iinv, rt));
  Pack dlt = slip_len / w_t;
  const Pack room = mu * n_new - lam_t;
  const Pack limit = Select(zero < room, room, zero);  // std::max(0.0, room)
  dlt = Select(dlt > limit, limit, dlt);
  const Pack t_new = lam_t + dlt;
  const Pack step_t = inv_mass * dlt;
  const P3 p2{p1[0] - step_t * t[0], p1[1] - step_t * t[1], p1[2] - step_t * t[2]};
  P4 q2 = q1;
  {
    const P3 d = EigenMulVec(iinv, P3{rt[0] * dlt, rt[1] * dlt, rt[2] * dlt});
    const P3 dth{-d[0], -d[1], -d[2]};
    bodies::ApplyRotation(q2, dth.data());
  }
  // Each real lane's body and multipliers back: the friction's where it slid, else the normal's
  // where the contact was active, else as they were.
  for (int g = 0; g < kN; ++g) {
    if (!real[g] || active[g] == 0) continue;
    const bool slid = sliding[g] != 0;
    for (int c = 0; c < 3; ++c) Put(ca.p[body[g]][c], l, slid ? p2[c][g] : p1[c][g]);
    for (int c = 0; c < 4; ++c) Put(ca.q[body[g]][c], l, slid ? q2[c][g] : q1[c][g]);
    lambda[k[g]].n = n_new[g];
    if (slid) lambda[k[g]].t = t_new[g];
  }
  return pushing;
}

// The whole pass over `groups` (Schedule's): whether any contact pushes after it.
template <class V>
CABLEPATH_LANE_INLINE bool Pass(const ChainModel& m, CoreArrays<V>& ca, int l, const std::vector<ContactPlane>& planes,
                                std::vector<ContactLambda>& lambda, const std::vector<Group>& groups, double h,
                                double max_push) {
  PackMask pushing{};
  for (const Group& g : groups) pushing = pushing | PassGroup(m, ca, l, planes, lambda, g, h, max_push);
  return (pushing[0] | pushing[1] | pushing[2] | pushing[3]) != 0;
}

}  // namespace contacts
}  // namespace cablepath::internal

#pragma GCC diagnostic pop
