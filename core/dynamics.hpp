// Constrained dynamics on maximal coordinates:
//   M a = f(q, v) + J^T lambda,   J a + gamma = 0
// solved through the Schur complement (J M^-1 J^T) lambda = -gamma - J M^-1 f, which is
// small (one row per constraint) and symmetric positive definite when the rows are
// independent. The same operator gives the mass-weighted (kinetic-energy metric)
// projections onto the constraint manifold and the plastic impact impulses.
#pragma once

#include "kinematics.hpp"
#include "workspace.hpp"

#include <Eigen/Core>

namespace jumpsim {

// A small symmetric positive definite A (m x m, column-major, its upper triangle read) =
// U^T D U in place, inv_pivot = 1 / D; false if it is singular or not positive definite.
// Then solve_ldlt gives x <- A^-1 x. The kernels of every Schur complement here.
bool factorize_ldlt(double* A, double* inv_pivot, int m);
void solve_ldlt(const double* U, const double* inv_pivot, int m, double* x);

// Fills ws.f, ws.a, ws.lambda and ws.dissipation for state (q, v). Allocation-free.
// Returns false if the constraint rows are degenerate (singular Schur complement).
bool solve_dynamics(Workspace& ws, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
// The same with the body rotations at q already computed.
bool solve_dynamics(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

// Only the constraint forces: ws.f, ws.lambda and ws.dissipation as solve_dynamics gives
// them, ws.a left holding M^-1 f (what the guards need, a row solve cheaper).
bool solve_constraint_forces(Workspace& ws, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

// Newton iterations that move q the least (in the mass metric) onto c(q) = 0; returns the
// final max-norm residual. Allocation-free.
double project_positions(Workspace& ws, Eigen::VectorXd& q, double tol, int max_iter = 8);

// Removes the velocity component that violates J v = 0 (mass-metric projection), using
// the Jacobian at q. Allocation-free.
void project_velocities(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v);

// Both at once, as after every integration step: Newton on the positions (usually one
// step, the drift being at the integration tolerance) and the velocity projection with the
// same factorisation. Allocation-free.
void project_state(Workspace& ws, Eigen::VectorXd& q, Eigen::VectorXd& v, double tol);

// Same linear projection applied to an error vector (for CVODE's error estimate).
void project_tangent(Workspace& ws, Eigen::Ref<Eigen::VectorXd> x);

// Plastic impact on the current rows: v+ = v- + M^-1 J^T P with J v+ = 0; writes P (one
// impulse per row, N s or N m s) to ws.lambda.
void apply_impulse(Workspace& ws, const Eigen::VectorXd& q, Eigen::VectorXd& v);

// Degrees of freedom left by the rows [0, rows) at q. All rows of the mode, independent: from
// the factorisation of the Schur complement (no allocation; overwrites ws.constraints);
// otherwise rank-revealing (allocates).
int free_dof(Workspace& ws, const Eigen::VectorXd& q, int rows);

}  // namespace jumpsim
