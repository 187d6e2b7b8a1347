// cablepath engine: a fixed-size 6x6 Cholesky factorisation for the block-tridiagonal joint solve.
// Plain loops over a 6x6 array: the compiler unrolls them, and unlike Eigen's general LLT solve
// they take no blocked (GEMM-packing) path for a 6-column right-hand side.
#pragma once

#include <cmath>

#include "engine/math.h"

namespace cablepath {

struct Cholesky6 {
  double l[6][6];      // lower factor, row-major; only i >= j used
  double inv_diag[6];  // 1 / l[i][i]

  // Factors a symmetric positive definite A = L L^T. Returns false if a pivot is not positive.
  bool Factor(const Mat6& a) {
    _Pragma("GCC unroll 6") for (int j = 0; j < 6; ++j) {
      double d = a(j, j);
      for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
      if (!(d > 0.0)) return false;
      const double ljj = std::sqrt(d);
      l[j][j] = ljj;
      inv_diag[j] = 1.0 / ljj;
      for (int i = j + 1; i < 6; ++i) {
        double s = a(i, j);
        for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
        l[i][j] = s * inv_diag[j];
      }
    }
    return true;
  }

  // x <- L^{-1} x.
  void ForwardSolve(double* x) const {
    _Pragma("GCC unroll 6") for (int i = 0; i < 6; ++i) {
      double s = x[i];
      for (int k = 0; k < i; ++k) s -= l[i][k] * x[k];
      x[i] = s * inv_diag[i];
    }
  }
  // Every column of X (column-major 6x6): X <- L^{-1} X.
  void ForwardSolve(Mat6& x) const {
    for (int c = 0; c < 6; ++c) ForwardSolve(x.data() + 6 * c);
  }
  // x <- L^{-T} x.
  void BackSolve(double* x) const {
    _Pragma("GCC unroll 6") for (int i = 5; i >= 0; --i) {
      double s = x[i];
      for (int k = i + 1; k < 6; ++k) s -= l[k][i] * x[k];
      x[i] = s * inv_diag[i];
    }
  }
  // x <- A^{-1} x.
  void Solve(double* x) const {
    ForwardSolve(x);
    BackSolve(x);
  }
  void Solve(Vec6& x) const { Solve(x.data()); }
  // Every column of X (column-major 6x6): X <- A^{-1} X.
  void Solve(Mat6& x) const {
    for (int c = 0; c < 6; ++c) Solve(x.data() + 6 * c);
  }
};

}  // namespace cablepath
