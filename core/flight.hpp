// Rigid flight after the last lock: every body moves as one rigid body under gravity, so
// the motion has a closed form and is never integrated.
#pragma once

#include "model.hpp"

#include <Eigen/Core>

namespace jumpsim {

struct Ballistic {
  double t0 = 0;
  Eigen::VectorXd q0;       // body coordinates at t0
  Vec2 com0, vcom0;         // system CoM and its velocity at t0
  double omega = 0;         // common angular velocity, rad/s
  double gravity = 9.81;

  // Body coordinates and rates at time t >= t0.
  void state_at(double t, Eigen::VectorXd& q, Eigen::VectorXd& v) const;
  Vec2 com_at(double t) const;
  // Time of the CoM's highest point (t0 if it is already falling).
  double apex_time() const;
};

Ballistic make_ballistic(const Model& model, double t0, const Eigen::VectorXd& q, const Eigen::VectorXd& v);

struct Touchdown {
  bool found = false;
  double t = 0;
  int contact = -1;  // index into Model::contacts, or -1 for the foot
};

// First time after t0 (up to t_end) that any contact point (outline vertices and the foot)
// comes down to y = 0. Starts where the CoM is first low enough for any point to reach the
// ground, samples finely enough that each point's height has at most one extremum per
// interval, then brackets either a sign change or a dip below zero and refines it by
// bisection to machine precision.
Touchdown find_touchdown(const Model& model, const Ballistic& b, double t_end);

}  // namespace jumpsim
