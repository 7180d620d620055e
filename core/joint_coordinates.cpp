#include "joint_coordinates.hpp"

#include "dynamics.hpp"
#include "forces.hpp"
#include "workspace.hpp"

#include <limits>

namespace jumpsim {

namespace {

// q_joint = ratio z[coordinate] + offset.
struct AngleRelation {
  int coordinate = -1;
  double ratio = 0, offset = 0;
};

// The angle a weld holds the joint at: a locked stop's limit, or the EPJ's phi = phi0.
double weld_angle(const Model& m, const Mode& mode, int joint) {
  for (std::size_t s = 0; s < m.stops.size(); ++s)
    if (m.stops[s].joint == joint && mode.stops[s] == StopState::locked) return m.stops[s].limit;
  return 0.0;
}

bool fail(JointCoordinates& jc, const std::string& why) {
  jc.supported = false;
  jc.unsupported = why;
  return false;
}

bool build(const Model& m, const Mode& mode, const RowLayout& layout, const Clusters& welds, JointCoordinates& jc) {
  const int nb = static_cast<int>(m.bodies.size()), nj = static_cast<int>(m.joints.size());
  jc.pinned = mode.foot_pinned;
  jc.anchor = mode.foot_anchor;
  jc.root = m.foot.point.body;
  jc.root_coordinates = jc.pinned ? 1 : 3;
  jc.count = jc.root_coordinates;
  jc.coordinate_joint.clear();

  std::vector<int> coupling_of(nj, -1);
  for (std::size_t c = 0; c < m.couplings.size(); ++c) {
    if (coupling_of[m.couplings[c].joint] >= 0) return fail(jc, "two couplings on one joint");
    coupling_of[m.couplings[c].joint] = static_cast<int>(c);
  }
  auto welded = [&](int j) { return welds.of_body[m.joints[j].parent] == welds.of_body[m.joints[j].child]; };
  std::vector<AngleRelation> relation(nj);
  for (int j = 0; j < nj; ++j) {
    if (welded(j)) relation[j] = {-1, 0.0, weld_angle(m, mode, j)};
    else if (coupling_of[j] < 0) {
      relation[j] = {jc.count++, 1.0, 0.0};
      jc.coordinate_joint.push_back(j);
    }
  }
  for (int j = 0; j < nj; ++j) {
    if (coupling_of[j] < 0) continue;
    const Coupling& cp = m.couplings[coupling_of[j]];
    if (welded(j)) return fail(jc, "a coupled joint welded while its driver may move");
    if (coupling_of[cp.driver] >= 0) return fail(jc, "a coupling driven by a coupled joint");
    const AngleRelation& d = relation[cp.driver];
    relation[j] = {d.coordinate, cp.ratio * d.ratio, cp.ratio * d.offset + cp.offset};
  }
  if (jc.count > kMaxJointCoordinates) return fail(jc, "more than kMaxJointCoordinates coordinates");

  // The tree: breadth first from the root along the joints.
  jc.link.assign(nb, JointCoordinates::Link{});
  jc.order.assign(1, jc.root);
  std::vector<std::uint8_t> reached(nb, 0), used(nj, 0);
  reached[jc.root] = 1;
  for (std::size_t i = 0; i < jc.order.size(); ++i) {
    const int p = jc.order[i];
    for (int j = 0; j < nj; ++j) {
      const Joint& J = m.joints[j];
      if (used[j] || (J.parent != p && J.child != p)) continue;
      used[j] = 1;
      const bool forward = J.parent == p;
      const int b = forward ? J.child : J.parent;
      if (reached[b]) return fail(jc, "a closed loop of joints");
      reached[b] = 1;
      JointCoordinates::Link& l = jc.link[b];
      l.parent = p;
      l.parent_point = forward ? J.parent_point : J.child_point;
      l.point = forward ? J.child_point : J.parent_point;
      l.sign = forward ? 1.0 : -1.0;
      l.coordinate = relation[j].coordinate;
      l.ratio = relation[j].ratio;
      l.offset = relation[j].offset;
      jc.order.push_back(b);
    }
  }
  if (static_cast<int>(jc.order.size()) != nb) return fail(jc, "bodies not joined to the foot's");

  // The rows the tree does not satisfy: held stops, the EPJ at its stop, the contacts.
  jc.multiplier_row.clear();
  if (layout.epj_row >= 0 && mode.epj == EpjState::at_stop) {
    if (welded(m.epj_joint)) return fail(jc, "the EPJ held at its stop inside a weld");
    jc.multiplier_row.push_back(layout.epj_row);
  }
  for (std::size_t s = 0; s < m.stops.size(); ++s) {
    if (mode.stops[s] != StopState::at_stop) continue;
    if (welded(m.stops[s].joint)) return fail(jc, "a held stop inside a weld");
    jc.multiplier_row.push_back(layout.stop_row[s]);
  }
  for (std::size_t k = 0; k < m.contacts.size(); ++k)
    if (layout.contact_row[k] >= 0) jc.multiplier_row.push_back(layout.contact_row[k]);
  Clusters& c = jc.multiplier_rows;
  c.count = nb;
  c.of_body.resize(nb);
  c.first.resize(nb + 1);
  c.members.resize(nb);
  for (int b = 0; b < nb; ++b) c.of_body[b] = c.members[b] = c.first[b] = b;
  c.first[nb] = nb;
  c.row.assign(layout.rows, -1);
  c.rows = static_cast<int>(jc.multiplier_row.size());
  for (int r = 0; r < c.rows; ++r) c.row[jc.multiplier_row[r]] = r;
  c.rows_of_cluster.clear();
  jc.supported = true;
  jc.unsupported.clear();
  return true;
}

void size_scratch(const Model& m, JointCoordinates& jc) {
  const int nb = static_cast<int>(m.bodies.size()), n = 3 * nb, nz = jc.count, nr = jc.multiplier_rows.rows;
  jc.parent_arm.assign(nb, Vec2::Zero());
  jc.arm.assign(nb, Vec2::Zero());
  jc.jacobian.setZero(n, nz);
  jc.bias.setZero(n);
  jc.mass.setZero(nz, nz);
  jc.inv_pivot.setZero(nz);
  jc.force.setZero(nz);
  jc.rows.J.setZero(nr, n);
  jc.rows.c.setZero(nr);
  jc.rows.gamma.setZero(nr);
  jc.zero_offset.assign(nb, Vec2::Zero());
  jc.rate.assign(nb, 0.0);
  jc.row_jacobian.setZero(nr, nz);
  jc.row_gamma.setZero(nr);
  jc.row_lambda.setZero(nr);
  jc.schur_pivot.setZero(nr);
  jc.response.setZero(nz, nr);
  jc.schur.setZero(nr, nr);
}

// Every body's angle from z, into q.
void set_angles(const JointCoordinates& jc, const double* z, Eigen::VectorXd& q) {
  q[3 * jc.root + 2] = z[jc.pinned ? 0 : 2];
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i];
    const JointCoordinates::Link& l = jc.link[b];
    const double angle = l.coordinate >= 0 ? l.ratio * z[l.coordinate] + l.offset : l.offset;
    q[3 * b + 2] = q[3 * l.parent + 2] + l.sign * angle;
  }
}

// The arms of the tree's joints (and the pinned foot's) in world axes at the angles R.
void set_arms(const Model& m, JointCoordinates& jc, const Rotations& R) {
  if (jc.pinned) jc.arm[jc.root] = R.arm(jc.root, m.foot.point.local);  // the foot from the root's CoM
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i];
    const JointCoordinates::Link& l = jc.link[b];
    jc.parent_arm[b] = R.arm(l.parent, l.parent_point);
    jc.arm[b] = R.arm(b, l.point);
  }
}

// The maximal velocities (3 per body) of the joint rates zdot: the tree's velocity
// propagation, v_b = v_parent + w_parent x r_parent - w_b x r_b at the joint.
void propagate_velocity(const JointCoordinates& jc, const Vec2& foot_arm, const double* zdot, double* v) {
  const int r = jc.root;
  if (jc.pinned) {
    const double w = zdot[0];
    const Vec2 vr = -w * perp(foot_arm);
    v[3 * r] = vr.x();
    v[3 * r + 1] = vr.y();
    v[3 * r + 2] = w;
  } else {
    for (int i = 0; i < 3; ++i) v[3 * r + i] = zdot[i];
  }
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i], p = jc.link[b].parent;
    const JointCoordinates::Link& l = jc.link[b];
    const double wp = v[3 * p + 2];
    const double w = wp + (l.coordinate >= 0 ? l.sign * l.ratio * zdot[l.coordinate] : 0.0);
    const Vec2 vb = Vec2(v[3 * p], v[3 * p + 1]) + wp * perp(jc.parent_arm[b]) - w * perp(jc.arm[b]);
    v[3 * b] = vb.x();
    v[3 * b + 1] = vb.y();
    v[3 * b + 2] = w;
  }
}

// The root's CoM from the foot anchor (pinned) or z, then the others along the tree.
void place_bodies(const JointCoordinates& jc, const double* z, Eigen::VectorXd& q) {
  const int r = jc.root;
  const Vec2 com = jc.pinned ? Vec2(jc.anchor - jc.arm[r]) : Vec2(z[0], z[1]);
  q[3 * r] = com.x();
  q[3 * r + 1] = com.y();
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i], p = jc.link[b].parent;
    const Vec2 c = body_com(q, p) + jc.parent_arm[b] - jc.arm[b];
    q[3 * b] = c.x();
    q[3 * b + 1] = c.y();
  }
}

}  // namespace

void build_joint_coordinates(const Model& model, const Mode& mode, const RowLayout& layout, const Clusters& welds,
                             JointCoordinates& out) {
  if (model.bodies.empty() || model.foot.point.body < 0) {
    fail(out, "no foot");
    out.count = 0;
    return;
  }
  if (!build(model, mode, layout, welds, out)) out.count = std::min(out.count, kMaxJointCoordinates);
  if (out.supported) size_scratch(model, out);
}

void joint_state(const Model& m, const JointCoordinates& jc, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                 double* z, double* zdot) {
  const int r = jc.root;
  if (jc.pinned) {
    z[0] = q[3 * r + 2];
    zdot[0] = v[3 * r + 2];
  } else {
    for (int i = 0; i < 3; ++i) z[i] = q[3 * r + i], zdot[i] = v[3 * r + i];
  }
  for (std::size_t i = 0; i < jc.coordinate_joint.size(); ++i) {
    const int k = jc.root_coordinates + static_cast<int>(i);
    z[k] = joint_angle(m, q, jc.coordinate_joint[i]);
    zdot[k] = joint_rate(m, v, jc.coordinate_joint[i]);
  }
}

void maximal_state(const Model& m, JointCoordinates& jc, const double* z, const double* zdot, Eigen::VectorXd& q,
                   Eigen::VectorXd& v) {
  set_angles(jc, z, q);
  const Rotations R(q);
  set_arms(m, jc, R);
  place_bodies(jc, z, q);
  propagate_velocity(jc, jc.arm[jc.root], zdot, v.data());
}

bool solve_joint_dynamics(Workspace& ws, const double* z, const double* zdot, double* zddot) {
  const Model& m = *ws.model;
  JointCoordinates& jc = ws.joint;
  const int nb = static_cast<int>(m.bodies.size()), n = 3 * nb, nz = jc.count, nr = jc.multiplier_rows.rows;
  Eigen::VectorXd &q = ws.q, &v = ws.v;
  set_angles(jc, z, q);
  const Rotations R(q);
  set_arms(m, jc, R);
  place_bodies(jc, z, q);
  const Vec2 foot_arm = jc.arm[jc.root];

  // dq/dz column by column: the velocities of unit rates.
  double unit[kMaxJointCoordinates] = {};
  for (int k = 0; k < nz; ++k) {
    unit[k] = 1.0;
    propagate_velocity(jc, foot_arm, unit, jc.jacobian.col(k).data());
    unit[k] = 0.0;
  }
  v.noalias() = jc.jacobian * Eigen::Map<const Eigen::VectorXd>(zdot, nz);

  // The accelerations at zddot = 0: every joint angle is affine in z, so the angular ones
  // vanish and the linear ones are centripetal, a_b = a_parent - w_parent^2 r_parent + w_b^2 r_b.
  {
    const int r = jc.root;
    const double w = v[3 * r + 2];
    const Vec2 ar = jc.pinned ? Vec2(w * w * foot_arm) : Vec2(Vec2::Zero());
    jc.bias[3 * r] = ar.x();
    jc.bias[3 * r + 1] = ar.y();
    jc.bias[3 * r + 2] = 0;
    for (std::size_t i = 1; i < jc.order.size(); ++i) {
      const int b = jc.order[i], p = jc.link[b].parent;
      const double wp = v[3 * p + 2], wb = v[3 * b + 2];
      const Vec2 ab = Vec2(jc.bias[3 * p], jc.bias[3 * p + 1]) - wp * wp * jc.parent_arm[b] + wb * wb * jc.arm[b];
      jc.bias[3 * b] = ab.x();
      jc.bias[3 * b + 1] = ab.y();
      jc.bias[3 * b + 2] = 0;
    }
  }

  const bool merged = ws.layout.rows > 0 && ws.merged.clusters.merges();
  ws.dissipation = applied_forces(m, R, q, v, ws.f, merged ? ws.merged.clusters.of_body.data() : nullptr);

  // M_z = sum_b J_b^T M_b J_b and the generalised force J^T (f - M bias), M diagonal.
  for (int b = 0; b < nb; ++b) {
    const double mass = m.bodies[b].mass;
    ws.a[3 * b] = ws.f[3 * b] - mass * jc.bias[3 * b];
    ws.a[3 * b + 1] = ws.f[3 * b + 1] - mass * jc.bias[3 * b + 1];
    ws.a[3 * b + 2] = ws.f[3 * b + 2];
  }
  double* M = jc.mass.data();
  for (int j = 0; j < nz; ++j) {
    const double* Jj = jc.jacobian.col(j).data();
    for (int i = 0; i <= j; ++i) {
      const double* Ji = jc.jacobian.col(i).data();
      double s = 0;
      for (int b = 0; b < nb; ++b) {
        const int c = 3 * b;
        s += m.bodies[b].mass * (Ji[c] * Jj[c] + Ji[c + 1] * Jj[c + 1]) + m.bodies[b].inertia * Ji[c + 2] * Jj[c + 2];
      }
      M[i + j * nz] = s;
    }
    double h = 0;
    for (int c = 0; c < n; ++c) h += Jj[c] * ws.a[c];
    jc.force[j] = h;
  }
  if (!factorize_ldlt(M, jc.inv_pivot.data(), nz)) return false;
  for (int k = 0; k < nz; ++k) zddot[k] = jc.force[k];
  solve_ldlt(M, jc.inv_pivot.data(), nz, zddot);

  if (nr > 0) {
    for (int b = 0; b < nb; ++b) jc.rate[b] = v[3 * b + 2];
    evaluate_merged_constraints(m, ws.mode, ws.layout, R, q, {&jc.multiplier_rows, jc.zero_offset.data(), jc.rate.data()},
                                jc.rows);
    // J_z = J dq/dz, gamma_z = gamma + J bias.
    for (int r = 0; r < nr; ++r) {
      double g = jc.rows.gamma[r];
      for (int c = 0; c < n; ++c) g += jc.rows.J(r, c) * jc.bias[c];
      jc.row_gamma[r] = g;
      for (int k = 0; k < nz; ++k) {
        double s = 0;
        for (int c = 0; c < n; ++c) s += jc.rows.J(r, c) * jc.jacobian(c, k);
        jc.row_jacobian(r, k) = s;
      }
    }
    for (int r = 0; r < nr; ++r) {
      double* y = jc.response.col(r).data();
      for (int k = 0; k < nz; ++k) y[k] = jc.row_jacobian(r, k);
      solve_ldlt(M, jc.inv_pivot.data(), nz, y);
    }
    for (int j = 0; j < nr; ++j)
      for (int i = 0; i < nr; ++i) {
        double s = 0;
        for (int k = 0; k < nz; ++k) s += jc.row_jacobian(i, k) * jc.response(k, j);
        jc.schur(i, j) = s;
      }
    jc.row_lambda.noalias() = -jc.row_gamma;
    jc.row_lambda.noalias() -= jc.row_jacobian * Eigen::Map<const Eigen::VectorXd>(zddot, nz);
    if (!factorize_ldlt(jc.schur.data(), jc.schur_pivot.data(), nr)) return false;
    solve_ldlt(jc.schur.data(), jc.schur_pivot.data(), nr, jc.row_lambda.data());
    Eigen::Map<Eigen::VectorXd>(zddot, nz).noalias() += jc.response * jc.row_lambda;
  }

  ws.a = jc.bias;
  ws.a.noalias() += jc.jacobian * Eigen::Map<const Eigen::VectorXd>(zddot, nz);

  ws.lambda.setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int r = 0; r < nr; ++r) ws.lambda[jc.multiplier_row[r]] = jc.row_lambda[r];
  if (jc.pinned) {
    // The ground's force on the foot: the whole system's m a less the applied forces and the
    // contacts' normal forces (the joints' forces are internal, the stops' pure moments).
    Vec2 reaction = Vec2::Zero();
    for (int b = 0; b < nb; ++b)
      reaction += Vec2(ws.a[3 * b], ws.a[3 * b + 1]) * m.bodies[b].mass - Vec2(ws.f[3 * b], ws.f[3 * b + 1]);
    for (std::size_t k = 0; k < m.contacts.size(); ++k)
      if (ws.layout.contact_row[k] >= 0) reaction.y() -= ws.lambda[ws.layout.contact_row[k]];
    ws.lambda[ws.layout.foot_row] = reaction.x();
    ws.lambda[ws.layout.foot_row + 1] = reaction.y();
  }
  return true;
}

}  // namespace jumpsim
