// Constraint rows c(q) = 0 of the current mode, their Jacobian J = dc/dq and the
// velocity-product term gamma = dJ/dt v, so that the acceleration-level constraint is
// J a + gamma = 0. Sign convention of unilateral rows: c >= 0 is admissible and a
// positive multiplier pushes the system back into it.
#pragma once

#include "kinematics.hpp"
#include "mode.hpp"
#include "model.hpp"

#include <Eigen/Core>

#include <vector>

namespace jumpsim {

struct ConstraintEval {
  Eigen::MatrixXd J;      // rows x n
  Eigen::VectorXd c;      // position residual
  Eigen::VectorXd gamma;  // velocity product
};

// For each body, the rows of the current layout that involve it (the sparsity of J, fixed
// within a mode), in increasing order.
void rows_by_body(const Model& model, const RowLayout& layout, std::vector<std::vector<int>>& out);

// Welds merge bodies into rigid clusters for the equations of motion (dynamics.cpp). The
// bodies a shut or relocked EPJ or a locked stop holds together move as one: their relative
// coordinates drop out, and with them the rows that hold them (the weld's angle row and the
// position rows of every joint inside a cluster). A cluster's coordinates are the position of
// its CoM and its angle. Fixed within a mode.
struct Clusters {
  int count = 0;                      // clusters, 3 coordinates each
  std::vector<int> of_body;           // cluster of each body
  std::vector<int> first, members;    // cluster k's bodies: members[first[k]] .. members[first[k + 1] - 1]
  std::vector<int> row;               // per row of the layout: its row among the merged rows, -1 if dropped
  int rows = 0;                       // merged rows
  std::vector<std::vector<int>> rows_of_cluster;  // the sparsity of the merged J, as rows_by_body
  bool merges() const { return count < static_cast<int>(of_body.size()); }
};
// Fills `out` for the mode (rows_of_body: rows_by_body of the layout).
void cluster_bodies(const Model& model, const Mode& mode, const RowLayout& layout,
                    const std::vector<std::vector<int>>& rows_of_body, Clusters& out);

// Where each body sits in its cluster at the state being evaluated.
struct ClusterFrame {
  const Clusters* clusters = nullptr;
  const Vec2* offset = nullptr;  // per body: its CoM minus its cluster's CoM, world axes
  const double* rate = nullptr;  // per cluster: angular velocity
};

void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& v, ConstraintEval& out);
// The same with the body rotations at q already computed.
void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Rotations& R,
                          const Eigen::VectorXd& q, const Eigen::VectorXd& v, ConstraintEval& out);
// The merged rows in the clusters' coordinates: J (clusters.rows x 3 clusters.count) and
// gamma; c is left alone (the position residuals are the same in any coordinates).
void evaluate_merged_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Rotations& R,
                                 const Eigen::VectorXd& q, const ClusterFrame& frame, ConstraintEval& out);

}  // namespace jumpsim
