#include "dynamics.hpp"

#include "forces.hpp"
#include "kinematics.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <utility>

namespace jumpsim {

namespace {

// The Schur complement is small (rows ~ 10-14) and changes at every evaluation: plain loops
// over the workspace's buffers, with J's sparsity, cost a fraction of Eigen's dynamic-size
// products and factorisation at this size. J is column-major (rows x n), so a body's three
// columns are contiguous over the rows.

// The triangular kernels take the size as a template argument up to kFixedRows, so that
// their short loops unroll completely: at ten-odd rows the loop control and the mispredicted
// exits of the triangular loops cost as much as the arithmetic. M = 0: any size.
constexpr int kFixedRows = 16;

// A (upper triangle, column-major m x m) = U^T D U in place: U unit upper triangular in the
// strict upper triangle, inv_pivot = 1 / D. No square roots, and the one division per column
// is needed only by the next column's diagonal, so it overlaps that column's other entries
// (a Cholesky factor's square root and division lie on the critical path of every column).
template <int M>
bool ldlt(double* U, double* inv_pivot, int rows) {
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
void solve(const double* U, const double* inv_pivot, int rows, double* x) {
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

template <int... Sizes>
bool ldlt_dispatch(std::integer_sequence<int, Sizes...>, double* U, double* inv_pivot, int m) {
  bool ok = false;
  const bool fixed = ((m == Sizes + 1 && (ok = ldlt<Sizes + 1>(U, inv_pivot, m), true)) || ...);
  return fixed ? ok : ldlt<0>(U, inv_pivot, m);
}
bool ldlt_any_size(double* U, double* inv_pivot, int m) {
  return ldlt_dispatch(std::make_integer_sequence<int, kFixedRows>(), U, inv_pivot, m);
}

template <int... Sizes>
void solve_dispatch(std::integer_sequence<int, Sizes...>, const double* U, const double* inv_pivot, int m, double* x) {
  if (!((m == Sizes + 1 && (solve<Sizes + 1>(U, inv_pivot, m, x), true)) || ...)) solve<0>(U, inv_pivot, m, x);
}
void solve_any_size(const double* U, const double* inv_pivot, int m, double* x) {
  solve_dispatch(std::make_integer_sequence<int, kFixedRows>(), U, inv_pivot, m, x);
}

// A = J M^-1 J^T, factorised in place as A = U^T D U (U = L^T unit upper triangular, column i
// of U holding row i of L, so that every inner product runs over contiguous memory);
// ws.inv_pivot gets 1 / D(i, i). M is block-diagonal per body and a row touches at most four
// bodies, so A is summed body by body over the rows that involve each.
bool factorize(Workspace& ws) {
  const int m = ws.layout.rows;
  if (m == 0) return true;
  const double* J = ws.constraints.J.data();
  double* U = ws.A.data();
  std::fill(U, U + m * m, 0.0);
  for (std::size_t b = 0; b < ws.rows_of_body.size(); ++b) {
    const std::vector<int>& rows = ws.rows_of_body[b];
    const int c = 3 * static_cast<int>(b);
    const double *J0 = J + c * m, *J1 = J0 + m, *J2 = J1 + m;
    const double w0 = ws.inv_mass[c], w1 = ws.inv_mass[c + 1], w2 = ws.inv_mass[c + 2];
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const int ri = rows[i];
      const double a0 = J0[ri], a1 = J1[ri], a2 = J2[ri];
      double* column = U + ri * m;  // rows ascending: (rows[j], rows[i]) is in the upper triangle
      for (std::size_t j = 0; j <= i; ++j) {
        const int rj = rows[j];
        column[rj] += a0 * (w0 * J0[rj]) + a1 * (w1 * J1[rj]) + a2 * (w2 * J2[rj]);
      }
    }
  }
  return ldlt_any_size(U, ws.inv_pivot.data(), m);
}

// x <- A^-1 x with the factorisation of the last factorize().
void solve_schur(const Workspace& ws, double* x) { solve_any_size(ws.A.data(), ws.inv_pivot.data(), ws.layout.rows, x); }

// out = J x (x of size n).
void multiply_jacobian(const Workspace& ws, const double* x, double* out) {
  const int m = ws.layout.rows;
  const double* J = ws.constraints.J.data();
  std::fill(out, out + m, 0.0);
  for (std::size_t b = 0; b < ws.rows_of_body.size(); ++b) {
    const int c = 3 * static_cast<int>(b);
    const double *J0 = J + c * m, *J1 = J0 + m, *J2 = J1 + m;
    const double x0 = x[c], x1 = x[c + 1], x2 = x[c + 2];
    for (int r : ws.rows_of_body[b]) out[r] += J0[r] * x0 + J1[r] * x1 + J2[r] * x2;
  }
}

// x += scale M^-1 J^T y (y of size rows): the response of the coordinates to row impulses.
void add_response(const Workspace& ws, const double* y, double scale, double* x) {
  const int m = ws.layout.rows;
  const double* J = ws.constraints.J.data();
  for (std::size_t b = 0; b < ws.rows_of_body.size(); ++b) {
    const int c = 3 * static_cast<int>(b);
    const double *J0 = J + c * m, *J1 = J0 + m, *J2 = J1 + m;
    double s0 = 0, s1 = 0, s2 = 0;
    for (int r : ws.rows_of_body[b]) {
      s0 += J0[r] * y[r];
      s1 += J1[r] * y[r];
      s2 += J2[r] * y[r];
    }
    x[c] += scale * ws.inv_mass[c] * s0;
    x[c + 1] += scale * ws.inv_mass[c + 1] * s1;
    x[c + 2] += scale * ws.inv_mass[c + 2] * s2;
  }
}

// The mass-metric projection x <- x - M^-1 J^T A^-1 J x with the current factorisation.
void remove_row_component(Workspace& ws, double* x) {
  multiply_jacobian(ws, x, ws.row_scratch.data());
  solve_schur(ws, ws.row_scratch.data());
  add_response(ws, ws.row_scratch.data(), -1.0, x);
}

}  // namespace

bool solve_dynamics(Workspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  return solve_dynamics(ws, Rotations(q), q, v);
}

bool solve_constraint_forces(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  ws.dissipation = applied_forces(*ws.model, R, q, v, ws.f);
  ws.a = ws.inv_mass.cwiseProduct(ws.f);
  if (ws.layout.rows == 0) return true;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, R, q, v, ws.constraints);
  if (!factorize(ws)) return false;
  // A lambda = -gamma - J M^-1 f
  multiply_jacobian(ws, ws.a.data(), ws.lambda.data());
  for (int i = 0; i < ws.layout.rows; ++i) ws.lambda[i] = -ws.constraints.gamma[i] - ws.lambda[i];
  solve_schur(ws, ws.lambda.data());
  return true;
}

bool solve_dynamics(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  if (!solve_constraint_forces(ws, R, q, v)) return false;
  if (ws.layout.rows > 0) add_response(ws, ws.lambda.data(), 1.0, ws.a.data());
  return true;
}

double project_positions(Workspace& ws, Eigen::VectorXd& q, double tol, int max_iter) {
  if (ws.layout.rows == 0) return 0;
  double residual = 0;
  for (int it = 0; it <= max_iter; ++it) {
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, ws.v, ws.constraints);
    residual = ws.constraints.c.cwiseAbs().maxCoeff();
    if (residual <= tol || it == max_iter) break;
    if (!factorize(ws)) break;
    ws.row_scratch = ws.constraints.c;
    solve_schur(ws, ws.row_scratch.data());
    add_response(ws, ws.row_scratch.data(), -1.0, q.data());
  }
  return residual;
}

void project_velocities(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v) {
  if (ws.layout.rows == 0) return;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
  if (!factorize(ws)) return;
  remove_row_component(ws, v.data());
}

void project_state(Workspace& ws, Eigen::VectorXd& q, Eigen::VectorXd& v, double tol) {
  if (ws.layout.rows == 0) return;
  for (int it = 0; it < 8; ++it) {
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
    if (!factorize(ws)) return;
    const double residual = ws.constraints.c.cwiseAbs().maxCoeff();
    if (residual > tol) {
      ws.row_scratch = ws.constraints.c;
      solve_schur(ws, ws.row_scratch.data());
      add_response(ws, ws.row_scratch.data(), -1.0, q.data());
    }
    // Newton converges quadratically from a drift of ~tolerance: after one step the
    // residual is far below tol, and the Jacobian at the old q serves the velocities.
    if (residual <= 1e3 * tol || residual <= tol) break;
  }
  remove_row_component(ws, v.data());
}

void project_tangent(Workspace& ws, Eigen::Ref<Eigen::VectorXd> x) {
  // Uses the factorisation left by the last project_velocities at the same q.
  if (ws.layout.rows == 0) return;
  remove_row_component(ws, x.data());
}

void apply_impulse(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v) {
  if (ws.layout.rows == 0) return;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
  factorize(ws);
  multiply_jacobian(ws, v.data(), ws.lambda.data());
  for (int i = 0; i < ws.layout.rows; ++i) ws.lambda[i] = -ws.lambda[i];
  solve_schur(ws, ws.lambda.data());
  add_response(ws, ws.lambda.data(), 1.0, v.data());
}

int free_dof(Workspace& ws, const Eigen::VectorXd& q, int rows) {
  if (rows == 0) return ws.n;
  if (rows == ws.layout.rows) {  // the usual case, independent rows: J M^-1 J^T factorises
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, ws.v, ws.constraints);
    if (factorize(ws)) return ws.n - rows;
  }
  ConstraintEval ce;
  ce.J.resize(ws.layout.rows, ws.n);
  ce.c.resize(ws.layout.rows);
  ce.gamma.resize(ws.layout.rows);
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, ws.v, ce);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(ce.J.topRows(rows));
  lu.setThreshold(1e-10);
  return ws.n - static_cast<int>(lu.rank());
}

}  // namespace jumpsim
