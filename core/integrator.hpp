// The integrator a Workspace keeps from run to run (created once, re-initialised per phase):
// CVODE (adams, bdf) or the explicit Dormand-Prince 5(4) (dopri5).
#pragma once

#include "events.hpp"
#include "explicit_rk.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_nonlinearsolver.h>

#include <string>
#include <vector>

namespace jumpsim {

// CVODE, chosen over IDA and ARKODE: the equations of motion are an index-3 DAE that we
// reduce to an ODE in maximal coordinates (constraint forces from the Schur complement), so
// an ODE solver with root finding is all that is needed, and CVODE has both the
// high-order Adams method and a BDF with projection. Adams (default): the system is not
// stiff (the fastest mode, the EPJ spring on the module, has a period of milliseconds
// against steps of ~0.1 ms) and orders 5 to 6 reach 3e-11 m in ~130 steps for a whole jump;
// the constraint drift it leaves (< 1e-9 m at the default tolerances, checked in the tests)
// is removed by a mass-metric projection at every event. BDF (solver.method = "bdf"): for
// stiff models, with CVodeSetProjFn pulling the state back onto the manifold after every
// step. Either way the corrector is a fixed-point iteration (one right-hand side a step at
// the default convergence coefficient): no Jacobian and no linear algebra beyond our own
// constraint solve.
struct Integrator {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr, atol = nullptr;  // the state and the tolerances, under every method
  N_Vector interpolated = nullptr;  // the solution between step ends (trajectory samples)
  SUNNonlinearSolver nls = nullptr;
  bool initialized = false;
  RootSlots slots;             // the root functions of the phase in progress
  int root_functions = 0;      // how many CVODE has been given (CVodeRootInit)
  std::vector<int> roots;      // per slot, from CVodeGetRootInfo
  std::vector<int> directions;  // per slot: every guard fires on a decreasing crossing
  std::vector<std::uint8_t> fired;  // per guard, from the roots
  std::vector<double> guards;  // every guard's value (GuardTable) root_fn computed last, at guards_time
  std::vector<double> rates;   // the rates of the distance guards among them
  double guards_time = 0;
  // The two ends of the step CVODE's root search is working in: their times, whether every
  // guard computed from forces was farther than kStepForceMargin from zero there, and the
  // guard values (see root_fn).
  struct StepEnd {
    double t = 0;
    bool forces_clear = false;
    std::vector<double> guards;
  };
  StepEnd step_start, step_end;
  int n = 0;
  IntegrationMethod method = IntegrationMethod::adams;
  DormandPrince rk;  // dopri5 only; mem is null then
  // dopri5's phase in joint coordinates (ws->joint): rk's state is then (z, zdot, dissipated
  // energy), y and interpolated stay maximal (forward kinematics of it).
  bool joint = false;
  std::vector<double> joint_y, joint_atol;
  // The maximal state (q, v) at the last step's end, as its last right-hand side built it
  // (the root functions keep it there), at end_time (NaN: none kept).
  std::vector<double> end_state;
  double end_time = 0;
  double proj_tol = 1e-12;
  double rtol = 0;  // with the run's tolerance scale; the absolute tolerances are in atol
  struct Workspace* ws = nullptr;
  HybridState* hybrid = nullptr;  // of the run in progress, for the guards
  bool exact_force_guards = false;  // of the run in progress (SimulationOptions)
  std::string last_error;         // CVODE's own message for the last failure (never printed by CVODE)

  ~Integrator() {
    if (mem) CVodeFree(&mem);
    if (nls) SUNNonlinSolFree(nls);
    if (y) N_VDestroy(y);
    if (interpolated) N_VDestroy(interpolated);
    if (atol) N_VDestroy(atol);
    if (ctx) SUNContext_Free(&ctx);
  }
};

// Whether `integrator` (made for another model) can serve `model` as it is.
bool integrator_fits(const Integrator& integrator, const Model& model);

}  // namespace jumpsim
