#include "simulate.hpp"

#include "dynamics.hpp"
#include "integrator.hpp"
#include "joint_coordinates.hpp"
#include "events.hpp"
#include "flight.hpp"
#include "illinois.hpp"
#include "forces.hpp"
#include "kinematics.hpp"
#include "vector_ops.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace jumpsim {



namespace {

// CVodeGetReturnFlagName hands back a malloc'ed string.
std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name ? name : "unknown flag";
  free(name);
  return out;
}

void check(int flag, const char* function) {
  if (flag < 0) throw std::runtime_error(std::string(function) + " failed: " + flag_name(flag));
}

Workspace& workspace_of(void* user) { return *static_cast<Integrator*>(user)->ws; }

// The integrator's state y as (q, v) in ws.q, ws.v: y is (q, v, dissipated energy), or
// (z, zdot, dissipated energy) in a phase in joint coordinates.
void load_state(const Integrator& I, Workspace& ws, const double* y) {
  if (I.joint) {
    maximal_state(*ws.model, ws.joint, y, y + ws.joint.count, ws.q, ws.v);
    return;
  }
  ws.q = Eigen::Map<const Eigen::VectorXd>(y, ws.n);
  ws.v = Eigen::Map<const Eigen::VectorXd>(y + ws.n, ws.n);
}

// The maximal state (q, v, dissipated energy) of the integrator's state y.
void maximal_state_of(const Integrator& I, Workspace& ws, const double* y, double* out) {
  load_state(I, ws, y);
  Eigen::Map<Eigen::VectorXd>(out, ws.n) = ws.q;
  Eigen::Map<Eigen::VectorXd>(out + ws.n, ws.n) = ws.v;
  out[2 * ws.n] = y[2 * ws.joint.count];
}

// The right-hand side in joint coordinates: y = (z, zdot, dissipated energy).
// Only a step's last stage, at its end, has its accelerations and forces in maximal
// coordinates read (by the guards): keep_end_state finishes them there.
int evaluate_joint_rhs(double t, const double* y, double* out, Workspace& ws) {
  const int nz = ws.joint.count;
  if (!solve_joint_accelerations(ws, y, y + nz, out + nz)) {
    ws.step_lambda_time = std::numeric_limits<double>::quiet_NaN();
    return 1;
  }
  ws.step_lambda_pending = true;
  ws.step_lambda_time = t;
  std::copy(y + nz, y + 2 * nz, out);
  out[2 * nz] = ws.dissipation;
  return 0;
}

// The right-hand side under every method: y = (q, v, dissipated energy).
int evaluate_rhs(double t, const double* y, double* out, void* user) {
  const Integrator& I = *static_cast<Integrator*>(user);
  Workspace& ws = *I.ws;
  if (I.joint) return evaluate_joint_rhs(t, y, out, ws);
  load_state(I, ws, y);
  if (!solve_dynamics(ws, ws.q, ws.v)) {
    ws.step_lambda_time = std::numeric_limits<double>::quiet_NaN();
    return 1;  // recoverable: the integrator retries with a smaller step
  }
  ws.step_lambda = ws.lambda;
  ws.step_lambda_time = t;
  Eigen::Map<Eigen::VectorXd>(out, ws.n) = ws.v;
  Eigen::Map<Eigen::VectorXd>(out + ws.n, ws.n) = ws.a;
  out[2 * ws.n] = ws.dissipation;
  return 0;
}

int rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  return evaluate_rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), user);
}

// Whether every guard computed from forces is clear of zero, with the same sign, at both ends
// of the step that holds t, the step whose last right-hand side gave ws.step_lambda.
bool forces_clear_over_step(const Integrator& I, const Workspace& ws, double t) {
  if (!(I.step_start.t < t && t < I.step_end.t && I.step_end.t == ws.step_lambda_time)) return false;
  if (!I.step_start.forces_clear || !I.step_end.forces_clear) return false;
  for (int g : I.slots.forces)
    if ((I.step_start.guards[g] > 0) != (I.step_end.guards[g] > 0)) return false;
  return true;
}

// At a step's end in joint coordinates: (q, v) as the step's last right-hand side built them,
// and its accelerations and forces in maximal coordinates.
void keep_end_state(Integrator& I, Workspace& ws, double t) {
  std::copy(ws.q.data(), ws.q.data() + ws.n, I.end_state.begin());
  std::copy(ws.v.data(), ws.v.data() + ws.n, I.end_state.begin() + ws.n);
  I.end_time = t;
  if (!ws.step_lambda_pending) return;
  finish_joint_dynamics(ws);
  ws.step_lambda = ws.lambda;
  ws.step_lambda_pending = false;
}

// The root functions under every method.
int evaluate_roots(double t, const double* y, double* g, void* user) {
  Integrator& I = *static_cast<Integrator*>(user);
  Workspace& ws = *I.ws;
  // At a step's end in joint coordinates the step's last right-hand side has just built this
  // state's (q, v) by forward kinematics (first same as last): it is not built again.
  if (!(I.joint && t == ws.step_lambda_time)) load_state(I, ws, y);
  else keep_end_state(I, ws, t);
  // CVODE evaluates the guards at a step's end right after that step's last right-hand side,
  // and at the start of a phase (then exactly: no right-hand side has been evaluated).
  // Dormand-Prince evaluates them at a step's end right after the step's last stage, which is
  // the right-hand side at the step's end itself (first same as last): its forces are exact.
  const bool step_end = t == ws.step_lambda_time || std::isnan(I.step_end.t);
  // Inside a step, CVODE's root search (Illinois) locates a guard that changed sign over the
  // step and reads only the signs of the others. A force guard clear of zero with the same
  // sign at both ends keeps its step-end value there (as step_forces: the same forces give
  // the same value), and the search takes the path it would take with the exact forces
  // without solving for them at every trial time. A force that crosses zero and comes back
  // within one step is unseen either way: CVODE would meet it only if a trial time fell there.
  const bool reuse =
      !I.exact_force_guards && (t == ws.step_lambda_time || (!step_end && forces_clear_over_step(I, ws, t)));
  // In joint coordinates the forward kinematics that built (q, v) left their rotations.
  const double closest = evaluate_guards(ws, *I.hybrid, t, ws.q, ws.v, I.guards.data(), reuse ? &ws.step_lambda : nullptr,
                                         I.rates.data(), I.joint ? &ws.joint.rotations : nullptr);
  if (step_end && t != I.step_end.t) {
    std::swap(I.step_start, I.step_end);  // swaps the guards' storage too: no allocation
    I.step_end.t = t;
    I.step_end.forces_clear = closest > kStepForceMargin;
    std::copy(I.guards.begin(), I.guards.end(), I.step_end.guards.begin());
  }
  gather_root_slots(I.slots, I.guards.data(), I.rates.data(), I.hybrid->armed.data(), g);
  I.guards_time = t;  // for the arming at the step's end
  return 0;
}

int root_fn(realtype t, N_Vector y, realtype* g, void* user) { return evaluate_roots(t, N_VGetArrayPointer(y), g, user); }

int project_fn(realtype, N_Vector ycur, N_Vector corr, realtype, N_Vector err, void* user) {
  Workspace& ws = workspace_of(user);
  const double* y = N_VGetArrayPointer(ycur);
  load_state(*ws.integrator, ws, y);
  Eigen::VectorXd& q = ws.dq;  // projected positions, in preallocated scratch
  q = ws.q;
  project_state(ws, q, ws.v, ws.integrator->proj_tol);
  double* c = N_VGetArrayPointer(corr);
  for (int i = 0; i < ws.n; ++i) {
    c[i] = q[i] - y[i];
    c[ws.n + i] = ws.v[i] - y[ws.n + i];
  }
  c[2 * ws.n] = 0;
  if (err) {
    double* e = N_VGetArrayPointer(err);
    project_tangent(ws, Eigen::Map<Eigen::VectorXd>(e, ws.n));
    project_tangent(ws, Eigen::Map<Eigen::VectorXd>(e + ws.n, ws.n));
  }
  return 0;
}

// CVODE's weights for rtol and the vector atol (what CVodeSVtolerances would make), in one
// pass; configure() has checked that they are positive.
int error_weights_fn(N_Vector y, N_Vector w, void* user) {
  const Integrator& I = *static_cast<const Integrator*>(user);
  error_weights(I.rtol, I.atol, y, w);
  return 0;
}

// CVODE reports failures through this instead of printing to stderr: a failed step is a
// result with status solver_failure, and the message goes into it.
void keep_error(int, const char* module, const char* function, char* msg, void* user) {
  static_cast<Integrator*>(user)->last_error = std::string(module) + "." + function + ": " + msg;
}

// Restarts CVODE at (t, I.y), for a new phase or a state projected back onto the manifold.
// What it computed before (the last right-hand side's forces, the guard values) is stale.
void restart(Integrator& I, Workspace& ws, double t) {
  ws.step_lambda_time = I.guards_time = I.end_time = std::numeric_limits<double>::quiet_NaN();
  ws.step_lambda_pending = false;
  I.step_start.t = I.step_end.t = std::numeric_limits<double>::quiet_NaN();
  if (I.mem) {
    check(CVodeReInit(I.mem, t, I.y), "CVodeReInit");
    return;
  }
  const double* y = N_VGetArrayPointer(I.y);
  if (!I.joint) {
    I.rk.reinit(t, y);
    return;
  }
  // On the manifold (the phase starts projected), (q, v) maps to (z, zdot) exactly.
  const int nz = ws.joint.count;
  ws.q = Eigen::Map<const Eigen::VectorXd>(y, ws.n);
  ws.v = Eigen::Map<const Eigen::VectorXd>(y + ws.n, ws.n);
  joint_state(*ws.model, ws.joint, ws.q, ws.v, I.joint_y.data(), I.joint_y.data() + nz);
  I.joint_y[2 * nz] = y[2 * ws.n];
  I.rk.reinit(t, I.joint_y.data());
}

// The error of a step in joint coordinates measured as that of the maximal state it moves,
// so that the tolerances mean what they mean for every body's x, y and theta: to first
// order dq = (dq/dz) dz and dv = (dq/dz) dzdot, with dq/dz of the step's last stage, which
// is its end (y_new; first same as last), as the weighted RMS norm over (q, v, energy).
double joint_error_norm(const double* error, const double* y_new, void* user) {
  const Integrator& I = *static_cast<const Integrator*>(user);
  const Workspace& ws = *I.ws;
  const int n = ws.n, nz = ws.joint.count;
  const double* atol = N_VGetArrayPointer(I.atol);
  double sum = maximal_error_sum(ws, error, error + nz, atol, atol + n, I.rtol);
  const double se = atol[2 * n] + I.rtol * std::abs(y_new[2 * nz]), de = error[2 * nz] / se;
  sum += de * de;
  return std::sqrt(sum / (2 * n + 1));
}

// dopri5 integrates the phase in joint coordinates when the model asks for them and the
// mode has them, else in maximal ones: sizes its state and its tolerances for them (the
// position and velocity tolerances apply to z and zdot as they do to q and v).
void choose_coordinates(Integrator& I, Workspace& ws, const Model& m, double max_step) {
  if (I.mem) return;
  I.joint = m.solver.coordinates == Coordinates::joint && ws.joint_coordinates().supported;
  const int size = I.joint ? 2 * ws.joint.count + 1 : I.n;
  if (I.rk.size() != size) I.rk.resize(size, static_cast<int>(I.roots.size()));
  const double* atol = N_VGetArrayPointer(I.atol);
  I.rk.set_error_norm(I.joint ? joint_error_norm : nullptr);
  if (!I.joint) {
    I.rk.set_tolerances(I.rtol, atol, max_step);
    return;
  }
  const int n = (I.n - 1) / 2, nz = ws.joint.count;
  for (int i = 0; i < nz; ++i) {
    I.joint_atol[i] = atol[0];
    I.joint_atol[nz + i] = atol[n];
  }
  I.joint_atol[2 * nz] = atol[2 * n];
  I.rk.set_tolerances(I.rtol, I.joint_atol.data(), max_step);
}

// CVODE reallocates its root arrays and forgets the directions only when the number of
// root functions changes.
void set_root_functions(Integrator& I, int count) {
  if (!I.mem) {
    I.rk.set_root_count(count);
    I.root_functions = count;
    return;
  }
  if (count == I.root_functions) return;
  check(CVodeRootInit(I.mem, count, root_fn), "CVodeRootInit");
  if (count > 0) check(CVodeSetRootDirection(I.mem, I.directions.data()), "CVodeSetRootDirection");
  I.root_functions = count;
}

void allocate_guards(Integrator& I, const GuardTable& gt);

// One-time set-up of the integrator for this workspace's model (the sizes never change).
void create_integrator(Workspace& ws, const Model& m) {
  auto integ = std::make_unique<Integrator>();
  Integrator& I = *integ;
  I.ws = &ws;
  I.n = 2 * ws.n + 1;  // q, v, dissipated energy
  check(SUNContext_Create(nullptr, &I.ctx), "SUNContext_Create");
  I.y = N_VNew_Serial(I.n, I.ctx);
  I.atol = N_VNew_Serial(I.n, I.ctx);
  I.interpolated = N_VNew_Serial(I.n, I.ctx);
  if (!I.y || !I.atol || !I.interpolated) throw std::runtime_error("N_VNew_Serial failed");
  use_fast_vector_ops(I.y);  // before CVodeInit and the nonlinear solver clone it
  use_fast_vector_ops(I.atol);
  N_VConst(0.0, I.y);
  I.method = m.solver.method;
  const GuardTable gt = guard_table(m);
  allocate_guards(I, gt);
  if (I.method == IntegrationMethod::dopri5) {
    I.rk.resize(I.n, 2 * gt.count);
    I.joint_y.assign(2 * kMaxJointCoordinates + 1, 0.0);
    I.joint_atol.assign(2 * kMaxJointCoordinates + 1, 0.0);
    I.end_state.assign(2 * ws.n, 0.0);
    I.rk.set_functions(evaluate_rhs, evaluate_roots, &I);
    ws.integrator = std::move(integ);
    return;
  }
  const bool bdf = I.method == IntegrationMethod::bdf;
  I.mem = CVodeCreate(bdf ? CV_BDF : CV_ADAMS, I.ctx);
  if (!I.mem) throw std::runtime_error("CVodeCreate failed");
  check(CVodeInit(I.mem, rhs, 0.0, I.y), "CVodeInit");
  check(CVodeSetUserData(I.mem, &I), "CVodeSetUserData");
  check(CVodeSetErrHandlerFn(I.mem, keep_error, &I), "CVodeSetErrHandlerFn");
  I.nls = SUNNonlinSol_FixedPoint(I.y, 0, I.ctx);
  if (!I.nls) throw std::runtime_error("SUNNonlinSol_FixedPoint failed");
  check(CVodeSetNonlinearSolver(I.mem, I.nls), "CVodeSetNonlinearSolver");
  if (bdf) check(CVodeSetProjFn(I.mem, project_fn), "CVodeSetProjFn");
  check(CVodeSetNoInactiveRootWarn(I.mem), "CVodeSetNoInactiveRootWarn");
  ws.integrator = std::move(integ);
}

// The guards' buffers, under every method.
void allocate_guards(Integrator& I, const GuardTable& gt) {
  // Every guard its own slot, each with a closest-approach slot, is more than a phase can have
  // (list_root_slots); each phase gives the integrator its own (integrate_phase).
  I.roots.assign(2 * gt.count, 0);
  I.directions.assign(2 * gt.count, -1);
  I.fired.assign(gt.count, 0);
  I.guards.assign(gt.count, 0.0);
  I.rates.assign(gt.count, 0.0);
  I.slots.begin.reserve(gt.count + 1);
  I.slots.members.reserve(gt.count);
  I.slots.approach.reserve(gt.count);
  I.slots.forces.reserve(gt.count);
  I.step_start.guards.assign(gt.count, 0.0);
  I.step_end.guards.assign(gt.count, 0.0);
}

}  // namespace

bool integrator_fits(const Integrator& I, const Model& m) {
  return I.n == 2 * m.dof_coordinates() + 1 && static_cast<int>(I.guards.size()) == guard_table(m).count &&
         I.method == m.solver.method;
}

namespace {

void configure(Integrator& I, const Model& m, double scale) {
  const SolverSettings& s = m.solver;
  const int n = (I.n - 1) / 2;
  double* a = N_VGetArrayPointer(I.atol);
  for (int i = 0; i < n; ++i) {
    a[i] = s.atol_position * scale;
    a[n + i] = s.atol_velocity * scale;
  }
  a[2 * n] = 1e-9 * scale;
  I.proj_tol = s.projection_tol;
  I.rtol = s.rtol * scale;
  if (!(I.rtol >= 0 && N_VMin(I.atol) > 0))
    throw std::logic_error("configure: rtol must be >= 0 and atol > 0 (the model and the tolerance scale are validated)");
  if (!I.mem) {
    I.rk.set_tolerances(I.rtol, a, s.max_step);
    return;
  }
  check(CVodeWFtolerances(I.mem, error_weights_fn), "CVodeWFtolerances");
  check(CVodeSetMaxNumSteps(I.mem, s.max_steps), "CVodeSetMaxNumSteps");
  check(CVodeSetMaxStep(I.mem, s.max_step), "CVodeSetMaxStep");
  check(CVodeSetStopTime(I.mem, s.t_max), "CVodeSetStopTime");
  check(CVodeSetNonlinConvCoef(I.mem, s.nonlinear_convergence_coefficient), "CVodeSetNonlinConvCoef");
}

enum class Advance { step, root, stop, failure };

// One step of the phase's integrator, or up to the earliest root inside it (I.roots then
// says which root functions fired); failure gets the integrator's reason.
Advance advance(Integrator& I, double t_max, double& t_reached, std::string& failure) {
  if (!I.mem) {
    double* y = N_VGetArrayPointer(I.y);
    const RkFlag flag = I.rk.advance(t_max, t_reached, I.joint ? I.joint_y.data() : y);
    if (I.joint && flag != RkFlag::failure) {
      if (t_reached != I.end_time) maximal_state_of(I, *I.ws, I.joint_y.data(), y);
      else {  // the step's end (or a root there, where the interpolant is the step's end state)
        std::copy(I.end_state.begin(), I.end_state.end(), y);
        y[2 * I.ws->n] = I.joint_y[2 * I.ws->joint.count];
      }
    }
    switch (flag) {
      case RkFlag::step: return Advance::step;
      case RkFlag::stop: return Advance::stop;
      case RkFlag::root:
        std::copy(I.rk.roots(), I.rk.roots() + I.root_functions, I.roots.begin());
        return Advance::root;
      case RkFlag::failure:
        t_reached = I.rk.step_end();
        failure = "dopri5: " + I.rk.message();
        return Advance::failure;
    }
  }
  const int flag = CVode(I.mem, t_max, I.y, &t_reached, CV_ONE_STEP);
  if (flag < 0) {
    failure = "CVode: " + flag_name(flag) + " at t = " + format_number(t_reached) +
              (I.last_error.empty() ? "" : " (" + I.last_error + ")");
    I.last_error.clear();
    return Advance::failure;
  }
  if (flag == CV_ROOT_RETURN) {
    check(CVodeGetRootInfo(I.mem, I.roots.data()), "CVodeGetRootInfo");
    return Advance::root;
  }
  return flag == CV_TSTOP_RETURN ? Advance::stop : Advance::step;
}

// Steps and right-hand sides since the phase's restart.
struct Work {
  long steps = 0, rhs_evaluations = 0;
};
Work work_of(const Integrator& I) {
  Work w;
  if (!I.mem) return {I.rk.steps(), I.rk.rhs_evaluations()};
  check(CVodeGetNumSteps(I.mem, &w.steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(I.mem, &w.rhs_evaluations), "CVodeGetNumRhsEvals");
  return w;
}

// The state at t inside the integrator's last step.
void interpolate(Integrator& I, double t, N_Vector out) {
  if (I.mem) check(CVodeGetDky(I.mem, t, 0, out), "CVodeGetDky");
  else if (!I.joint) I.rk.interpolate(t, N_VGetArrayPointer(out));
  else {
    I.rk.interpolate(t, I.joint_y.data());
    maximal_state_of(I, *I.ws, I.joint_y.data(), N_VGetArrayPointer(out));
  }
}

// The end of the integrator's last step and its length.
void last_step_of(Integrator& I, double& t_end, double& h) {
  if (!I.mem) {
    t_end = I.rk.step_end();
    h = I.rk.last_step();
    return;
  }
  check(CVodeGetCurrentTime(I.mem, &t_end), "CVodeGetCurrentTime");
  check(CVodeGetLastStep(I.mem, &h), "CVodeGetLastStep");
}

// The switch's own stop at phi0 (at_stop) or a joint stop on the EPJ's joint holding the
// module: on_stop; otherwise the EPJ's mode says it.
EpjEnd epj_end_of(const Model& m, const Mode& mode) {
  if (!m.has_epj()) return EpjEnd::none;
  switch (mode.epj) {
    case EpjState::shut: return EpjEnd::shut;
    case EpjState::relocked: return EpjEnd::relocked;
    case EpjState::at_stop: return EpjEnd::on_stop;
    case EpjState::open: break;
  }
  for (std::size_t s = 0; s < m.stops.size(); ++s)
    if (m.stops[s].joint == m.epj_joint && mode.stops[s] != StopState::free) return EpjEnd::on_stop;
  return EpjEnd::open;
}

const char* phase_name(const Mode& mode, bool rigid) {
  if (mode.foot_pinned) return "stance";
  if (mode.on_ground()) return "contact";
  return rigid ? "rigid_flight" : "flight";
}

// Everything a run carries from phase to phase.
class Run {
 public:
  Run(const Model& m, Workspace& ws, const SimulationOptions& opt) : m_(m), ws_(ws), opt_(opt) {}

  Result execute();

 private:
  void sample(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, bool rigid);
  void track_height(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  void track_opening(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, bool within_step);
  void record_opening(double t, double opening);
  void record_takeoff(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  void after_reset(double t, Eigen::VectorXd& q, Eigen::VectorXd& v, bool impact);
  void sample_until(double t_end, bool inclusive);
  bool integrate_phase(double& t, Eigen::VectorXd& q, Eigen::VectorXd& v);
  bool resolve_closest_approach(double t_before, double& t_root);
  double watched_distance(int slot, double t);
  void ballistic_finish(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  void finish(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  bool rigid(const Eigen::VectorXd& q) { return free_dof(ws_, q, ws_.layout.internal_rows) == 3; }

  const Model& m_;
  Workspace& ws_;
  const SimulationOptions& opt_;
  HybridState h_;
  Result r_;
  double e0_ = 0, com_y0_ = 0, com_x0_ = 0, pitch0_ = 0, max_com_y_ = -1e300;
  double next_sample_ = 0;
  long total_steps_ = 0;  // integrator steps of the whole run (SolverSettings::max_total_steps)
  Eigen::VectorXd q_sample_, v_sample_;  // interpolated states (the trajectory, the widest opening)
  bool opening_rising_ = false;           // the EPJ opening where it was last tracked
  double opening_tracked_at_ = 0;
};

void Run::sample(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, bool is_rigid) {
  if (!opt_.trajectory) return;
  Sample s;
  s.t = t;
  s.phase = phase_name(ws_.mode, is_rigid);
  s.q = &q;
  s.v = &v;
  const Momentum p = momentum(m_, q, v);
  s.com = p.com;
  s.com_velocity = p.com_velocity;
  s.angular_momentum = p.angular;
  s.phi = epj_phi(m_, q);
  if (ws_.mode.foot_pinned && solve_dynamics(ws_, q, v))
    s.ground_reaction = ws_.lambda.segment<2>(ws_.layout.foot_row);
  if (m_.has_epj()) {
    const SpringState spring = epj_spring(m_, q, v);
    s.spring_force = spring.tension;
    s.spring_length = spring.length;
  }
  s.energy = energy(m_, q, v).total();
  opt_.trajectory->write(s);
}

void Run::track_height(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  const Momentum p = momentum(m_, q, v);
  if (p.com.y() > max_com_y_) {
    max_com_y_ = p.com.y();
    if (h_.airborne) r_.t_apex = t;
  }
}

// The widest opening is where phi's rate falls through zero. When it does inside the
// integrator's last step (positive where the opening was last tracked, at or below zero at t,
// within_step), the maximum is located on the interpolant, so that it does not depend on
// where the steps end.
void Run::track_opening(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, bool within_step) {
  if (ws_.mode.epj != EpjState::open) {
    opening_rising_ = false;
    return;
  }
  const double rate = epj_phi_rate(m_, v);
  if (within_step && opening_rising_ && rate <= 0) {
    Integrator& I = *ws_.integrator;
    double t_step_end = 0, h = 0;
    last_step_of(I, t_step_end, h);
    const double lo = std::max(opening_tracked_at_, t_step_end - h);
    const double* y = N_VGetArrayPointer(I.interpolated);
    const auto rate_at = [&](double tau) {
      interpolate(I, tau, I.interpolated);
      v_sample_ = Eigen::Map<const Eigen::VectorXd>(y + ws_.n, ws_.n);
      return epj_phi_rate(m_, v_sample_);
    };
    const double tolerance = 100 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t), std::abs(h));
    const double rate_lo = rate_at(lo);
    if (rate_lo > 0 && lo < t) {
      const double widest = illinois(rate_at, lo, rate_lo, t, rate, tolerance);
      interpolate(I, widest, I.interpolated);
      q_sample_ = Eigen::Map<const Eigen::VectorXd>(y, ws_.n);
      record_opening(widest, epj_phi(m_, q_sample_) - m_.epj.phi0);
    }
  }
  opening_rising_ = rate > 0;
  opening_tracked_at_ = t;
  record_opening(t, epj_phi(m_, q) - m_.epj.phi0);
}

void Run::record_opening(double t, double opening) {
  if (!(opening <= r_.epj_max_opening)) {  // NaN before the first
    r_.epj_max_opening = opening;
    r_.t_epj_max_opening = t;
  }
}

void Run::record_takeoff(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  h_.airborne = true;
  r_.t_takeoff = t;
  r_.events.push_back({"takeoff", t});
  r_.omega_takeoff_bodies.resize(m_.bodies.size());
  for (std::size_t b = 0; b < m_.bodies.size(); ++b) r_.omega_takeoff_bodies[b] = v[3 * b + 2];
  r_.omega_takeoff_body = v[3 * m_.outputs.body + 2];
  r_.omega_takeoff_leg = v[3 * m_.outputs.leg + 2];
  r_.angular_momentum_takeoff = momentum(m_, q, v).angular;
  if (ws_.mode.epj == EpjState::open)
    r_.epj_rate_takeoff = epj_phi_rate(m_, v);
  r_.energy_kinetic_takeoff = energy(m_, q, v).kinetic;
}

// The caller has sampled the state before the reset.
void Run::after_reset(double t, Eigen::VectorXd& q, Eigen::VectorXd& v, bool impact) {
  settle(ws_, h_, t, q, v, impact, r_);
  if (h_.terminal) return;
  // A touch found in the disarmed band sits up to kPenetration below its new constraint.
  project_positions(ws_, q, ws_.integrator->proj_tol);
  project_velocities(ws_, q, v);
  rearm_guards(ws_, h_, q);
  if (!h_.airborne && !ws_.mode.on_ground()) record_takeoff(t, q, v);
  track_height(t, q, v);
  track_opening(t, q, v, false);
  if (opt_.trajectory) sample(t, q, v, h_.airborne && rigid(q));
}

// Integrates until a guard fires (true) or the run ends (false).
bool Run::integrate_phase(double& t, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  Integrator& I = *ws_.integrator;
  double* y = N_VGetArrayPointer(I.y);
  Eigen::Map<Eigen::VectorXd>(y, ws_.n) = q;
  Eigen::Map<Eigen::VectorXd>(y + ws_.n, ws_.n) = v;
  y[2 * ws_.n] = r_.energy_dissipated;
  if (!I.initialized) {
    configure(I, m_, opt_.tolerance_scale);
    I.initialized = true;
  }
  choose_coordinates(I, ws_, m_, m_.solver.max_step);
  restart(I, ws_, t);
  list_root_slots(ws_, h_, I.slots);
  set_root_functions(I, I.slots.count());
  I.hybrid = &h_;
  I.exact_force_guards = opt_.exact_force_guards;
  const double t_max = m_.solver.t_max;
  // Adams and Dormand-Prince leave the constraints to drift between events; a long integrated flight (the EPJ
  // still open, no relock before landing) would drift past the 1e-9 m the results promise.
  // So such a phase checks the drift at the first step's end past every kDriftCheck seconds
  // and, once it passes kDriftLimit, is projected back onto the manifold and restarted there.
  // Stance phases end within tens of ms at a few 1e-10 m; BDF projects after every step. In
  // joint coordinates the tree's joints hold by construction, so only multiplier rows drift.
  constexpr double kDriftCheck = 2e-3, kDriftLimit = 3e-10;  // s, m
  const bool exact_rows = I.joint && ws_.joint.multiplier_rows.rows == 0;
  const bool watch_drift = m_.solver.method != IntegrationMethod::bdf && h_.airborne && !exact_rows;
  double next_drift_check = t + kDriftCheck;
  // One step at a time (CV_ONE_STEP): at every step's end the disarmed guards are armed, the
  // trajectory is sampled up to it (interpolated, as CV_NORMAL would) and the drift checked.
  long phase_steps = 0;
  // The work of the phase's integration so far, into the result (before a restart zeroes it).
  const auto account = [&] {
    const Work w = work_of(I);
    r_.steps += w.steps;
    r_.rhs_evaluations += w.rhs_evaluations;
  };
  std::string failure;
  for (;;) {
    double t_reached = t;
    const Advance flag = advance(I, t_max, t_reached, failure);
    // Each call is one step (or a root inside it): the step limits count them here, since
    // CVODE's own (CVodeSetMaxNumSteps) only applies within one call.
    ++phase_steps;
    ++total_steps_;
    if (flag != Advance::failure && (phase_steps > m_.solver.max_steps || total_steps_ > m_.solver.max_total_steps)) {
      account();
      h_.terminal = true;
      h_.status = Status::timeout;
      h_.message = phase_steps > m_.solver.max_steps
                       ? "more than solver.max_steps = " + std::to_string(m_.solver.max_steps) + " steps in one phase, at t = " + format_number(t_reached) + " s"
                       : "more than solver.max_total_steps = " + std::to_string(m_.solver.max_total_steps) + " steps in the run, at t = " +
                             format_number(t_reached) + " s";
      t = t_reached;
      q = Eigen::Map<const Eigen::VectorXd>(y, ws_.n);
      v = Eigen::Map<const Eigen::VectorXd>(y + ws_.n, ws_.n);
      r_.energy_dissipated = y[2 * ws_.n];
      return false;
    }
    if (flag == Advance::failure) {
      h_.terminal = true;
      h_.status = Status::solver_failure;
      h_.message = failure;
      r_.steps += work_of(I).steps;
      return false;
    }
    if (flag == Advance::root) {
      if (!resolve_closest_approach(t, t_reached)) {
        // A near miss: nothing happens. Dormand-Prince carries on searching the rest of its
        // step from the minimum. CVODE must start afresh there: carried on, it checks the root
        // functions at the root and just past it, and one that is zero at both (the rate of a
        // distance that a reset has just released, zero to rounding, whose spurious minimum
        // this was) makes it fail (CV_ILL_INPUT).
        sample_until(t_reached, false);  // the interpolant is gone after a restart
        t = t_reached;
        q = Eigen::Map<const Eigen::VectorXd>(y, ws_.n);
        v = Eigen::Map<const Eigen::VectorXd>(y + ws_.n, ws_.n);
        track_opening(t, q, v, true);
        if (I.mem) {
          account();
          restart(I, ws_, t);
        }
        continue;
      }
      sample_until(t_reached, false);  // the rows before the event, in time order
    }
    t = t_reached;
    q = Eigen::Map<const Eigen::VectorXd>(y, ws_.n);
    v = Eigen::Map<const Eigen::VectorXd>(y + ws_.n, ws_.n);
    r_.energy_dissipated = y[2 * ws_.n];
    if (flag == Advance::root) {
      const GuardTable gt = guard_table(m_);
      bool grouped = false;
      for (int s = 0; s < I.slots.count(); ++s) grouped |= I.roots[s] != 0 && I.slots.grouped(s);
      if (grouped) {  // which members of a grouped root function are at or below zero
        evaluate_guards(ws_, h_, t, q, v, I.guards.data());
        I.guards_time = t;
      }
      fired_guards(I.slots, I.roots.data(), I.guards.data(), I.fired);
      bool only_observers = true;
      for (int g = 0; g < gt.count; ++g)
        if (I.fired[g] && !is_observer(ws_, g)) only_observers = false;
      if (only_observers) {  // the apex: record it and carry on without a restart
        for (int g = 0; g < gt.count; ++g)
          if (I.fired[g]) apply_reset(ws_, h_, g, t, q, v, r_);
        track_height(t, q, v);
        if (opt_.trajectory) sample(t, q, v, false);  // the apex row
        continue;
      }
      // The interpolated root state is within tolerance of the manifold; put it exactly on it
      // (in joint coordinates without multiplier rows it is there to rounding already).
      const double residual = project_positions(ws_, q, 0.0, 0);
      r_.max_constraint_residual = std::max(r_.max_constraint_residual, residual);
      if (!exact_rows) {
        if (residual > I.proj_tol) project_positions(ws_, q, I.proj_tol);
        project_velocities(ws_, q, v);
      }
      track_opening(t, q, v, true);
      if (opt_.trajectory) sample(t, q, v, false);
      bool impact = false;
      for (int g = 0; g < gt.count && !h_.terminal; ++g) {
        if (!I.fired[g]) continue;
        impact |= apply_reset(ws_, h_, g, t, q, v, r_);
        if (is_observer(ws_, g)) track_height(t, q, v);
      }
      account();
      if (h_.terminal) return false;
      after_reset(t, q, v, impact);
      return !h_.terminal;
    }
    // The end of a step (at t_max or not). The integrator's root check at the step's end
    // evaluated the guards at (t, q, v).
    if (I.guards_time != t) evaluate_guards(ws_, h_, t, q, v, I.guards.data());
    arm_risen_guards(h_, I.guards.data());
    track_opening(t, q, v, true);
    sample_until(t, true);
    if (watch_drift && t >= next_drift_check && t < t_max) {
      next_drift_check = t + kDriftCheck;
      const double drift = project_positions(ws_, q, 0.0, 0);
      if (drift > kDriftLimit) {
        r_.max_constraint_residual = std::max(r_.max_constraint_residual, drift);
        project_positions(ws_, q, I.proj_tol);
        project_velocities(ws_, q, v);
        account();
        Eigen::Map<Eigen::VectorXd>(y, ws_.n) = q;
        Eigen::Map<Eigen::VectorXd>(y + ws_.n, ws_.n) = v;
        restart(I, ws_, t);
      }
      continue;
    }
    if (flag == Advance::stop || t >= t_max) {
      account();
      h_.terminal = true;
      h_.status = h_.airborne ? Status::timeout : Status::no_takeoff;
      h_.message = h_.airborne ? "still in the air at t_max = " + format_number(t_max) + " s"
                               : "still on the ground at t_max = " + format_number(t_max) + " s";
      return false;
    }
  }
}

// The lowest distance of guard slot `slot` at time t within CVODE's last step (interpolated);
// leaves the state at t in I.y.
double Run::watched_distance(int slot, double t) {
  Integrator& I = *ws_.integrator;
  interpolate(I, t, I.y);
  const double* y = N_VGetArrayPointer(I.y);
  ws_.q = Eigen::Map<const Eigen::VectorXd>(y, ws_.n);
  ws_.v = Eigen::Map<const Eigen::VectorXd>(y + ws_.n, ws_.n);
  evaluate_guards(ws_, h_, t, ws_.q, ws_.v, I.guards.data(), nullptr, I.rates.data());
  I.guards_time = t;
  return I.guards[lowest_member(I.slots, slot, I.guards.data())];
}

// At a root return (I.roots, I.y at t_root) in which a closest-approach slot fired (see
// RootSlots): false if every watched distance is still positive at its minimum, a near miss
// (I.y then holds the state there). Otherwise a distance crossed zero between the later of
// t_before and the step's start, where it was positive, and the minimum: the crossing is
// located on CVODE's interpolant to CVODE's own root tolerance, t_root and I.y move back to
// it, and I.roots holds that slot alone (the roots found later in the step lie past it, and
// integration from the reset finds them again if they still happen). True otherwise too.
bool Run::resolve_closest_approach(double t_before, double& t_root) {
  Integrator& I = *ws_.integrator;
  const int guard_slots = I.slots.guard_slots();
  bool approach_fired = false;
  for (int s = guard_slots; s < I.slots.count(); ++s) approach_fired |= I.roots[s] != 0;
  if (!approach_fired) return true;
  bool guard_fired = false;
  for (int s = 0; s < guard_slots; ++s) guard_fired |= I.roots[s] != 0;
  double t_step_end = 0, h_last = 0;
  last_step_of(I, t_step_end, h_last);
  const double t_start = std::max(t_before, t_step_end - h_last);
  const double tolerance = 100 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t_root), std::abs(h_last));
  int crossed = -1;
  double t_crossing = t_root;
  for (std::size_t i = 0; i < I.slots.approach.size(); ++i) {
    if (I.roots[guard_slots + i] == 0) continue;
    const int slot = I.slots.approach[i];
    double g_hi = watched_distance(slot, t_root);
    if (g_hi > 0) continue;
    const double lo = t_start, g_lo = watched_distance(slot, lo);
    // Not expected: the guard slot would have seen the sign change.
    const double hi = g_lo > 0 ? illinois([&](double t) { return watched_distance(slot, t); }, lo, g_lo, t_root, g_hi, tolerance)
                               : lo;
    if (crossed < 0 || hi < t_crossing) crossed = slot, t_crossing = hi;
  }
  if (crossed < 0) {
    if (guard_fired) {
      interpolate(I, t_root, I.y);  // the root state again
      for (int s = guard_slots; s < I.slots.count(); ++s) I.roots[s] = 0;
    }
    return guard_fired;
  }
  t_root = t_crossing;
  watched_distance(crossed, t_root);
  std::fill(I.roots.begin(), I.roots.begin() + I.slots.count(), 0);
  I.roots[crossed] = -1;
  return true;
}

// Trajectory rows on the output step up to t_end (included or not), interpolated within the
// integrator's last step, which must cover them.
void Run::sample_until(double t_end, bool inclusive) {
  if (!opt_.trajectory) return;
  Integrator& I = *ws_.integrator;
  const double* y = N_VGetArrayPointer(I.interpolated);
  for (; inclusive ? next_sample_ <= t_end : next_sample_ < t_end; next_sample_ += m_.outputs.trajectory_step) {
    interpolate(I, next_sample_, I.interpolated);
    q_sample_ = Eigen::Map<const Eigen::VectorXd>(y, ws_.n);
    v_sample_ = Eigen::Map<const Eigen::VectorXd>(y + ws_.n, ws_.n);
    sample(next_sample_, q_sample_, v_sample_, false);
  }
}

void Run::ballistic_finish(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  const Ballistic b = make_ballistic(m_, t, q, v);
  r_.omega_final = b.omega;
  r_.events.push_back({"rigid", t});
  const double ta = b.apex_time();
  const Touchdown td = find_touchdown(m_, b, m_.solver.t_max);
  const double t_end = td.found ? td.t : m_.solver.t_max;
  const bool apex_inside = ta > t && ta < t_end;  // not at t = inf without gravity, nor after the landing
  if (apex_inside) {
    r_.t_apex = ta;
    r_.events.push_back({"apex", ta});
    max_com_y_ = std::max(max_com_y_, b.com_at(ta).y());
  } else if (ta > t) {  // still rising when the flight ends: its highest point is its end
    r_.t_apex = t_end;
    max_com_y_ = std::max(max_com_y_, b.com_at(t_end).y());
  }
  Eigen::VectorXd qs, vs;
  if (opt_.trajectory) {
    bool apex_pending = apex_inside;  // the apex event gets its own row, in time order
    for (; next_sample_ < t_end; next_sample_ += m_.outputs.trajectory_step) {
      if (apex_pending && ta <= next_sample_) {
        b.state_at(ta, qs, vs);
        sample(ta, qs, vs, true);
        apex_pending = false;
      }
      b.state_at(next_sample_, qs, vs);
      sample(next_sample_, qs, vs, true);
    }
    if (apex_pending) {
      b.state_at(ta, qs, vs);
      sample(ta, qs, vs, true);
    }
  }
  if (!td.found) {
    h_.status = Status::timeout;
    h_.message = "no landing before t_max = " + format_number(m_.solver.t_max) + " s";
    b.state_at(m_.solver.t_max, qs, vs);
    finish(m_.solver.t_max, qs, vs);
    return;
  }
  b.state_at(td.t, qs, vs);
  r_.t_land = td.t;
  const std::string& what = td.contact >= 0 ? m_.contacts[td.contact].name : m_.foot.point.name;
  r_.events.push_back({"land:" + what, td.t});
  if (opt_.trajectory) sample(td.t, qs, vs, true);
  finish(td.t, qs, vs);
}

void Run::finish(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  (void)t;
  const Momentum p = momentum(m_, q, v);
  r_.apex_height = max_com_y_;
  r_.jump_height = max_com_y_ - com_y0_;
  r_.epj_end = epj_end_of(m_, ws_.mode);
  if (std::isfinite(r_.t_land)) {  // (q, v) is the state just before the touchdown's impact
    r_.jump_distance = p.com.x() - com_x0_;
    r_.landing_pitch = q[3 * m_.outputs.body + 2] - pitch0_;
    r_.omega_landing_body = v[3 * m_.outputs.body + 2];
    r_.angular_momentum_landing = p.angular;
  }
  r_.energy_drift = std::abs(energy(m_, q, v).total() + r_.energy_dissipated - e0_);
  r_.status = h_.status;
  r_.message = h_.message;
}

Result Run::execute() {
  Eigen::VectorXd q = m_.initial_q, v = Eigen::VectorXd::Zero(ws_.n);
  ws_.set_mode(initial_mode(m_));
  ws_.q = q;
  ws_.v = v;
  const Energy e = energy(m_, q, v);
  e0_ = e.total();
  r_.energy_stored = e.elastic;
  if (m_.has_epj()) {
    r_.epj_preload = epj_spring(m_, q, v).tension;
    r_.epj_arm = epj_c_outside_module(m_);
  }
  const Momentum p0 = momentum(m_, q, v);
  com_x0_ = p0.com.x();
  com_y0_ = p0.com.y();
  max_com_y_ = com_y0_;
  pitch0_ = q[3 * m_.outputs.body + 2];
  next_sample_ = 0;
  r_.events.push_back({"start", 0.0});
  if (m_.has_epj() && m_.epj.release.joint >= 0) {
    const double d = joint_angle(m_, q, m_.epj.release.joint) - m_.epj.release.angle;
    h_.trigger_sign = d < 0 ? -1.0 : 1.0;
  }
  double t = 0;
  // Releases that hold from the start (trigger already met, a contact that pulls).
  bool impact = false;
  if (m_.has_epj() && m_.epj.enabled && ((m_.epj.release.joint < 0 && m_.epj.release.time <= 0) ||
                         (m_.epj.release.joint >= 0 && joint_angle(m_, q, m_.epj.release.joint) == m_.epj.release.angle)))
    impact |= apply_reset(ws_, h_, guard_table(m_).epj, t, q, v, r_);
  if (opt_.trajectory) sample(t, q, v, false);
  after_reset(t, q, v, impact);
  if (opt_.trajectory) next_sample_ = m_.outputs.trajectory_step;

  while (!h_.terminal) {
    if (h_.airborne && rigid(q)) {
      ballistic_finish(t, q, v);
      return r_;
    }
    if (ws_.mode.on_ground() && v.norm() < 1e-12 && free_dof(ws_, q, ws_.layout.rows) == 0) {
      h_.terminal = true;
      h_.status = Status::no_takeoff;
      h_.message = "the robot is jammed on the ground (no free motion left)";
      break;
    }
    if (!integrate_phase(t, q, v)) break;
  }
  finish(t, q, v);
  return r_;
}

}  // namespace

Result simulate(const Model& m, Workspace& ws, const SimulationOptions& options) {
  if (ws.model != &m) throw std::logic_error("simulate: workspace was made for another model");
  if (!ws.integrator) create_integrator(ws, m);
  ws.integrator->initialized = false;  // tolerances may differ from the last run's options
  return Run(m, ws, options).execute();
}

Result simulate(const Model& m, const SimulationOptions& options) {
  Workspace ws(m);
  return simulate(m, ws, options);
}

}  // namespace jumpsim
