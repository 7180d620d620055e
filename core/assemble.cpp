#include "assemble.hpp"

#include "constraints.hpp"
#include "kinematics.hpp"
#include "load.hpp"

#include <Eigen/LU>

#include <string>
#include <vector>

namespace jumpsim {

namespace {

// Joints whose angle is imposed at t = 0: given angles, the EPJ (shut) excluded since its
// weld row is already part of the initial mode.
std::vector<int> driven_joints(const Model& m) {
  std::vector<int> out;
  for (std::size_t j = 0; j < m.joints.size(); ++j)
    if (m.joints[j].has_initial_angle && static_cast<int>(j) != m.epj_joint) out.push_back(static_cast<int>(j));
  return out;
}

// A first guess by walking the joint tree from its root with the given angles (coupled
// joints from their drivers, the rest at zero).
Eigen::VectorXd tree_guess(const Model& m) {
  const int nb = static_cast<int>(m.bodies.size());
  std::vector<double> angle(m.joints.size(), 0.0);
  for (std::size_t j = 0; j < m.joints.size(); ++j) angle[j] = m.joints[j].angle_guess;
  for (int pass = 0; pass < 4; ++pass)
    for (const Coupling& c : m.couplings) angle[c.joint] = c.ratio * angle[c.driver] + c.offset;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(3 * nb);
  std::vector<bool> placed(nb, false);
  std::vector<int> parent_joint(nb, -1);
  for (std::size_t j = 0; j < m.joints.size(); ++j) parent_joint[m.joints[j].child] = static_cast<int>(j);
  for (int b = 0; b < nb; ++b)
    if (parent_joint[b] < 0) {  // the root, at the origin
      placed[b] = true;
      q[3 * b + 2] = m.bodies[b].initial_angle;
    }
  for (int sweep = 0; sweep < nb; ++sweep)
    for (int b = 0; b < nb; ++b) {
      const int j = parent_joint[b];
      if (placed[b] || !placed[m.joints[j].parent]) continue;
      const Joint& jt = m.joints[j];
      q[3 * b + 2] = q[3 * jt.parent + 2] + angle[j];
      const Vec2 at = world_point(q, jt.parent, jt.parent_point);
      q.segment<2>(3 * b) = at - arm(q, b, jt.child_point);
      placed[b] = true;
    }
  // Move the whole guess so that the foot sits at its anchor.
  const Vec2 shift = Vec2(m.ground_x_foot, 0.0) - world_point(q, m.foot.point.body, m.foot.point.local);
  for (int b = 0; b < nb; ++b) q.segment<2>(3 * b) += shift;
  return q;
}

}  // namespace

namespace {

double smallest_pivot_ratio(const Eigen::PartialPivLU<Eigen::MatrixXd>& lu) {
  const Eigen::VectorXd pivots = lu.matrixLU().diagonal().cwiseAbs();
  const double largest = pivots.maxCoeff();
  return largest > 0 ? pivots.minCoeff() / largest : 0.0;
}

}  // namespace

Eigen::VectorXd assemble_initial_pose(const Model& m) {
  const Mode mode = initial_mode(m);
  const RowLayout layout = layout_rows(m, mode);
  const std::vector<int> driven = driven_joints(m);
  std::vector<int> pitched;  // bodies with an imposed absolute angle
  for (std::size_t b = 0; b < m.bodies.size(); ++b)
    if (m.bodies[b].has_initial_angle) pitched.push_back(static_cast<int>(b));
  const int n = m.dof_coordinates();
  const int rows = layout.rows + static_cast<int>(driven.size() + pitched.size());
  auto hint = [&] {
    return " (closures: joints, couplings, shut EPJ, pinned foot and " + std::to_string(m.initial_contacts.size()) +
      " initial contact(s); plus " + std::to_string(driven.size()) + " joint angle(s) and " +
      std::to_string(pitched.size()) + " body angle(s))";
  };
  if (rows != n)
    throw InputError(m.source, "/joints",
                     "initial pose cannot be assembled: " + std::to_string(rows) + " conditions for " + std::to_string(n) +
                         " coordinates" + hint() + "; give " + (rows < n ? "more" : "fewer") + " joint angles or initial contacts");

  ConstraintEval ce;
  ce.J.resize(layout.rows, n);
  ce.c.resize(layout.rows);
  ce.gamma.resize(layout.rows);
  Eigen::MatrixXd Jr(rows, n);
  Eigen::VectorXd r(rows);
  const Eigen::VectorXd zero_v = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd q = tree_guess(m);

  auto residual = [&](const Eigen::VectorXd& x) {
    evaluate_constraints(m, mode, layout, x, zero_v, ce);
    Jr.topRows(layout.rows) = ce.J;
    r.head(layout.rows) = ce.c;
    for (std::size_t k = 0; k < driven.size(); ++k) {
      const Joint& j = m.joints[driven[k]];
      const int row = layout.rows + static_cast<int>(k);
      Jr.row(row).setZero();
      Jr(row, 3 * j.child + 2) = 1.0;
      Jr(row, 3 * j.parent + 2) = -1.0;
      r[row] = joint_angle(m, x, driven[k]) - j.initial_angle;
    }
    for (std::size_t k = 0; k < pitched.size(); ++k) {
      const int row = layout.rows + static_cast<int>(driven.size() + k);
      Jr.row(row).setZero();
      Jr(row, 3 * pitched[k] + 2) = 1.0;
      r[row] = x[3 * pitched[k] + 2] - m.bodies[pitched[k]].initial_angle;
    }
    return r.cwiseAbs().maxCoeff();
  };

  double res = residual(q);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(Jr);
  if (smallest_pivot_ratio(lu) < 1e-10) {
    // Dependent conditions are a property of the model, not of the iterate: the rank at the
    // start tells (a singular Jacobian met later ends in a residual that does not fall).
    // A tiny pivot of the partial-pivoting LU flags it cheaply; full pivoting confirms and
    // counts the missing conditions.
    Eigen::FullPivLU<Eigen::MatrixXd> rank_check(Jr);
    rank_check.setThreshold(1e-10);
    if (rank_check.rank() < n)
      throw InputError(m.source, "/joints",
                       "initial pose cannot be assembled: the conditions are dependent (" +
                         std::to_string(n - rank_check.rank()) + " degree(s) of freedom left undetermined)" + hint());
  }
  for (int it = 0; it < 50 && res > 1e-13; ++it) {
    if (it > 0) lu.compute(Jr);  // Jr is at q: the last residual evaluated is the step taken
    const Eigen::VectorXd step = lu.solve(r);
    double t = 1.0;  // backtracking keeps Newton from jumping to a far branch
    for (int ls = 0; ls < 30; ++ls, t *= 0.5) {
      const Eigen::VectorXd trial = q - t * step;
      const double trial_res = residual(trial);
      if (trial_res < res || ls == 29) {
        q = trial;
        res = trial_res;
        break;
      }
    }
  }
  if (!(res <= 1e-10))
    throw InputError(m.source, "/joints",
                     "initial pose cannot be assembled: closure residual " + std::to_string(res) + " after Newton" + hint());

  for (std::size_t k = 0; k < m.contacts.size(); ++k) {
    const double y = world_point(q, m.contacts[k].body, m.contacts[k].local).y();
    if (y < -1e-9)
      throw InputError(m.source, "/bodies/" + std::to_string(m.contacts[k].body) + "/outline",
                       "initial pose puts " + m.contacts[k].name + " " + std::to_string(-y * 1e3) + " mm below the ground");
  }
  for (std::size_t s = 0; s < m.stops.size(); ++s) {
    const JointStop& st = m.stops[s];
    if (st.side * (st.limit - joint_angle(m, q, st.joint)) < 0)
      throw InputError(m.source, "/stops/" + std::to_string(s), "initial pose is beyond the stop '" + st.name + "'");
  }
  return q;
}

}  // namespace jumpsim
