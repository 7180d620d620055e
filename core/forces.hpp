// Applied (non-constraint) generalised forces and the energies that go with them.
#pragma once

#include "kinematics.hpp"
#include "model.hpp"

#include <Eigen/Core>

namespace jumpsim {

// Generalised force f (size n: Fx, Fy, torque about the CoM for each body) from gravity and
// every spring and damper; returns the power they dissipate (W, >= 0).
double applied_forces(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v, Eigen::VectorXd& f);
// The same with the body rotations at q already computed. With cluster_of_body (a cluster
// index per body: bodies welded together share one), the springs between two bodies of one
// cluster are left out: their forces and moments on the cluster cancel, and a rigid spring
// dissipates nothing.
double applied_forces(const Model& model, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                      Eigen::VectorXd& f, const int* cluster_of_body = nullptr);

struct Energy {
  double kinetic = 0, gravity = 0, elastic = 0;
  double total() const { return kinetic + gravity + elastic; }
};
Energy energy(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

// Tension (N) and length (m) of the EPJ spring CD.
struct SpringState {
  double length = 0, tension = 0;
};
SpringState epj_spring(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

// EPJ attachment points relative to the CoM of body (D) and module (C).
Vec2 epj_point_d(const Model& model);
Vec2 epj_point_c(const Model& model);

// How far the spring's end C lies outside its module's outline polygon (m; 0 when on or inside
// it): the length of the arm that must carry C beyond the part. 0 without an outline.
double epj_c_outside_module(const Model& model);

// The EPJ angle phi (rad) between OD and OC, counter-clockwise from OD.
double epj_phi(const Model& model, const Eigen::VectorXd& q);
// Its rate (rad/s): positive while the EPJ opens.
double epj_phi_rate(const Model& model, const Eigen::VectorXd& v);

}  // namespace jumpsim
