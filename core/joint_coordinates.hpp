// Joint (minimal) coordinates of a mode, for the right-hand side under dopri5.
//
// The bodies form a tree along the joints, rooted at the foot's body: pinned to the ground at
// the foot anchor in stance (one coordinate, the root's angle), floating otherwise (x, y of
// its CoM and its angle). Every joint angle q_j = theta_child - theta_parent is affine in z:
// a free joint's angle is a coordinate; a welded joint's (shut or relocked EPJ: 0, locked
// stop: its limit) a constant; a coupled joint's ratio q_driver + offset. So the rows that
// hold the joints together, the couplings, the welds and the pinned foot hold by
// construction; the rest (a held stop, the EPJ at its stop, the contacts on the ground) stay
// as multiplier rows, J_z = J dq/dz, solved with the small mass matrix
//   M_z zddot = (dq/dz)^T (f - M dJ/dt zdot) + J_z^T lambda,   J_z zddot + gamma_z = 0.
// The pinned foot's reaction follows from Newton's law on the whole system.
#pragma once

#include "constraints.hpp"
#include "kinematics.hpp"
#include "mode.hpp"
#include "model.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace jumpsim {

struct Workspace;

constexpr int kMaxJointCoordinates = 16;

struct JointCoordinates {
  // Set per mode (build_joint_coordinates).
  bool supported = false;
  std::string unsupported;  // why the mode falls back to maximal coordinates
  int root = -1;            // the foot's body
  bool pinned = false;      // the root turns about the foot anchor
  Vec2 anchor = Vec2::Zero();  // the world point the foot is pinned to
  int count = 0;            // n_z
  int root_coordinates = 0; // 1 pinned, 3 floating
  std::vector<int> order;   // bodies, each after its tree parent, the root first
  struct Link {
    int parent = -1;                  // tree parent body, -1 for the root
    Vec2 parent_point = Vec2::Zero(); // the joint on the parent and on this body, CoM-relative body frames
    Vec2 point = Vec2::Zero();
    double sign = 1;                  // theta = theta_parent + sign q_joint
    int coordinate = -1;              // q_joint = ratio z[coordinate] + offset (-1: the constant offset)
    double ratio = 0, offset = 0;
  };
  std::vector<Link> link;             // per body
  std::vector<int> coordinate_joint;  // per coordinate from root_coordinates on: its joint
  Clusters multiplier_rows;           // each body its own cluster; row: the layout's multiplier rows
  std::vector<int> multiplier_row;    // per multiplier row: its layout row
  std::vector<int> contact_rows;      // the layout rows of the contacts on the ground

  // Constants of the mode's tree (size_scratch).
  struct Kernels;                     // the functions below, compiled for this count of coordinates
  const Kernels* kernels = nullptr;
  std::vector<double> mass_diagonal;  // n: m, m, I per body
  Eigen::MatrixXd angular_mass;       // n_z x n_z: sum_b I_b (dw_b/dz)^T (dw_b/dz)

  // Scratch of the right-hand side, sized per mode.
  Rotations rotations;                // of the last forward kinematics (right-hand side or maximal_state)
  std::vector<Vec2> parent_arm, arm;  // per body: R_parent parent_point, R point (world axes)
  Eigen::MatrixXd jacobian;           // n x n_z: dq/dz; its angular rows are constants of the mode
  Eigen::VectorXd bias;               // n: dJ/dt zdot, the accelerations at zddot = 0
  Eigen::MatrixXd mass;               // M_z, then its factor
  Eigen::VectorXd inv_pivot, force;   // n_z
  Eigen::VectorXd accelerations;      // n_z: zddot of the last right-hand side
  ConstraintEval rows;                // the multiplier rows in maximal coordinates
  std::vector<Vec2> zero_offset;      // per body (ClusterFrame of multiplier_rows)
  std::vector<double> rate;           // per body: angular velocity
  Eigen::MatrixXd row_jacobian;       // n_r x n_z
  Eigen::VectorXd row_gamma, row_lambda, schur_pivot;
  Eigen::MatrixXd response;           // n_z x n_r: M_z^-1 J_z^T
  Eigen::MatrixXd schur;              // J_z M_z^-1 J_z^T
};

// The tree, the coordinates and the multiplier rows of the mode (welds: cluster_bodies of
// the mode). Allocates.
void build_joint_coordinates(const Model& model, const Mode& mode, const RowLayout& layout, const Clusters& welds,
                             JointCoordinates& out);

// (z, zdot) of a state (q, v) on the manifold: exact there.
void joint_state(const Model& model, const JointCoordinates& jc, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                 double* z, double* zdot);

// (q, v) from (z, zdot): forward kinematics. Allocation-free.
void maximal_state(const Model& model, JointCoordinates& jc, const double* z, const double* zdot, Eigen::VectorXd& q,
                   Eigen::VectorXd& v);

// The right-hand side in joint coordinates: zddot, and in the workspace q, v (forward
// kinematics), a (maximal accelerations), f, dissipation and lambda in the maximal layout,
// for the rows the guards read (the multiplier rows and the pinned foot; NaN for the rows
// the tree satisfies). False if the multiplier rows are degenerate. Allocation-free.
bool solve_joint_dynamics(Workspace& ws, const double* z, const double* zdot, double* zddot);

// The same in two parts, for an integrator whose inner stages need only zddot: the first
// fills zddot, q, v, f and the dissipation; the second a and lambda of the last first part.
bool solve_joint_accelerations(Workspace& ws, const double* z, const double* zdot, double* zddot);
void finish_joint_dynamics(Workspace& ws);

// The sum over the maximal coordinates i of (dq_i / wq_i)^2 + (dv_i / wv_i)^2, the motion of
// the bodies that the joint-space changes (dz, dzdot) make to first order, dq = (dq/dz) dz
// and dv = (dq/dz) dzdot, weighted by w = atol + rtol |q|, atol + rtol |v|; dq/dz, q and v
// of the last right-hand side.
double maximal_error_sum(const Workspace& ws, const double* dz, const double* dzdot, const double* atol_q,
                         const double* atol_v, double rtol);

}  // namespace jumpsim
