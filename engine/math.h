// cablepath engine: the small set of math types and helpers the solver uses.
// All quantities are SI (m, kg, s, rad).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cablepath {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Quat = Eigen::Quaterniond;

// A rigid transform: X_AB maps coordinates in frame B to frame A (p_A = R * p_B + t).
struct Pose {
  Vec3 p = Vec3::Zero();
  Quat q = Quat::Identity();

  Vec3 operator*(const Vec3& x) const { return q * x + p; }
  Pose operator*(const Pose& o) const { return Pose{q * o.p + p, (q * o.q).normalized()}; }
  Pose Inverse() const {
    const Quat qi = q.conjugate();
    return Pose{-(qi * p), qi};
  }
};

// Skew-symmetric cross-product matrix: Skew(a) * b == a.cross(b).
inline Mat3 Skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

// q <- normalize(q + 0.5 * [dtheta, 0] (x) q): applies a small world-frame rotation vector.
inline void ApplyRotation(Quat& q, const Vec3& dtheta) {
  const Quat dq(0.0, 0.5 * dtheta.x(), 0.5 * dtheta.y(), 0.5 * dtheta.z());
  const Quat prod = dq * q;
  q.coeffs() += prod.coeffs();
  q.normalize();
}

// Rotation vector (world frame) that takes q_from to q_to, 2 * vec(q_to * q_from^*) with the
// short-way sign; exact to first order, used for angular velocities.
inline Vec3 RotationDelta(const Quat& q_to, const Quat& q_from) {
  Quat d = q_to * q_from.conjugate();
  if (d.w() < 0.0) d.coeffs() = -d.coeffs();
  return 2.0 * d.vec();
}

// Three terms summed in the order Eigen sums a 3-vector's (its dot product and squared norm,
// Eigen/src/Core/Redux.h): where Eigen vectorises doubles (SSE2, NEON on ARM64) a two-double
// packet's lanes, then the third term; else halves. For code that must give Eigen's bits without
// Eigen's types (T: double, or a SIMD pack of them); tests/engine/body_stages_test.cpp checks it
// against Eigen on the build's own target.
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // a pack returned: always inlined, no call's ABI
#endif
template <class T>
#if defined(__GNUC__)
__attribute__((always_inline))  // never out of line: T may be a SIMD pack in code built for AVX2
#endif
inline T
EigenSum3(const T& a0, const T& a1, const T& a2) {
#if (defined(EIGEN_VECTORIZE_SSE) || (defined(EIGEN_VECTORIZE_NEON) && EIGEN_ARCH_ARM64)) && EIGEN_UNALIGNED_VECTORIZE
  return (a0 + a1) + a2;
#else
  return a0 + (a1 + a2);
#endif
}
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

// Exact rotation vector (angle * axis) of a unit quaternion, short way.
inline Vec3 LogMap(const Quat& q_in) {
  Quat q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

}  // namespace cablepath
