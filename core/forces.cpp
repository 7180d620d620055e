#include "forces.hpp"

#include "kinematics.hpp"

#include <algorithm>
#include <limits>

namespace jumpsim {

namespace {

void add_point_force(Eigen::VectorXd& f, int b, const Vec2& arm_world, const Vec2& force) {
  f[3 * b] += force.x();
  f[3 * b + 1] += force.y();
  f[3 * b + 2] += cross(arm_world, force);
}

// Tension T = k (L - L0) + c dL/dt pulls a towards b and b towards a.
double add_linear_spring(const LinearSpring& s, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                         Eigen::VectorXd& f, SpringState* state = nullptr) {
  const Vec2 ra = R.arm(s.body_a, s.point_a), rb = R.arm(s.body_b, s.point_b);
  const Vec2 d = body_com(q, s.body_b) + rb - body_com(q, s.body_a) - ra;
  const double L = d.norm();
  if (L <= 0) return 0;  // coincident ends: no direction, no force
  const Vec2 u = d / L;
  const Vec2 va = Vec2(v[3 * s.body_a], v[3 * s.body_a + 1]) + v[3 * s.body_a + 2] * perp(ra);
  const Vec2 vb = Vec2(v[3 * s.body_b], v[3 * s.body_b + 1]) + v[3 * s.body_b + 2] * perp(rb);
  const double Ldot = u.dot(vb - va);
  const double T = s.stiffness * (L - s.natural_length) + s.damping * Ldot;
  add_point_force(f, s.body_a, ra, T * u);
  add_point_force(f, s.body_b, rb, -T * u);
  if (state) *state = {L, T};
  return s.damping * Ldot * Ldot;
}

}  // namespace

Vec2 epj_point_d(const Model& m) {
  const Epj& e = m.epj;
  return e.joint_point() + e.l_od * Vec2(std::cos(e.d_angle), std::sin(e.d_angle)) - m.bodies[e.body].com;
}
Vec2 epj_point_c(const Model& m) {
  const Epj& e = m.epj;
  const double angle_c = e.d_angle + e.sense * e.phi0;
  return e.module_joint_point() + e.l_oc * Vec2(std::cos(angle_c), std::sin(angle_c)) - m.bodies[e.module].com;
}

double epj_c_outside_module(const Model& m) {
  const Body& module = m.bodies[m.epj.module];
  const std::vector<Vec2>& poly = module.outline;
  if (poly.size() < 3) return 0;
  const Vec2 c = epj_point_c(m) + module.com;  // the module's body frame, like the outline
  bool inside = false;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % poly.size()];
    if ((a.y() > c.y()) != (b.y() > c.y()) && c.x() < a.x() + (c.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) inside = !inside;
    const Vec2 edge = b - a;
    const double s = edge.squaredNorm() > 0 ? std::clamp((c - a).dot(edge) / edge.squaredNorm(), 0.0, 1.0) : 0.0;
    nearest = std::min(nearest, (c - a - s * edge).norm());
  }
  return inside ? 0.0 : nearest;
}

double epj_phi(const Model& m, const Eigen::VectorXd& q) {
  return m.has_epj() ? m.epj.phi0 + epj_opening(m, q) : std::numeric_limits<double>::quiet_NaN();
}

double epj_phi_rate(const Model& m, const Eigen::VectorXd& v) {
  return m.epj.sense * (v[3 * m.epj.module + 2] - v[3 * m.epj.body + 2]);
}

double applied_forces(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v, Eigen::VectorXd& f) {
  return applied_forces(m, Rotations(q), q, v, f);
}

double applied_forces(const Model& m, const Rotations& R, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                      Eigen::VectorXd& f, const int* cluster_of_body) {
  f.setZero();
  for (std::size_t b = 0; b < m.bodies.size(); ++b) f[3 * b + 1] = -m.bodies[b].mass * m.gravity;
  auto internal = [&](int a, int b) { return cluster_of_body && cluster_of_body[a] == cluster_of_body[b]; };
  double dissipation = 0;
  for (const LinearSpring& s : m.springs)
    if (!internal(s.body_a, s.body_b)) dissipation += add_linear_spring(s, R, q, v, f);
  if (m.has_epj() && !internal(m.epj_spring.body_a, m.epj_spring.body_b))
    dissipation += add_linear_spring(m.epj_spring, R, q, v, f);
  for (const TorsionSpring& s : m.torsion_springs) {
    const Joint& j = m.joints[s.joint];
    if (internal(j.parent, j.child)) continue;
    const double qdot = joint_rate(m, v, s.joint);
    const double tau = s.preload + s.stiffness * (s.rest_angle - joint_angle(m, q, s.joint)) - s.damping * qdot;
    f[3 * j.child + 2] += tau;
    f[3 * j.parent + 2] -= tau;
    dissipation += s.damping * qdot * qdot;
  }
  return dissipation;
}

SpringState epj_spring(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  SpringState s;
  if (!m.has_epj()) return s;
  Eigen::VectorXd scratch = Eigen::VectorXd::Zero(q.size());
  add_linear_spring(m.epj_spring, Rotations(q), q, v, scratch, &s);
  return s;
}

Energy energy(const Model& m, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  Energy e;
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    const Body& body = m.bodies[b];
    e.kinetic += 0.5 * body.mass * (v[3 * b] * v[3 * b] + v[3 * b + 1] * v[3 * b + 1]) +
                 0.5 * body.inertia * v[3 * b + 2] * v[3 * b + 2];
    e.gravity += body.mass * m.gravity * q[3 * b + 1];
  }
  auto linear = [&](int a, const Vec2& pa, int b, const Vec2& pb, double k, double L0) {
    const double L = (world_point(q, b, pb) - world_point(q, a, pa)).norm();
    e.elastic += 0.5 * k * (L - L0) * (L - L0);
  };
  for (const LinearSpring& s : m.springs) linear(s.body_a, s.point_a, s.body_b, s.point_b, s.stiffness, s.natural_length);
  if (m.has_epj()) {
    const LinearSpring& s = m.epj_spring;
    linear(s.body_a, s.point_a, s.body_b, s.point_b, s.stiffness, s.natural_length);
  }
  for (const TorsionSpring& s : m.torsion_springs) {
    // U with dU/dq = -(preload + k (rest - q)), zero at the rest angle.
    const double x = joint_angle(m, q, s.joint) - s.rest_angle;
    e.elastic += 0.5 * s.stiffness * x * x - s.preload * x;
  }
  return e;
}

}  // namespace jumpsim
