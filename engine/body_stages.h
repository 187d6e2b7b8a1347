// cablepath engine (internal): the step's per-body stages over a value type V (engine/lanes.h),
// on the core's arrays (engine/joint_core.h): V = double for one chain (Step), V = Pack for up
// to four chains of one model at once (StepBatch). Each operation is the one engine/math.h's
// ApplyRotation and RotationDelta and engine/solver.cpp's Predict and UpdateVelocities make
// through Eigen, in Eigen's order, so each lane gives their bits
// (tests/engine/body_stages_test.cpp compares them):
//   Predict      stage 1, every body's pose at the substep's start kept (p_prev, q_prev), every
//                free body without a constant load's torque moved by symplectic Euler (XPBD,
//                Macklin et al. 2016, Alg. 1 line 3): v += h (g + F / m), p += h v, q rotated by
//                h w (ApplyRotation);
//   Velocities   stage 5, v = (p - p_prev) / h, w = 2 vec(q q_prev^*) / h the short way
//                (RotationDelta), on every body;
//   Unchecked    the lanes whose state stage 6 (CheckState) must look at: a value not finite, or
//                a speed or distance within a margin of its bound.
// Not installed: not part of the API.
#pragma once

#include <array>

#include "engine/chain.h"
#include "engine/joint_core.h"
#include "engine/lanes.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // engine/lanes.h: every Pack helper is always inlined

namespace cablepath::internal::bodies {

using lanes::Positive;
using lanes::Select;
using lanes::Sqrt;

// Eigen's quaternion product a b, (x, y, z, w), in the order of operations Eigen takes for
// doubles: with SSE2 or on ARM64 its two-double packets (Eigen/src/Geometry/arch/Geometry_SIMD.h),
// else its scalar form (Eigen/src/Geometry/Quaternion.h).
template <class V>
CABLEPATH_LANE_INLINE std::array<V, 4> EigenQuatMul(const std::array<V, 4>& a, const std::array<V, 4>& b) {
#if defined(EIGEN_VECTORIZE_SSE) || EIGEN_ARCH_ARM64
  return {(a[3] * b[0] + a[1] * b[2]) - (a[2] * b[1] - a[0] * b[3]),
          (a[3] * b[1] + a[1] * b[3]) + (a[2] * b[0] - a[0] * b[2]),
          (a[3] * b[2] - a[1] * b[0]) + (a[2] * b[3] + a[0] * b[1]),
          (a[3] * b[3] - a[1] * b[1]) - (a[2] * b[2] + a[0] * b[0])};
#else
  return {((a[3] * b[0] + a[0] * b[3]) + a[1] * b[2]) - a[2] * b[1],
          ((a[3] * b[1] + a[1] * b[3]) + a[2] * b[0]) - a[0] * b[2],
          ((a[3] * b[2] + a[2] * b[3]) + a[0] * b[1]) - a[1] * b[0],
          ((a[3] * b[3] - a[0] * b[0]) - a[1] * b[1]) - a[2] * b[2]};
#endif
}

// Eigen's squared norm of a quaternion's four coefficients: with SSE2 or on ARM64 two packets
// added, then their two lanes; else halves summed.
template <class V>
CABLEPATH_LANE_INLINE V EigenSquaredNorm4(const std::array<V, 4>& q) {
#if defined(EIGEN_VECTORIZE_SSE) || EIGEN_ARCH_ARM64
  return (q[0] * q[0] + q[2] * q[2]) + (q[1] * q[1] + q[3] * q[3]);
#else
  return (q[0] * q[0] + q[1] * q[1]) + (q[2] * q[2] + q[3] * q[3]);
#endif
}

// engine/math.h's ApplyRotation: q <- normalize(q + 0.5 [dtheta, 0] q), Quaternion::normalize
// dividing by the norm where the squared norm is positive.
template <class V>
CABLEPATH_LANE_INLINE void ApplyRotation(std::array<V, 4>& q, const V* dtheta) {
  const std::array<V, 4> dq{0.5 * dtheta[0], 0.5 * dtheta[1], 0.5 * dtheta[2], lanes::Splat<V>(0.0)};
  const std::array<V, 4> prod = EigenQuatMul(dq, q);
  for (int k = 0; k < 4; ++k) q[k] = q[k] + prod[k];
  const V n2 = EigenSquaredNorm4(q);
  const auto pos = Positive(n2);
  const V norm = Sqrt(Select(pos, n2, lanes::Splat<V>(1.0)));
  for (int k = 0; k < 4; ++k) q[k] = Select(pos, q[k] / norm, q[k]);
}

// Stage 1 on every lane: the poses at the substep's start kept, the free bodies predicted (none
// may have a constant load's torque: the step predicts those chains itself). Kinematic bodies
// keep their pose; the step writes each lane's prescribed one.
template <class V>
CABLEPATH_LANE_INLINE void Predict(const ChainModel& m, CoreArrays<V>& ca, double h) {
  const int nb = m.num_bodies();
  for (int i = 0; i < nb; ++i) {
    ca.p_prev[i] = ca.p[i];
    ca.q_prev[i] = ca.q[i];
    if (m.kinematic(i)) continue;
    // v += h (g + F / m) (a constant of the model, formed as Eigen forms it), p += h v.
    const Vec3 acc = m.gravity() + m.inv_mass(i) * m.force(i);
    std::array<V, 3>& v = ca.v[i];
    std::array<V, 3>& p = ca.p[i];
    for (int k = 0; k < 3; ++k) v[k] = v[k] + lanes::Splat<V>(h * acc[k]);
    for (int k = 0; k < 3; ++k) p[k] = p[k] + h * v[k];
    const V dtheta[3] = {h * ca.w[i][0], h * ca.w[i][1], h * ca.w[i][2]};
    ApplyRotation(ca.q[i], dtheta);
  }
}

// Stage 5 on every lane and body (RotationDelta: 2 vec(q q_prev^*), short way, then / h as
// a product with 1 / h).
template <class V>
CABLEPATH_LANE_INLINE void Velocities(const ChainModel& m, CoreArrays<V>& ca, double h) {
  const double inv_h = 1.0 / h;
  const int nb = m.num_bodies();
  for (int i = 0; i < nb; ++i) {
    for (int k = 0; k < 3; ++k) ca.v[i][k] = (ca.p[i][k] - ca.p_prev[i][k]) * inv_h;
    const std::array<V, 4> d = core::ShortWay(EigenQuatMul(ca.q[i], core::Conj(ca.q_prev[i])));
    for (int k = 0; k < 3; ++k) ca.w[i][k] = (2.0 * d[k]) * inv_h;
  }
}

// The lanes whose state the exact check must see: some value of p, q, v, w is not finite, or
// some body's squared speed or distance exceeds (1 - 1e-9) of its squared bound (a margin that
// covers how the check itself rounds). Every other lane passes CheckState as it stands.
template <class V>
CABLEPATH_LANE_INLINE lanes::MaskOf<V> Unchecked(const ChainModel& m, const CoreArrays<V>& ca, double max_speed,
                                                 double max_distance) {
  const double speed2 = (1.0 - 1e-9) * (max_speed * max_speed);
  const double dist2 = (1.0 - 1e-9) * (max_distance * max_distance);
  lanes::MaskOf<V> bad{};
  const int nb = m.num_bodies();
  // x - x is 0 for a finite x and NaN otherwise: the sum of all of them is 0 only if all are finite.
  for (int i = 0; i < nb; ++i) {
    const std::array<V, 3>& p = ca.p[i];
    const std::array<V, 3>& v = ca.v[i];
    const std::array<V, 3>& w = ca.w[i];
    const std::array<V, 4>& q = ca.q[i];
    V z = (p[0] - p[0]) + (p[1] - p[1]) + (p[2] - p[2]) + (v[0] - v[0]) + (v[1] - v[1]) + (v[2] - v[2]);
    z = z + (w[0] - w[0]) + (w[1] - w[1]) + (w[2] - w[2]) + (q[0] - q[0]) + (q[1] - q[1]) + (q[2] - q[2]) +
        (q[3] - q[3]);
    const V v2 = (v[0] * v[0] + v[1] * v[1]) + v[2] * v[2];
    const V p2 = (p[0] * p[0] + p[1] * p[1]) + p[2] * p[2];
    bad = lanes::Or(bad, lanes::Not(z == z));
    bad = lanes::Or(bad, Positive(v2 - speed2));
    bad = lanes::Or(bad, Positive(p2 - dist2));
  }
  return bad;
}

}  // namespace cablepath::internal::bodies

#pragma GCC diagnostic pop
