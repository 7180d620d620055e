// Bounded, constrained minimisation of a function of several parameters with NLopt, from
// seeded multi-starts in parallel (one NLopt object per start, each start in one thread, so
// the results do not depend on the thread count). The function is plain: tests pass
// closed-form ones; optim/design.cpp and optim/calibrate.cpp bind it to the simulator.
#pragma once

#include "nlopt_checked.hpp"
#include "study.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace jumpsim::optim {

// What one evaluation gives: the objective (to minimise) and the constraint values
// (g_i <= 0 is feasible), or a failure (a simulation that failed, an output that is NaN).
struct Evaluation {
  bool ok = true;
  double objective = 0;
  std::vector<double> constraints;
  std::vector<double> outputs;  // values the history reports (the outputs behind objective and constraints)
  std::string status = "ok", message;
};
using Problem = std::function<Evaluation(const std::vector<double>& x)>;  // thread-safe

struct Record {  // one evaluation, for the history
  std::uint64_t start = 0;
  int index = 0;
  std::vector<double> x;
  Evaluation evaluation;
  double objective_seen = 0;  // what NLopt was given (a penalty at a failed point)
  const char* role = "";      // least squares: "start", "trial" or "jacobian"
};

struct StartReport {
  std::uint64_t start = 0;
  std::vector<double> x0;
  std::vector<double> x;       // the best feasible point of this start (or the least infeasible)
  double objective = 0;        // its objective (NaN if every evaluation failed)
  double max_violation = 0;    // largest g_i there (<= constraint_tol: feasible)
  bool feasible = false;
  int evaluations = 0, failures = 0;
  int restarts = 0;            // rounds after the first that were run (SearchSpec::restarts)
  nlopt_result code = NLOPT_FAILURE;
  std::string result;          // the code in words, with the reason for a forced stop
};

struct MinimizeReport {
  std::vector<StartReport> starts;
  std::vector<Record> history;  // start by start, in evaluation order
  int best = -1;                // index into starts: feasible, lowest objective (ties: first start)
  long evaluations = 0, failures = 0;
  bool interrupted = false;     // stopped by `stop`: the starts report their best so far
};

struct MinimizeSettings {
  SearchSpec search;
  unsigned constraints = 0;
  int threads = 0;  // 0: OpenMP's default
  // Set (by a signal handler) to stop every start at its next evaluation, keeping the best so far.
  const std::atomic<bool>* stop = nullptr;
};

// Start 0 is the parameters' start values; start i > 0 draws each parameter uniformly in
// its bounds from std::mt19937_64 seeded with sweep::point_seed(seed, i).
std::vector<double> start_point(const SearchSpec& search, std::uint64_t start);

// Failed evaluations get a penalty (FailurePolicy) so that NLopt moves away; after
// max_consecutive failures in a row the start is stopped (NLOPT_FORCED_STOP, reported).
// An exception thrown by the problem becomes an EvaluationError naming the start and point.
MinimizeReport minimize(const MinimizeSettings& settings, const Problem& problem);

}  // namespace jumpsim::optim
