#include "nlopt_checked.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace jumpsim::optim {

std::optional<nlopt_algorithm> algorithm_from_name(const std::string& name) {
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a)
    if (name == nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a))) return static_cast<nlopt_algorithm>(a);
  return std::nullopt;
}

std::string algorithm_name(nlopt_algorithm a) { return nlopt_algorithm_to_string(a); }

namespace {
// NLopt's names: {G,L}{N,D}_NAME for global/local, no-derivative/derivative; wrappers
// (AUGLAG*, G_MLSL*) take the derivative needs of their local optimiser.
std::string prefix(nlopt_algorithm a) {
  const std::string n = algorithm_name(a);
  const auto underscore = n.find('_');
  return underscore == std::string::npos ? n : n.substr(0, underscore);
}
}  // namespace

bool is_derivative_free(nlopt_algorithm a) {
  const std::string p = prefix(a);
  return p != "LD" && p != "GD";
}

bool needs_local_algorithm(nlopt_algorithm a) {
  switch (a) {
    case NLOPT_AUGLAG:
    case NLOPT_AUGLAG_EQ:
    case NLOPT_G_MLSL:
    case NLOPT_G_MLSL_LDS:
      return true;
    default:
      return false;
  }
}

bool is_global(nlopt_algorithm a) {
  const std::string p = prefix(a);
  return p == "GN" || p == "GD" || p == "G";
}

std::string algorithm_names(bool derivative_free_only) {
  std::string out;
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const auto a = static_cast<nlopt_algorithm>(i);
    if (derivative_free_only && !is_derivative_free(a)) continue;
    out += (out.empty() ? "" : ", ") + algorithm_name(a);
  }
  return out;
}

std::string result_code_name(nlopt_result r) { return std::string("NLOPT_") + nlopt_result_to_string(r); }

std::string result_words(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "success: the objective reached stopval";
    case NLOPT_FTOL_REACHED: return "success: the change in the objective fell below ftol";
    case NLOPT_XTOL_REACHED: return "success: the step in the parameters fell below xtol";
    case NLOPT_MAXEVAL_REACHED: return "stopped: maxeval evaluations were spent";
    case NLOPT_MAXTIME_REACHED: return "stopped: maxtime ran out";
    case NLOPT_FAILURE: return "failure (generic)";
    case NLOPT_INVALID_ARGS: return "failure: invalid arguments";
    case NLOPT_OUT_OF_MEMORY: return "failure: out of memory";
    case NLOPT_ROUNDOFF_LIMITED: return "failure: roundoff errors limited progress (the result may still be useful)";
    case NLOPT_FORCED_STOP: return "stopped: forced stop";
    default: return "unknown NLopt result " + std::to_string(static_cast<int>(r));
  }
}

void check(nlopt_result r, const char* function, nlopt_opt opt) {
  if (r > 0) return;
  std::string what = std::string(function) + ": " + result_words(r);
  if (opt) {
    if (const char* msg = nlopt_get_errmsg(opt); msg && *msg) what += ": " + std::string(msg);
  }
  throw NloptError(what);
}

Optimizer::Optimizer(nlopt_algorithm algorithm, unsigned dimension) : n_(dimension) {
  opt_ = nlopt_create(algorithm, dimension);
  if (!opt_) throw NloptError("nlopt_create: failure: could not create " + algorithm_name(algorithm) + " in " + std::to_string(dimension) + " dimensions");
}

Optimizer::~Optimizer() {
  if (local_) nlopt_destroy(local_);
  nlopt_destroy(opt_);
}

void Optimizer::set_bounds(const std::vector<double>& lower, const std::vector<double>& upper) {
  check(nlopt_set_lower_bounds(opt_, lower.data()), "nlopt_set_lower_bounds", opt_);
  check(nlopt_set_upper_bounds(opt_, upper.data()), "nlopt_set_upper_bounds", opt_);
}

namespace {
void apply_stop(nlopt_opt o, const StopCriteria& s) {
  if (s.xtol_rel > 0) check(nlopt_set_xtol_rel(o, s.xtol_rel), "nlopt_set_xtol_rel", o);
  if (!s.xtol_abs.empty()) check(nlopt_set_xtol_abs(o, s.xtol_abs.data()), "nlopt_set_xtol_abs", o);
  if (s.ftol_rel > 0) check(nlopt_set_ftol_rel(o, s.ftol_rel), "nlopt_set_ftol_rel", o);
  if (s.ftol_abs > 0) check(nlopt_set_ftol_abs(o, s.ftol_abs), "nlopt_set_ftol_abs", o);
  if (s.maxeval > 0) check(nlopt_set_maxeval(o, s.maxeval), "nlopt_set_maxeval", o);
  if (s.maxtime > 0) check(nlopt_set_maxtime(o, s.maxtime), "nlopt_set_maxtime", o);
  if (s.stopval) check(nlopt_set_stopval(o, *s.stopval), "nlopt_set_stopval", o);
}
}  // namespace

void Optimizer::set_stop(const StopCriteria& stop) { apply_stop(opt_, stop); }

void Optimizer::set_initial_step(const std::vector<double>& dx) {
  check(nlopt_set_initial_step(opt_, dx.data()), "nlopt_set_initial_step", opt_);
  own_step_ = true;
}

// NLopt's default initial step at x is a quarter of the bounds' range, or 3/4 of the distance
// to the nearer bound when that is smaller: from a point a rounding error inside a bound (a
// restart from a best point that converged onto it) the step is a rounding error too, and
// Nelder-Mead refuses the flat simplex (NLOPT_FAILURE). So each step is kept at least
// kMinStepFraction of its range; the simplex then goes inward from the bound.
void Optimizer::set_step_for(const std::vector<double>& x) {
  constexpr double kMinStepFraction = 1e-6;
  check(nlopt_set_default_initial_step(opt_, x.data()), "nlopt_set_default_initial_step", opt_);
  std::vector<double> dx(n_);
  check(nlopt_get_initial_step(opt_, x.data(), dx.data()), "nlopt_get_initial_step", opt_);
  std::vector<double> lower(n_), upper(n_);
  check(nlopt_get_lower_bounds(opt_, lower.data()), "nlopt_get_lower_bounds", opt_);
  check(nlopt_get_upper_bounds(opt_, upper.data()), "nlopt_get_upper_bounds", opt_);
  for (unsigned i = 0; i < n_; ++i) {
    const double range = upper[i] - lower[i];
    if (std::isfinite(range) && range > 0) dx[i] = std::max(std::abs(dx[i]), kMinStepFraction * range);
  }
  check(nlopt_set_initial_step(opt_, dx.data()), "nlopt_set_initial_step", opt_);
}

void Optimizer::set_local(nlopt_algorithm local, const StopCriteria& stop) {
  if (local_) nlopt_destroy(local_);
  local_ = nlopt_create(local, n_);
  if (!local_) throw NloptError("nlopt_create: failure: could not create the local optimiser " + algorithm_name(local));
  apply_stop(local_, stop);
  check(nlopt_set_local_optimizer(opt_, local_), "nlopt_set_local_optimizer", opt_);
}

void Optimizer::set_problem(Evaluate f, unsigned constraints, double tolerance) {
  f_ = std::move(f);
  m_ = constraints;
  g_.assign(m_, 0.0);
  x_.assign(n_, 0.0);
  check(nlopt_set_min_objective(opt_, objective_trampoline, this), "nlopt_set_min_objective", opt_);
  if (m_ > 0) {
    const std::vector<double> tol(m_, tolerance);
    check(nlopt_add_inequality_mconstraint(opt_, m_, constraints_trampoline, this, tol.data()), "nlopt_add_inequality_mconstraint", opt_);
  }
}

// NLopt asks for the objective and the constraints of one point in two calls; both come from
// one simulation, so the last point is remembered.
double Optimizer::evaluate_at(const double* x) {
  if (have_last_ && std::equal(x, x + n_, last_x_.begin())) return last_f_;
  std::copy(x, x + n_, x_.begin());
  last_f_ = f_(x_, g_);
  ++evaluations_;
  last_x_.assign(x, x + n_);
  have_last_ = true;
  return last_f_;
}

double Optimizer::objective_trampoline(unsigned, const double* x, double*, void* data) {
  auto* self = static_cast<Optimizer*>(data);
  try {
    return self->evaluate_at(x);
  } catch (...) {
    if (!self->error_) self->error_ = std::current_exception();
    // Nothing can be thrown through NLopt's C code: a failing force stop only leaves the
    // stored error to be rethrown when nlopt_optimize returns.
    (void)nlopt_force_stop(self->opt_);
    return 0.0;
  }
}

void Optimizer::constraints_trampoline(unsigned m, double* result, unsigned, const double* x, double*, void* data) {
  auto* self = static_cast<Optimizer*>(data);
  try {
    self->evaluate_at(x);
    std::copy(self->g_.begin(), self->g_.begin() + m, result);
  } catch (...) {
    if (!self->error_) self->error_ = std::current_exception();
    std::fill(result, result + m, 0.0);
    (void)nlopt_force_stop(self->opt_);  // as above
  }
}

void Optimizer::stop_now() { check(nlopt_force_stop(opt_), "nlopt_force_stop", opt_); }

Outcome Optimizer::optimize(std::vector<double> x) {
  if (!f_) throw NloptError("Optimizer::optimize: no problem set");
  Outcome out;
  evaluations_ = 0;
  have_last_ = false;
  error_ = nullptr;
  double value = 0;
  if (!own_step_) set_step_for(x);
  out.code = nlopt_optimize(opt_, x.data(), &value);
  if (error_) std::rethrow_exception(error_);
  // Forced stops and roundoff limits are outcomes to report; other failures are errors.
  if (out.code < 0 && out.code != NLOPT_FORCED_STOP && out.code != NLOPT_ROUNDOFF_LIMITED) check(out.code, "nlopt_optimize", opt_);
  out.x = std::move(x);
  out.value = value;
  out.evaluations = evaluations_;
  return out;
}

}  // namespace jumpsim::optim
