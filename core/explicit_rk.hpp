// The explicit Runge-Kutta integrator: Dormand-Prince 5(4) with its continuous extension
// (Boost.Odeint's runge_kutta_dopri5, compiled with the project's flags), the step-size
// control of Hairer's DOPRI5 and the events located on the interpolant by our own bracketing.
// It offers what the orchestrator uses of CVODE: one step at a time, returns at the roots of
// root functions that decrease through zero, and the state anywhere in the last step.
#pragma once

#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include <string>
#include <vector>

namespace jumpsim {

// ydot = f(t, y); nonzero: f cannot be evaluated at y (the step is retried smaller).
using RkRhs = int (*)(double t, const double* y, double* ydot, void* user);
// g = the root functions at (t, y).
using RkRoots = int (*)(double t, const double* y, double* g, void* user);

// A step's error norm in other coordinates than the state's (nullptr: the weighted RMS norm
// of the state's own error): error and y_new of the step, the state size.
using RkErrorNorm = double (*)(const double* error, const double* y_new, void* user);

enum class RkFlag { step, root, stop, failure };

class DormandPrince {
 public:
  using State = std::vector<double>;

  // size: the state's length; the buffers are allocated here, never during integration.
  void resize(int size, int max_roots);
  void set_functions(RkRhs rhs, RkRoots roots, void* user) { rhs_ = rhs, roots_fn_ = roots, user_ = user; }
  // The error of a step is its weighted RMS norm with weights 1 / (atol_i + rtol |y_i|),
  // as in CVODE, so that the model's tolerances mean the same under every method.
  void set_tolerances(double rtol, const double* atol, double max_step);
  void set_root_count(int count) { root_count_ = count; }
  void set_error_norm(RkErrorNorm norm) { error_norm_ = norm; }

  // Restarts at (t, y). The first advance() evaluates f and the root functions there (with
  // the root count and functions then current) and picks the first step (Hairer's estimate).
  void reinit(double t, const double* y);

  // One step towards t_stop (never past it), or up to the earliest root inside the step
  // still being searched: step (a step's end), root (roots() tells which), stop (t_stop
  // reached) or failure (message()). y gets the state at t_reached.
  RkFlag advance(double t_stop, double& t_reached, double* y);

  // The state at t within the last step (from its interpolant), for t in [step_start, step_end].
  void interpolate(double t, double* y) const;

  double step_start() const { return t_old_; }
  double step_end() const { return t_; }
  double last_step() const { return t_ - t_old_; }
  int size() const { return static_cast<int>(y_.size()); }
  long steps() const { return steps_; }
  long rhs_evaluations() const { return rhs_evaluations_; }
  const int* roots() const { return roots_.data(); }
  const std::string& message() const { return message_; }

 private:
  bool evaluate(double t, const State& y, State& ydot);
  void evaluate_roots(double t, const State& y, std::vector<double>& g);
  double error_norm(const State& y_old, const State& y_new) const;
  bool start(double t_stop);
  double initial_step(double t_stop);
  void dense_state(double t, State& out) const;
  bool take_step(double t_stop);
  bool locate_root(double& t_root);

  boost::numeric::odeint::runge_kutta_dopri5<State> stepper_;
  RkRhs rhs_ = nullptr;
  RkRoots roots_fn_ = nullptr;
  RkErrorNorm error_norm_ = nullptr;
  void* user_ = nullptr;
  double rtol_ = 0, max_step_ = 0;
  State atol_;
  int root_count_ = 0;

  State y_old_, dydt_old_, y_, dydt_, y_trial_, dydt_trial_, error_, probe_;
  mutable State dense_;
  double t_old_ = 0, t_ = 0, h_ = 0;
  double previous_error_beta_ = 0;  // the last accepted step's error (at least 1e-4) to the control's beta
  bool rhs_failed_ = false;
  bool started_ = false;      // f and the root functions evaluated at the restart's state
  bool pending_end_ = false;  // the last step's end is still to be searched and returned
  // The root search: the root functions at t_search (where the search of the current step
  // resumes: its start, or the last root returned in it) and at the step's end.
  double t_search_ = 0;
  std::vector<double> g_search_, g_end_, g_trial_, g_best_;
  std::vector<int> roots_;
  long steps_ = 0, rhs_evaluations_ = 0;
  std::string message_;
};

}  // namespace jumpsim
