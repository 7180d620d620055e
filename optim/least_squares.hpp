// Bounded nonlinear least squares on Ceres Solver's trust region (Levenberg-Marquardt or
// dogleg) for residuals that come from simulations. The Jacobian is taken by finite
// differences, every column's point in one batch that the caller evaluates in parallel, so a
// Jacobian of n parameters costs one parallel batch of n (forward) or 2n (central) residual
// evaluations. A failed evaluation at a trial point is a step Ceres rejects (it shrinks the
// region); a failed column point falls back to the other side, and a parameter whose failed
// side lies where descent would move it, or that has no side left, is held for that step. Each start is one Ceres solve, the starts run
// one after the other (their batches are the parallel part) and Ceres runs on one thread, so the
// result does not depend on the thread count.
#pragma once

#include "minimize.hpp"
#include "study.hpp"

#include <Eigen/Core>

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace jumpsim::optim {

// One point's residual vector (already weighted: sqrt(weight) x target residual), or a failure.
struct ResidualEvaluation {
  bool ok = true;
  std::vector<double> residuals;
  std::vector<double> outputs;  // what the history reports beside them
  std::string status = "ok", message;
};
// Evaluates every point (in parameter space x, not u); thread-safe results in the points' order,
// each depending only on its own point.
using ResidualBatch = std::function<std::vector<ResidualEvaluation>(const std::vector<std::vector<double>>& points)>;

struct LeastSquaresStart {
  std::uint64_t start = 0;
  std::vector<double> x0, x;
  double objective = 0;  // sum of squared residuals at x (NaN if the start point failed)
  int iterations = 0, successful_steps = 0, unsuccessful_steps = 0;
  int evaluations = 0, failures = 0;         // residual vectors computed, and those that failed
  int jacobians = 0;
  // Jacobian columns taken on one side because the other failed, and columns held (zero) at a
  // wall (see StartProblem::jacobian in least_squares.cpp); summed over the start's Jacobians.
  int one_sided_columns = 0, held_columns = 0;
  std::string termination;                   // Ceres' TerminationType ("CONVERGENCE", ...)
  std::string message;                       // Ceres' summary message, or why the start failed
  Eigen::MatrixXd jacobian_u;                // d residual / d u at x (m x n); empty if none
};

struct LeastSquaresReport {
  std::vector<LeastSquaresStart> starts;
  std::vector<Record> history;  // start by start, in evaluation order; role: start, trial, jacobian
  int best = -1;                // the lowest objective (ties: first start)
  long evaluations = 0, failures = 0;
  bool interrupted = false;
  std::vector<double> steps;    // the finite-difference step of each parameter, in x
};

// Minimises the sum of squared residuals over the search's parameters within their bounds,
// from search.starts starts (start_point()), with `residual_count` residuals a point.
LeastSquaresReport least_squares(const SearchSpec& search, const LeastSquaresSpec& spec, std::size_t residual_count,
                                 const ResidualBatch& batch, const std::atomic<bool>* stop = nullptr);

}  // namespace jumpsim::optim
