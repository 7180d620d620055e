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

void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& v, ConstraintEval& out);
// The same with the body rotations at q already computed.
void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Rotations& R,
                          const Eigen::VectorXd& q, const Eigen::VectorXd& v, ConstraintEval& out);

}  // namespace jumpsim
