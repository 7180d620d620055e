// The CVODE objects a Workspace keeps from run to run (created once, re-initialised per phase).
#pragma once

#include "events.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_nonlinearsolver.h>

#include <vector>

namespace jumpsim {

// CVODE with BDF and projection. Why this integrator: the equations of motion are an
// index-3 DAE reduced to an ODE in maximal coordinates, which drifts off the constraint
// manifold; CVODE's projection (CVodeSetProjFn, BDF only) pulls the state back after every
// step in the mass metric, keeping joints closed to ~1e-12 m, and its root finding locates
// every guard. The system is not stiff (the fastest mode, the EPJ spring on the module,
// has a period of milliseconds against steps of ~0.1 ms), so the BDF corrector is solved by
// fixed-point iteration: no Jacobian, no linear algebra beyond our own constraint solve.
struct Integrator {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr, atol = nullptr;
  SUNNonlinearSolver nls = nullptr;
  bool initialized = false;
  std::vector<int> roots;
  int n = 0;
  double proj_tol = 1e-12;
  struct Workspace* ws = nullptr;
  HybridState* hybrid = nullptr;  // of the run in progress, for the guards

  ~Integrator() {
    if (mem) CVodeFree(&mem);
    if (nls) SUNNonlinSolFree(nls);
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    if (ctx) SUNContext_Free(&ctx);
  }
};

}  // namespace jumpsim
