// Planar rigid-body kinematics on the maximal coordinates q = [x_i, y_i, theta_i] (CoM
// position and frame angle of each body i) and their rates v.
#pragma once

#include "model.hpp"
#include "trig.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>

namespace jumpsim {

using Eigen::VectorXd;

inline Vec2 perp(const Vec2& r) { return {-r.y(), r.x()}; }  // omega x r for unit omega
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
inline Vec2 rotate(double angle, const Vec2& r) {
  const SinCos a = sin_cos(angle);  // the same values as Rotations gives
  return {a.c * r.x() - a.s * r.y(), a.s * r.x() + a.c * r.y()};
}

constexpr int kMaxBodies = 64;  // the loader refuses more; keeps the hot path on the stack

// cos and sin of every body's angle, computed once per evaluation of the equations.
class Rotations {
 public:
  Rotations() = default;
  explicit Rotations(const VectorXd& q) { set(q); }
  void set(const VectorXd& q) { sin_cos(q.data() + 2, 3, static_cast<int>(q.size() / 3), s_.data(), c_.data()); }
  Vec2 arm(int b, const Vec2& local) const {
    return {c_[b] * local.x() - s_[b] * local.y(), s_[b] * local.x() + c_[b] * local.y()};
  }

 private:
  std::array<double, kMaxBodies> c_, s_;
};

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

// The EPJ's opening beyond its stop: phi - phi0 = sense (theta_module - theta_body).
inline double epj_opening(const Model& m, const VectorXd& q) { return m.epj.sense * joint_angle(m, q, m.epj_joint); }

}  // namespace jumpsim
