#include "dynamics.hpp"

#include "forces.hpp"

#include <Eigen/LU>

namespace jumpsim {

namespace {

// Factorises A = J M^-1 J^T (Cholesky) for the rows currently in ws.constraints.J.
// M is block-diagonal per body and a row touches at most four bodies, so A is summed body
// by body over the rows that involve each: a few hundred multiply-adds instead of the
// m^2 n of a dense product.
bool factorize(Workspace& ws) {
  if (ws.layout.rows == 0) return true;
  const Eigen::MatrixXd& J = ws.constraints.J;
  ws.WJt.noalias() = ws.inv_mass.asDiagonal() * J.transpose();
  ws.A.setZero();
  for (std::size_t b = 0; b < ws.rows_of_body.size(); ++b) {
    const std::vector<int>& rows = ws.rows_of_body[b];
    const int c = 3 * static_cast<int>(b);
    for (std::size_t i = 0; i < rows.size(); ++i)
      for (std::size_t j = 0; j <= i; ++j)  // rows ascending: (rows[i], rows[j]) is in the lower triangle
        ws.A(rows[i], rows[j]) += J(rows[i], c) * ws.WJt(c, rows[j]) + J(rows[i], c + 1) * ws.WJt(c + 1, rows[j]) +
                                  J(rows[i], c + 2) * ws.WJt(c + 2, rows[j]);
  }
  ws.llt.compute(ws.A);  // reads the lower triangle
  if (ws.llt.info() != Eigen::Success) return false;
  // Dependent rows show up as a vanishing pivot.
  const double scale = ws.A.diagonal().maxCoeff();
  return ws.llt.matrixLLT().diagonal().cwiseAbs2().minCoeff() > 1e-13 * scale;
}

}  // namespace

bool solve_dynamics(Workspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  ws.dissipation = applied_forces(*ws.model, q, v, ws.f);
  if (ws.layout.rows == 0) {
    ws.a = ws.inv_mass.cwiseProduct(ws.f);
    return true;
  }
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
  if (!factorize(ws)) return false;
  ws.rhs = -ws.constraints.gamma;
  ws.rhs.noalias() -= ws.WJt.transpose() * ws.f;
  ws.lambda = ws.llt.solve(ws.rhs);
  ws.a = ws.inv_mass.cwiseProduct(ws.f);
  ws.a.noalias() += ws.WJt * ws.lambda;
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
    ws.row_scratch = ws.llt.solve(ws.constraints.c);
    q.noalias() -= ws.WJt * ws.row_scratch;
  }
  return residual;
}

void project_velocities(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v) {
  if (ws.layout.rows == 0) return;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
  if (!factorize(ws)) return;
  ws.rhs.noalias() = ws.constraints.J * v;
  ws.row_scratch = ws.llt.solve(ws.rhs);
  v.noalias() -= ws.WJt * ws.row_scratch;
}

void project_state(Workspace& ws, Eigen::VectorXd& q, Eigen::VectorXd& v, double tol) {
  if (ws.layout.rows == 0) return;
  for (int it = 0; it < 8; ++it) {
    evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
    if (!factorize(ws)) return;
    const double residual = ws.constraints.c.cwiseAbs().maxCoeff();
    if (residual > tol) {
      ws.row_scratch = ws.llt.solve(ws.constraints.c);
      q.noalias() -= ws.WJt * ws.row_scratch;
    }
    // Newton converges quadratically from a drift of ~tolerance: after one step the
    // residual is far below tol, and the Jacobian at the old q serves the velocities.
    if (residual <= 1e3 * tol || residual <= tol) break;
  }
  ws.rhs.noalias() = ws.constraints.J * v;
  ws.row_scratch = ws.llt.solve(ws.rhs);
  v.noalias() -= ws.WJt * ws.row_scratch;
}

void project_tangent(Workspace& ws, Eigen::Ref<Eigen::VectorXd> x) {
  // Uses the factorisation left by the last project_velocities at the same q.
  if (ws.layout.rows == 0) return;
  ws.rhs.noalias() = ws.constraints.J * x;
  ws.row_scratch = ws.llt.solve(ws.rhs);
  x.noalias() -= ws.WJt * ws.row_scratch;
}

void apply_impulse(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v) {
  if (ws.layout.rows == 0) return;
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ws.constraints);
  factorize(ws);
  ws.rhs.noalias() = -(ws.constraints.J * v);
  ws.lambda = ws.llt.solve(ws.rhs);
  v.noalias() += ws.WJt * ws.lambda;
}

int free_dof(const Workspace& ws, const Eigen::VectorXd& q, int rows) {
  if (rows == 0) return ws.n;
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
