#include "dynamics.hpp"

#include "forces.hpp"
#include "ldlt.hpp"
#include "kinematics.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace jumpsim {

namespace {

// The Schur complement is small (rows ~ 10-14) and changes at every evaluation: plain loops
// over the workspace's buffers, with J's sparsity, cost a fraction of Eigen's dynamic-size
// products and factorisation at this size. J is column-major (rows x n), so a body's three
// columns are contiguous over the rows.

template <int... Sizes>
bool ldlt_dispatch(std::integer_sequence<int, Sizes...>, double* U, double* inv_pivot, int m) {
  bool ok = false;
  const bool fixed = ((m == Sizes + 1 && (ok = ldlt_factorize<Sizes + 1>(U, inv_pivot, m), true)) || ...);
  return fixed ? ok : ldlt_factorize<0>(U, inv_pivot, m);
}
bool ldlt_any_size(double* U, double* inv_pivot, int m) {
  return ldlt_dispatch(std::make_integer_sequence<int, kFixedRows>(), U, inv_pivot, m);
}

template <int... Sizes>
void solve_dispatch(std::integer_sequence<int, Sizes...>, const double* U, const double* inv_pivot, int m, double* x) {
  if (!((m == Sizes + 1 && (ldlt_solve<Sizes + 1>(U, inv_pivot, m, x), true)) || ...)) ldlt_solve<0>(U, inv_pivot, m, x);
}
void solve_any_size(const double* U, const double* inv_pivot, int m, double* x) {
  solve_dispatch(std::make_integer_sequence<int, kFixedRows>(), U, inv_pivot, m, x);
}

// A constrained system as the kernels below see it: J (rows x 3 blocks, column-major), the
// diagonal of M^-1, which rows involve each block of three coordinates (a body, or a cluster
// of welded bodies), and where to factorise J M^-1 J^T.
struct RowSystem {
  const double* J;
  int rows;
  const std::vector<std::vector<int>>& rows_of_block;
  const double* inv_mass;
  double* A;
  double* inv_pivot;
};

RowSystem whole_system(Workspace& ws) {
  return {ws.constraints.J.data(), ws.layout.rows, ws.rows_of_body, ws.inv_mass.data(), ws.A.data(), ws.inv_pivot.data()};
}

RowSystem merged_system(Workspace& ws) {
  Workspace::Merged& g = ws.merged;
  return {g.constraints.J.data(), g.clusters.rows, g.clusters.rows_of_cluster, g.inv_mass.data(), g.A.data(),
          g.inv_pivot.data()};
}

// A = J M^-1 J^T, factorised in place as A = U^T D U (U = L^T unit upper triangular, column i
// of U holding row i of L, so that every inner product runs over contiguous memory);
// inv_pivot gets 1 / D(i, i). M is block-diagonal and a row touches at most four blocks, so
// A is summed block by block over the rows that involve each.
bool factorize(const RowSystem& S) {
  const int m = S.rows;
  if (m == 0) return true;
  double* U = S.A;
  std::fill(U, U + m * m, 0.0);
  for (std::size_t b = 0; b < S.rows_of_block.size(); ++b) {
    const std::vector<int>& rows = S.rows_of_block[b];
    const int c = 3 * static_cast<int>(b);
    const double *J0 = S.J + c * m, *J1 = J0 + m, *J2 = J1 + m;
    const double w0 = S.inv_mass[c], w1 = S.inv_mass[c + 1], w2 = S.inv_mass[c + 2];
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
  return ldlt_any_size(U, S.inv_pivot, m);
}

// x <- A^-1 x with the factorisation of the last factorize().
void solve_schur(const RowSystem& S, double* x) { solve_any_size(S.A, S.inv_pivot, S.rows, x); }

// out = J x (x of size 3 blocks).
void multiply_jacobian(const RowSystem& S, const double* x, double* out) {
  const int m = S.rows;
  std::fill(out, out + m, 0.0);
  for (std::size_t b = 0; b < S.rows_of_block.size(); ++b) {
    const int c = 3 * static_cast<int>(b);
    const double *J0 = S.J + c * m, *J1 = J0 + m, *J2 = J1 + m;
    const double x0 = x[c], x1 = x[c + 1], x2 = x[c + 2];
    for (int r : S.rows_of_block[b]) out[r] += J0[r] * x0 + J1[r] * x1 + J2[r] * x2;
  }
}

// x += scale M^-1 J^T y (y of size rows): the response of the coordinates to row impulses.
void add_response(const RowSystem& S, const double* y, double scale, double* x) {
  const int m = S.rows;
  for (std::size_t b = 0; b < S.rows_of_block.size(); ++b) {
    const int c = 3 * static_cast<int>(b);
    const double *J0 = S.J + c * m, *J1 = J0 + m, *J2 = J1 + m;
    double s0 = 0, s1 = 0, s2 = 0;
    for (int r : S.rows_of_block[b]) {
      s0 += J0[r] * y[r];
      s1 += J1[r] * y[r];
      s2 += J2[r] * y[r];
    }
    x[c] += scale * S.inv_mass[c] * s0;
    x[c + 1] += scale * S.inv_mass[c + 1] * s1;
    x[c + 2] += scale * S.inv_mass[c + 2] * s2;
  }
}

// The multipliers of A lambda = -gamma - J a_free, a_free = M^-1 f, on the last factorisation.
void solve_multipliers(const RowSystem& S, const double* gamma, const double* a_free, double* lambda) {
  multiply_jacobian(S, a_free, lambda);
  for (int i = 0; i < S.rows; ++i) lambda[i] = -gamma[i] - lambda[i];
  solve_schur(S, lambda);
}

// The mass-metric projection x <- x - M^-1 J^T A^-1 J x with the current factorisation.
void remove_row_component(Workspace& ws, double* x) {
  const RowSystem S = whole_system(ws);
  multiply_jacobian(S, x, ws.row_scratch.data());
  solve_schur(S, ws.row_scratch.data());
  add_response(S, ws.row_scratch.data(), -1.0, x);
}

// Each cluster's mass properties and motion at (q, v), and the applied forces ws.f reduced to
// it: the offsets of its bodies from its CoM, its inertia about that CoM, its angular
// velocity (angular momentum over inertia, the rigid motion nearest to v in the mass metric;
// on the manifold every body's own), the net force and the moment about its CoM.
void gather_clusters(Workspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Workspace::Merged& g = ws.merged;
  const Clusters& C = g.clusters;
  const Model& m = *ws.model;
  for (int k = 0; k < C.count; ++k) {
    const int* body = C.members.data() + C.first[k];
    const int size = C.first[k + 1] - C.first[k];
    const int c = 3 * k;
    if (size == 1) {
      const int b = body[0];
      g.offset[b].setZero();
      g.rate[k] = v[3 * b + 2];
      for (int i = 0; i < 3; ++i) {
        g.inv_mass[c + i] = ws.inv_mass[3 * b + i];
        g.f[c + i] = ws.f[3 * b + i];
      }
      continue;
    }
    double mass = 0;
    Vec2 com = Vec2::Zero(), linear = Vec2::Zero();
    for (int i = 0; i < size; ++i) {
      const int b = body[i];
      mass += m.bodies[b].mass;
      com += m.bodies[b].mass * body_com(q, b);
      linear += m.bodies[b].mass * Vec2(v[3 * b], v[3 * b + 1]);
    }
    com /= mass;
    const Vec2 com_velocity = linear / mass;
    double inertia = 0, angular = 0, moment = 0;
    Vec2 force = Vec2::Zero();
    for (int i = 0; i < size; ++i) {
      const int b = body[i];
      const Vec2 r = body_com(q, b) - com, fb(ws.f[3 * b], ws.f[3 * b + 1]);
      g.offset[b] = r;
      inertia += m.bodies[b].inertia + m.bodies[b].mass * r.squaredNorm();
      angular += m.bodies[b].inertia * v[3 * b + 2] +
                 m.bodies[b].mass * cross(r, Vec2(v[3 * b], v[3 * b + 1]) - com_velocity);
      force += fb;
      moment += ws.f[3 * b + 2] + cross(r, fb);
    }
    g.rate[k] = angular / inertia;
    g.inv_mass[c] = g.inv_mass[c + 1] = 1.0 / mass;
    g.inv_mass[c + 2] = 1.0 / inertia;
    g.f[c] = force.x();
    g.f[c + 1] = force.y();
    g.f[c + 2] = moment;
  }
}

// solve_constraint_forces (accelerations = false) or solve_dynamics on the merged system; the
// multipliers of the dropped rows are not computed (NaN).
bool solve_merged(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                  bool accelerations) {
  Workspace::Merged& g = ws.merged;
  const Clusters& C = g.clusters;
  gather_clusters(ws, q, v);
  evaluate_merged_constraints(*ws.model, ws.mode, ws.layout, R, q, {&C, g.offset.data(), g.rate.data()}, g.constraints);
  const RowSystem S = merged_system(ws);
  if (!factorize(S)) return false;
  g.a = g.inv_mass.cwiseProduct(g.f);
  solve_multipliers(S, g.constraints.gamma.data(), g.a.data(), g.lambda.data());
  for (int r = 0; r < ws.layout.rows; ++r)
    ws.lambda[r] = C.row[r] >= 0 ? g.lambda[C.row[r]] : std::numeric_limits<double>::quiet_NaN();
  if (!accelerations) return true;
  add_response(S, g.lambda.data(), 1.0, g.a.data());
  // Every body moves with its cluster: a = a_cluster + alpha x r - omega^2 r.
  for (std::size_t b = 0; b < ws.model->bodies.size(); ++b) {
    const int c = 3 * C.of_body[b];
    const Vec2& r = g.offset[b];
    const double alpha = g.a[c + 2], w2 = g.rate[C.of_body[b]] * g.rate[C.of_body[b]];
    ws.a[3 * b] = g.a[c] - alpha * r.y() - w2 * r.x();
    ws.a[3 * b + 1] = g.a[c + 1] + alpha * r.x() - w2 * r.y();
    ws.a[3 * b + 2] = alpha;
  }
  return true;
}

}  // namespace

bool factorize_ldlt(double* A, double* inv_pivot, int m) { return ldlt_any_size(A, inv_pivot, m); }
void solve_ldlt(const double* U, const double* inv_pivot, int m, double* x) { solve_any_size(U, inv_pivot, m, x); }

bool solve_dynamics(Workspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  return solve_dynamics(ws, Rotations(q), q, v);
}

namespace {

// The constraint forces (and with accelerations, the accelerations) at (q, v): on the merged
// system while welds merge bodies, where the applied forces leave out the springs inside a
// cluster (they cancel on it), else on the whole one.
bool solve_forces(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v, bool accelerations) {
  const bool merged = ws.layout.rows > 0 && ws.merged.clusters.merges();
  ws.dissipation = applied_forces(*ws.model, R, q, v, ws.f, merged ? ws.merged.clusters.of_body.data() : nullptr);
  if (merged) return solve_merged(ws, R, q, v, accelerations);
  ws.a = ws.inv_mass.cwiseProduct(ws.f);
  if (ws.layout.rows == 0) return true;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, R, q, v, ws.constraints);
  const RowSystem S = whole_system(ws);
  if (!factorize(S)) return false;
  solve_multipliers(S, ws.constraints.gamma.data(), ws.a.data(), ws.lambda.data());
  if (accelerations) add_response(S, ws.lambda.data(), 1.0, ws.a.data());
  return true;
}

}  // namespace

bool solve_constraint_forces(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  return solve_forces(ws, R, q, v, false);
}

bool solve_dynamics(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  return solve_forces(ws, R, q, v, true);
}

double project_positions(Workspace& ws, Eigen::VectorXd& q, double tol, int max_iter) {
  if (ws.layout.rows == 0) return 0;
  double residual = 0;
  for (int it = 0; it <= max_iter; ++it) {
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, ws.v, ws.constraints);
    residual = ws.constraints.c.cwiseAbs().maxCoeff();
    if (residual <= tol || it == max_iter) break;
    const RowSystem S = whole_system(ws);
    if (!factorize(S)) break;
    ws.row_scratch = ws.constraints.c;
    solve_schur(S, ws.row_scratch.data());
    add_response(S, ws.row_scratch.data(), -1.0, q.data());
  }
  return residual;
}

void project_velocities(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v) {
  if (ws.layout.rows == 0) return;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
  if (!factorize(whole_system(ws))) return;
  remove_row_component(ws, v.data());
}

void project_state(Workspace& ws, Eigen::VectorXd& q, Eigen::VectorXd& v, double tol) {
  if (ws.layout.rows == 0) return;
  for (int it = 0; it < 8; ++it) {
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
    const RowSystem S = whole_system(ws);
    if (!factorize(S)) return;
    const double residual = ws.constraints.c.cwiseAbs().maxCoeff();
    if (residual > tol) {
      ws.row_scratch = ws.constraints.c;
      solve_schur(S, ws.row_scratch.data());
      add_response(S, ws.row_scratch.data(), -1.0, q.data());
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
  const RowSystem S = whole_system(ws);
  factorize(S);
  multiply_jacobian(S, v.data(), ws.lambda.data());
  for (int i = 0; i < ws.layout.rows; ++i) ws.lambda[i] = -ws.lambda[i];
  solve_schur(S, ws.lambda.data());
  add_response(S, ws.lambda.data(), 1.0, v.data());
}

int free_dof(Workspace& ws, const Eigen::VectorXd& q, int rows) {
  if (rows == 0) return ws.n;
  if (rows == ws.layout.rows) {  // the usual case, independent rows: J M^-1 J^T factorises
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, ws.v, ws.constraints);
    if (factorize(whole_system(ws))) return ws.n - rows;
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
