// cablepath engine (internal): the value types of the joint solve's core (engine/joint_core.h).
// The core is written once over a value type V: `double` for one chain (Step), `Pack` for up to
// kLanes chains of one model stepped together (StepBatch), one chain per lane. Every operation on a
// Pack is the same IEEE operation on each lane (add, subtract, multiply, divide, sqrt, compare:
// correctly rounded, no fused multiply-add: the build has -ffp-contract=off), so each lane of a
// batch gives bit for bit what Step gives for its chain alone. Not installed: not part of the API.
#pragma once

#include <cmath>
#include <cstddef>
#include <new>

// A Pack passed by value is passed in an AVX register only by code built for AVX. So every helper
// here and in engine/joint_core.h that takes or returns one is always inlined
// (CABLEPATH_LANE_INLINE: a call left out of line would be a compile error, not a call from AVX
// code into baseline code), and GCC's note on that ABI difference is silenced in this header and
// in joint_core.h only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
#define CABLEPATH_LANE_INLINE inline __attribute__((always_inline))

namespace cablepath::lanes {

inline constexpr int kLanes = 4;  // chains per batch: four doubles, one AVX2 register

// Four doubles (GCC vector extension): SSE2 code by default, AVX2 in the core built for it.
// Code built for AVX takes a Pack to be 32-byte aligned, code built for the baseline only 16
// (alignof): arrays of Packs come from Aligned32.
typedef double Pack __attribute__((vector_size(8 * kLanes)));
using PackMask = decltype(Pack{} > Pack{});  // -1 (all bits) where a comparison holds, else 0

// Two doubles: the rest of a 6-vector after a Pack, in the one-chain core's products within a
// joint (engine/joint_core.h: the same operations per entry as the scalar loops).
typedef double Pack2 __attribute__((vector_size(16)));

// The mask type of a value type: bool for the scalar.
template <class V>
struct MaskOfT {
  using Type = bool;
};
template <>
struct MaskOfT<Pack> {
  using Type = PackMask;
};
template <class V>
using MaskOf = typename MaskOfT<V>::Type;

// Lanes of a value type: 1 for double, kLanes for a Pack.
template <class V>
inline constexpr int kWidthOf = static_cast<int>(sizeof(V) / sizeof(double));

// A std::allocator on 32-byte boundaries.
template <class T>
struct Aligned32 {
  using value_type = T;
  static constexpr std::align_val_t kAlign{32};
  Aligned32() = default;
  template <class U>
  Aligned32(const Aligned32<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t n) { ::operator delete(p, n * sizeof(T), kAlign); }
  template <class U>
  bool operator==(const Aligned32<U>&) const {
    return true;
  }
};

template <class V>
CABLEPATH_LANE_INLINE V Splat(double x);
template <>
CABLEPATH_LANE_INLINE double Splat<double>(double x) {
  return x;
}
template <>
CABLEPATH_LANE_INLINE Pack Splat<Pack>(double x) {
  return Pack{x, x, x, x};  // not Pack{} + x: +0 + -0 is +0, and -0 must stay -0 as in a double
}

// A constant as a value of type V: a double splat, a Pack (V = Pack) as it is.
template <class V>
CABLEPATH_LANE_INLINE V Widen(double x) {
  return Splat<V>(x);
}
template <class V>
CABLEPATH_LANE_INLINE V Widen(const Pack& x) {
  return x;
}

// Lane `l` of a value, read and written (the scalar has only lane 0).
CABLEPATH_LANE_INLINE double Get(double v, int) { return v; }
CABLEPATH_LANE_INLINE double Get(const Pack& v, int l) { return v[l]; }
CABLEPATH_LANE_INLINE void Put(double& v, int, double x) { v = x; }
CABLEPATH_LANE_INLINE void Put(Pack& v, int l, double x) { v[l] = x; }

// a where the mask holds, else b.
CABLEPATH_LANE_INLINE double Select(bool m, double a, double b) { return m ? a : b; }
CABLEPATH_LANE_INLINE Pack Select(const PackMask& m, const Pack& a, const Pack& b) { return m ? a : b; }
CABLEPATH_LANE_INLINE bool Positive(double x) { return x > 0.0; }
CABLEPATH_LANE_INLINE PackMask Positive(const Pack& x) { return x > Pack{}; }
CABLEPATH_LANE_INLINE bool Not(bool m) { return !m; }
CABLEPATH_LANE_INLINE PackMask Not(const PackMask& m) { return ~m; }
CABLEPATH_LANE_INLINE bool Or(bool a, bool b) { return a || b; }
CABLEPATH_LANE_INLINE PackMask Or(const PackMask& a, const PackMask& b) { return a | b; }
// Whether the mask holds in lane l.
CABLEPATH_LANE_INLINE bool Holds(bool m, int) { return m; }
CABLEPATH_LANE_INLINE bool Holds(const PackMask& m, int l) { return m[l] != 0; }

// Loads and stores at any address (a row of a 6x6 matrix of doubles).
template <class T>
CABLEPATH_LANE_INLINE T LoadU(const double* p) {
  T v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
CABLEPATH_LANE_INLINE void StoreU(double* p, const T& v) {
  __builtin_memcpy(p, &v, sizeof v);
}

CABLEPATH_LANE_INLINE double Sqrt(double x) { return std::sqrt(x); }
// Lane by lane (the build has -fno-math-errno: a vector square root where the ISA has one).
CABLEPATH_LANE_INLINE Pack Sqrt(const Pack& x) {
  Pack r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(x[l]);
  return r;
}

}  // namespace cablepath::lanes

#pragma GCC diagnostic pop
