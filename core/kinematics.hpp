// Planar rigid-body kinematics on the maximal coordinates q = [x_i, y_i, theta_i] (CoM
// position and frame angle of each body i) and their rates v.
#pragma once

#include "model.hpp"

#include <Eigen/Core>

#include <cmath>

namespace jumpsim {

using Eigen::VectorXd;

inline Vec2 perp(const Vec2& r) { return {-r.y(), r.x()}; }  // omega x r for unit omega
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Vec2 rotate(double angle, const Vec2& r) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * r.x() - s * r.y(), s * r.x() + c * r.y()};
}

inline Vec2 body_com(const VectorXd& q, int b) { return {q[3 * b], q[3 * b + 1]}; }
inline double body_angle(const VectorXd& q, int b) { return q[3 * b + 2]; }

// Arm of a CoM-relative local point in world axes.
inline Vec2 arm(const VectorXd& q, int b, const Vec2& local) { return rotate(q[3 * b + 2], local); }
inline Vec2 world_point(const VectorXd& q, int b, const Vec2& local) { return body_com(q, b) + arm(q, b, local); }
inline Vec2 world_velocity(const VectorXd& q, const VectorXd& v, int b, const Vec2& local) {
  return Vec2(v[3 * b], v[3 * b + 1]) + v[3 * b + 2] * perp(arm(q, b, local));
}

inline double joint_angle(const Model& m, const VectorXd& q, int j) {
  return q[3 * m.joints[j].child + 2] - q[3 * m.joints[j].parent + 2];
}
inline double joint_rate(const Model& m, const VectorXd& v, int j) {
  return v[3 * m.joints[j].child + 2] - v[3 * m.joints[j].parent + 2];
}

// The EPJ's opening beyond its stop: phi - phi0 = theta_module - theta_body.
inline double epj_opening(const Model& m, const VectorXd& q) { return joint_angle(m, q, m.epj_joint); }

}  // namespace jumpsim
