// The orchestrator: integrates each phase with CVODE, hands every root to its reset, and
// finishes with the closed-form rigid flight.
#pragma once

#include "model.hpp"
#include "outputs.hpp"
#include "workspace.hpp"

namespace jumpsim {

struct SimulationOptions {
  TrajectoryWriter* trajectory = nullptr;  // samples every Model::outputs.trajectory_step and at each event
  double tolerance_scale = 1.0;            // multiplies rtol and atol (convergence studies)
  // Solve for the constraint forces at every step's end instead of reusing the step's own
  // when the force guards are clear of zero (see evaluate_guards); for the tests that
  // compare the two.
  bool exact_force_guards = false;
};

// Runs one jump from the model's assembled initial pose. Reuses ws (and its CVODE memory)
// from run to run; ws must have been made for this model.
Result simulate(const Model& model, Workspace& ws, const SimulationOptions& options = {});

// Convenience: a fresh workspace for one run.
Result simulate(const Model& model, const SimulationOptions& options = {});

}  // namespace jumpsim
