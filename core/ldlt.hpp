// The LDL^T kernels of the small symmetric positive definite systems: the Schur complements
// of the constraint rows and the joint-space mass matrices.
#pragma once

#include <algorithm>
#include <cmath>

namespace jumpsim {

// The triangular kernels take the size as a template argument up to kFixedRows, so that
// their short loops unroll completely: at ten-odd rows the loop control and the mispredicted
// exits of the triangular loops cost as much as the arithmetic. M = 0: any size.
constexpr int kFixedRows = 16;

// A (upper triangle, column-major m x m) = U^T D U in place: U unit upper triangular in the
// strict upper triangle, inv_pivot = 1 / D. No square roots, and the one division per column
// is needed only by the next column's diagonal, so it overlaps that column's other entries
// (a Cholesky factor's square root and division lie on the critical path of every column).
template <int M>
bool ldlt_factorize(double* U, double* inv_pivot, int rows) {
  const int m = M > 0 ? M : rows;
  double max_diagonal = 0, min_pivot = HUGE_VAL;
  for (int i = 0; i < m; ++i) max_diagonal = std::max(max_diagonal, U[i + i * m]);
#pragma GCC unroll 16
  for (int j = 0; j < m; ++j) {
    double* uj = U + j * m;
#pragma GCC unroll 16
    for (int i = 0; i < j; ++i) {  // w_i = D_i U(i, j) = A(i, j) - sum_k<i U(k, i) w_k
      const double* ui = U + i * m;
      double s = uj[i];
#pragma GCC unroll 16
      for (int k = 0; k < i; ++k) s -= ui[k] * uj[k];
      uj[i] = s;
    }
    double d = uj[j];  // D_j = A(j, j) - sum_k<j w_k^2 / D_k
#pragma GCC unroll 16
    for (int k = 0; k < j; ++k) {
      const double u = uj[k] * inv_pivot[k];
      d -= u * uj[k];
      uj[k] = u;
    }
    if (!(d > 0)) return false;
    min_pivot = std::min(min_pivot, d);
    inv_pivot[j] = 1.0 / d;
  }
  // Dependent rows show up as a vanishing pivot.
  return min_pivot > 1e-13 * max_diagonal;
}

// x <- (U^T D U)^-1 x.
template <int M>
void ldlt_solve(const double* U, const double* inv_pivot, int rows, double* x) {
  const int m = M > 0 ? M : rows;
#pragma GCC unroll 16
  for (int i = 0; i < m; ++i) {  // U^T y = x, then y <- D^-1 y
    const double* ui = U + i * m;
    double s = x[i];
#pragma GCC unroll 16
    for (int k = 0; k < i; ++k) s -= ui[k] * x[k];
    x[i] = s;
  }
#pragma GCC unroll 16
  for (int i = 0; i < m; ++i) x[i] *= inv_pivot[i];
#pragma GCC unroll 16
  for (int i = m - 1; i >= 0; --i) {  // U x = y, column by column
    const double* ui = U + i * m;
#pragma GCC unroll 16
    for (int k = 0; k < i; ++k) x[k] -= ui[k] * x[i];
  }
}

}  // namespace jumpsim
