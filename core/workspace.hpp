// Per-simulation scratch: the current mode and every buffer the right-hand side, the
// projection and the impacts need, sized when the mode changes so that the integration
// itself never allocates. One Workspace per thread; the Model is shared read-only.
#pragma once

#include "constraints.hpp"
#include "joint_coordinates.hpp"
#include "mode.hpp"
#include "model.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace jumpsim {

struct Integrator;  // CVODE state (simulate.cpp), kept across runs to avoid re-creating it

struct Workspace {
  explicit Workspace(const Model& model);
  ~Workspace();
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;

  // Makes the workspace serve another model (the next point of a sweep). The CVODE memory is
  // kept when the new model needs the same one (coordinates, guards, method), so that a
  // sweep creates it once per thread, not once per point.
  void bind(const Model& model);

  // Switches the constraint set and resizes the row-dependent buffers (allocates).
  void set_mode(const Mode& mode);

  const Model* model;
  int n;  // coordinates, 3 per body
  Mode mode;
  RowLayout layout;

  Eigen::VectorXd inv_mass;  // diagonal of M^-1
  ConstraintEval constraints;
  Eigen::VectorXd q, v, f, a, lambda, dq, row_scratch;
  Eigen::MatrixXd A;          // J M^-1 J^T, then its factor L^T of L D L^T in the strict upper triangle
  Eigen::VectorXd inv_pivot;  // 1 / D(i, i)
  std::vector<std::vector<int>> rows_of_body;  // sparsity of J in this mode
  double dissipation = 0;  // W, from the last dynamics evaluation

  // The right-hand side's system with the mode's welds merged (Clusters); its own buffers
  // beside those of the whole system, which the projections and impacts use.
  struct Merged {
    Clusters clusters;
    ConstraintEval constraints;                  // merged rows x 3 clusters
    Eigen::VectorXd inv_mass, f, a, lambda;      // per cluster coordinate / merged row
    Eigen::MatrixXd A;
    Eigen::VectorXd inv_pivot;
    std::vector<Vec2> offset;                    // per body (ClusterFrame)
    std::vector<double> rate;                    // per cluster (ClusterFrame)
  } merged;
  // The mode in joint coordinates (joint_coordinates.hpp), for dopri5's right-hand side.
  // Built by the first joint_coordinates() after a mode change, at the start of a phase, so
  // that the modes an event's settling passes through and the closed-form flight never build
  // it; within the phase, `joint` is what that call returned.
  JointCoordinates& joint_coordinates();
  JointCoordinates joint;
  bool joint_current = false;  // joint is the current mode's
  // The constraint forces of CVODE's last right-hand side and its time (NaN: none in this
  // mode), for the guards at the end of the same step (evaluate_guards).
  Eigen::VectorXd step_lambda;
  double step_lambda_time = 0;
  bool step_lambda_pending = false;  // in joint coordinates: step_lambda still to be finished from the last one

  std::unique_ptr<Integrator> integrator;
};

}  // namespace jumpsim
