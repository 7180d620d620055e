// NLopt through its C API with every return code checked: a failing call throws NloptError
// naming the function and the code in words. Objective and constraint callbacks may throw;
// the exception is kept, NLopt is told to stop (nlopt_force_stop) and optimize() rethrows it.
#pragma once

#include <nlopt.h>

#include <exception>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace jumpsim::optim {

struct NloptError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An exception thrown while evaluating a point inside an optimisation, naming the point.
struct EvaluationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "LN_BOBYQA" -> the algorithm; nullopt for an unknown name.
std::optional<nlopt_algorithm> algorithm_from_name(const std::string& name);
std::string algorithm_name(nlopt_algorithm a);       // "LN_BOBYQA"
bool is_derivative_free(nlopt_algorithm a);          // no gradient needed (jumpsim has none)
bool needs_local_algorithm(nlopt_algorithm a);       // AUGLAG and MLSL wrap a local optimiser
bool is_global(nlopt_algorithm a);                   // GN_*, G_MLSL*, GD_*
std::string algorithm_names(bool derivative_free_only);  // "LN_BOBYQA, LN_COBYLA, ..." for messages

// "xtol_abs reached: ..." etc.: the code and what it means.
std::string result_code_name(nlopt_result r);  // "NLOPT_XTOL_REACHED"
std::string result_words(nlopt_result r);      // "stopped: the step in x fell below xtol"
inline bool is_success(nlopt_result r) { return r > 0; }

// Throws NloptError("<function>: <code in words>[: NLopt's message]") unless r > 0.
void check(nlopt_result r, const char* function, nlopt_opt opt = nullptr);

struct StopCriteria {
  double xtol_rel = 0, ftol_rel = 0, ftol_abs = 0, maxtime = 0;
  std::vector<double> xtol_abs;  // per dimension; empty: none
  int maxeval = 0;
  std::optional<double> stopval;
};

// f(x) for the objective, g(x) <= 0 for each constraint: all computed together by one call
// that returns the objective and writes the constraint values.
using Evaluate = std::function<double(const std::vector<double>& x, std::vector<double>& constraints)>;

struct Outcome {
  nlopt_result code = NLOPT_FAILURE;
  std::vector<double> x;
  double value = 0;
  int evaluations = 0;
};

// One NLopt problem (one object per thread: it is not shared).
class Optimizer {
 public:
  Optimizer(nlopt_algorithm algorithm, unsigned dimension);
  ~Optimizer();
  Optimizer(const Optimizer&) = delete;
  Optimizer& operator=(const Optimizer&) = delete;

  void set_bounds(const std::vector<double>& lower, const std::vector<double>& upper);
  void set_stop(const StopCriteria& stop);
  // Fixes the initial step; without it every optimize() takes NLopt's default at its start,
  // kept off zero next to a bound (set_step_for).
  void set_initial_step(const std::vector<double>& dx);
  void set_local(nlopt_algorithm local, const StopCriteria& stop);
  // Minimises f; `constraints` inequality constraints g_i(x) <= tolerance.
  void set_problem(Evaluate f, unsigned constraints, double tolerance);
  // Starts at x. A forced stop from stop_now() comes back as NLOPT_FORCED_STOP; an exception
  // thrown by the problem is rethrown here.
  Outcome optimize(std::vector<double> x);
  // From inside the problem: ask NLopt to stop after this evaluation.
  void stop_now();

 private:
  static double objective_trampoline(unsigned n, const double* x, double* grad, void* data);
  static void constraints_trampoline(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data);
  double evaluate_at(const double* x);
  void set_step_for(const std::vector<double>& x);

  nlopt_opt opt_ = nullptr;
  nlopt_opt local_ = nullptr;
  unsigned n_;
  Evaluate f_;
  unsigned m_ = 0;
  std::vector<double> x_, g_;       // last point evaluated and its constraints
  std::vector<double> last_x_;
  bool have_last_ = false;
  double last_f_ = 0;
  int evaluations_ = 0;
  bool own_step_ = false;  // set_initial_step was called
  std::exception_ptr error_;
};

}  // namespace jumpsim::optim
