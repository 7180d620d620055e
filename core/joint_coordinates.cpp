#include "joint_coordinates.hpp"

#include "dynamics.hpp"
#include "forces.hpp"
#include "ldlt.hpp"
#include "workspace.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace jumpsim {

void select_tree_kernels(JointCoordinates& jc);  // jc.kernels for jc.count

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

  // Per joint, on the stack: the joints form a tree (check_tree), so there are fewer than kMaxBodies.
  std::array<int, kMaxBodies> coupling_of;
  coupling_of.fill(-1);
  for (std::size_t c = 0; c < m.couplings.size(); ++c) {
    if (coupling_of[m.couplings[c].joint] >= 0) return fail(jc, "two couplings on one joint");
    coupling_of[m.couplings[c].joint] = static_cast<int>(c);
  }
  auto welded = [&](int j) { return welds.of_body[m.joints[j].parent] == welds.of_body[m.joints[j].child]; };
  std::array<AngleRelation, kMaxBodies> relation{};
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
  std::array<std::uint8_t, kMaxBodies> reached{}, used{};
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
  jc.contact_rows.clear();
  for (std::size_t k = 0; k < m.contacts.size(); ++k)
    if (layout.contact_row[k] >= 0) {
      jc.multiplier_row.push_back(layout.contact_row[k]);
      jc.contact_rows.push_back(layout.contact_row[k]);
    }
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
  jc.accelerations.setZero(nz);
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

  // Every body's angular rate is constant in zdot: w_b = w_parent + sign ratio zdot_coordinate.
  const int root_angle = jc.pinned ? 0 : 2;
  jc.jacobian(3 * jc.root + 2, root_angle) = 1.0;
  if (!jc.pinned) jc.jacobian(3 * jc.root, 0) = jc.jacobian(3 * jc.root + 1, 1) = 1.0;
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i];
    const JointCoordinates::Link& l = jc.link[b];
    for (int k = 0; k < nz; ++k) jc.jacobian(3 * b + 2, k) = jc.jacobian(3 * l.parent + 2, k);
    if (l.coordinate >= 0) jc.jacobian(3 * b + 2, l.coordinate) += l.sign * l.ratio;
  }
  jc.mass_diagonal.resize(n);
  jc.angular_mass.setZero(nz, nz);
  for (int b = 0; b < nb; ++b) {
    const double inertia = m.bodies[b].inertia;
    jc.mass_diagonal[3 * b] = jc.mass_diagonal[3 * b + 1] = m.bodies[b].mass;
    jc.mass_diagonal[3 * b + 2] = inertia;
    for (int j = 0; j < nz; ++j)
      for (int i = 0; i < nz; ++i) jc.angular_mass(i, j) += inertia * jc.jacobian(3 * b + 2, i) * jc.jacobian(3 * b + 2, j);
  }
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

// The arms of the tree's joints (and the pinned foot's) in world axes at the angles R, and
// the CoMs: the root's from the foot anchor (pinned) or z, then the others along the tree.
void place_links(const Model& m, JointCoordinates& jc, const Rotations& R, const double* z, Eigen::VectorXd& q) {
  const int r = jc.root;
  if (jc.pinned) jc.arm[r] = R.arm(r, m.foot.point.local);  // the foot from the root's CoM
  const Vec2 com = jc.pinned ? Vec2(jc.anchor - jc.arm[r]) : Vec2(z[0], z[1]);
  q[3 * r] = com.x();
  q[3 * r + 1] = com.y();
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i];
    const JointCoordinates::Link& l = jc.link[b];
    jc.parent_arm[b] = R.arm(l.parent, l.parent_point);
    jc.arm[b] = R.arm(b, l.point);
    const Vec2 c = body_com(q, l.parent) + jc.parent_arm[b] - jc.arm[b];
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
  if (out.supported) select_tree_kernels(out);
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
  jc.rotations.set(q);
  place_links(m, jc, jc.rotations, z, q);
  propagate_velocity(jc, jc.arm[jc.root], zdot, v.data());
}

// The per-size functions behind solve_joint_accelerations, finish_joint_dynamics and
// maximal_error_sum, chosen once per mode (select_tree_kernels).
struct JointCoordinates::Kernels {
  bool (*solve)(Workspace&, const double* z, const double* zdot, double* zddot);
  void (*finish)(Workspace&);
  double (*error_sum)(const Workspace&, const double* dz, const double* dzdot, const double* atol_q,
                      const double* atol_v, double rtol);
};

namespace {

// The right-hand side's stages, with the number of coordinates NZ a template argument up to
// kFixedCoordinates (0: any), so that their loops over the coordinates unroll and their
// sums stay in registers: at two to four coordinates the loop control would cost more than
// the arithmetic.
constexpr int kFixedCoordinates = 8;

// The linear rows of dq/dz in one pass down the tree (the angular rows are the mode's
// constants): per unit rate, v_b = v_parent + w_parent perp(r_parent) - w_b perp(r_b).
template <int NZ>
void fill_linear_jacobian(JointCoordinates& jc) {
  const int n = static_cast<int>(jc.jacobian.rows()), nz = NZ > 0 ? NZ : jc.count;
  double* J = jc.jacobian.data();
  if (jc.pinned) {  // v_root = -w perp(foot arm): the root turns about the foot
    const Vec2& foot_arm = jc.arm[jc.root];
    J[3 * jc.root] = foot_arm.y();
    J[3 * jc.root + 1] = -foot_arm.x();
  }
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i], p = jc.link[b].parent;
    const Vec2 pa = jc.parent_arm[b], a = jc.arm[b];
    for (int k = 0; k < nz; ++k) {
      double* column = J + k * n;
      const double wp = column[3 * p + 2], wb = column[3 * b + 2];
      column[3 * b] = column[3 * p] - wp * pa.y() + wb * a.y();
      column[3 * b + 1] = column[3 * p + 1] + wp * pa.x() - wb * a.x();
    }
  }
}

// out = base + (dq/dz) x, row by row (base: nullptr for zero).
template <int NZ>
void jacobian_times(const JointCoordinates& jc, const double* x, const double* base, double* out) {
  const int n = static_cast<int>(jc.jacobian.rows()), nz = NZ > 0 ? NZ : jc.count;
  const double* J = jc.jacobian.data();
  double xk[NZ > 0 ? NZ : kMaxJointCoordinates];
  for (int k = 0; k < nz; ++k) xk[k] = x[k];
  for (int c = 0; c < n; ++c) {
    double s = base ? base[c] : 0.0;
    for (int k = 0; k < nz; ++k) s += J[c + k * n] * xk[k];
    out[c] = s;
  }
}

// The accelerations at zddot = 0: every joint angle is affine in z, so the angular ones
// vanish and the linear ones are centripetal, a_b = a_parent - w_parent^2 r_parent + w_b^2 r_b.
void centripetal_bias(JointCoordinates& jc, const Eigen::VectorXd& v) {
  double* bias = jc.bias.data();
  const int r = jc.root;
  const double w = v[3 * r + 2];
  const Vec2 ar = jc.pinned ? Vec2(w * w * jc.arm[r]) : Vec2(Vec2::Zero());
  bias[3 * r] = ar.x();
  bias[3 * r + 1] = ar.y();
  bias[3 * r + 2] = 0;
  for (std::size_t i = 1; i < jc.order.size(); ++i) {
    const int b = jc.order[i], p = jc.link[b].parent;
    const double wp = v[3 * p + 2], wb = v[3 * b + 2];
    const Vec2 ab = Vec2(bias[3 * p], bias[3 * p + 1]) - wp * wp * jc.parent_arm[b] + wb * wb * jc.arm[b];
    bias[3 * b] = ab.x();
    bias[3 * b + 1] = ab.y();
    bias[3 * b + 2] = 0;
  }
}

// M_z = sum_b J_b^T M_b J_b (its upper triangle; the angular part is the mode's constant)
// and the generalised force J^T (f - M bias) into jc.force, with M diagonal.
template <int NZ>
void assemble_tree_system(JointCoordinates& jc, const Eigen::VectorXd& f) {
  const int n = static_cast<int>(jc.jacobian.rows()), nz = NZ > 0 ? NZ : jc.count;
  constexpr int kSize = NZ > 0 ? NZ : kMaxJointCoordinates;
  const double* J = jc.jacobian.data();
  const double* md = jc.mass_diagonal.data();
  double M[kSize * kSize], h[kSize];
  for (int j = 0; j < nz; ++j) {
    h[j] = 0;
    for (int i = 0; i <= j; ++i) M[i + j * nz] = jc.angular_mass(i, j);
  }
  for (int c = 0; c < n; c += 3) {  // each body: its linear rows' mass, its angular row's force
    const double mass = md[c];
    const double gx = f[c] - mass * jc.bias[c], gy = f[c + 1] - mass * jc.bias[c + 1], torque = f[c + 2];
    double x[kSize], y[kSize];
    for (int k = 0; k < nz; ++k) {
      x[k] = J[c + k * n];
      y[k] = J[c + 1 + k * n];
      h[k] += x[k] * gx + y[k] * gy + J[c + 2 + k * n] * torque;
    }
    for (int j = 0; j < nz; ++j)
      for (int i = 0; i <= j; ++i) M[i + j * nz] += mass * (x[i] * x[j] + y[i] * y[j]);
  }
  double* out = jc.mass.data();
  for (int j = 0; j < nz; ++j) {
    jc.force[j] = h[j];
    for (int i = 0; i <= j; ++i) out[i + j * nz] = M[i + j * nz];
  }
}

// Adds the multipliers of the rows the tree leaves to zddot: with J_z = J dq/dz and
// gamma_z = gamma + J bias, lambda = (J_z M_z^-1 J_z^T)^-1 (-gamma_z - J_z zddot_free).
template <int NZ>
bool add_multiplier_rows(const Model& m, Workspace& ws, const Rotations& R, double* zddot) {
  JointCoordinates& jc = ws.joint;
  const int n = static_cast<int>(jc.jacobian.rows()), nz = NZ > 0 ? NZ : jc.count, nr = jc.multiplier_rows.rows;
  const double* M = jc.mass.data();
  const double* J = jc.jacobian.data();
  for (int b = 0; b < static_cast<int>(m.bodies.size()); ++b) jc.rate[b] = ws.v[3 * b + 2];
  evaluate_merged_constraints(m, ws.mode, ws.layout, R, ws.q, {&jc.multiplier_rows, jc.zero_offset.data(), jc.rate.data()},
                              jc.rows);
  for (int r = 0; r < nr; ++r) {
    double g = jc.rows.gamma[r];
    double s[NZ > 0 ? NZ : kMaxJointCoordinates] = {};
    for (int c = 0; c < n; ++c) {
      const double row = jc.rows.J(r, c);
      if (row == 0) continue;  // a row touches one or two bodies
      g += row * jc.bias[c];
      for (int k = 0; k < nz; ++k) s[k] += row * J[c + k * n];
    }
    jc.row_gamma[r] = g;
    for (int k = 0; k < nz; ++k) jc.row_jacobian(r, k) = s[k];
  }
  for (int r = 0; r < nr; ++r) {
    double* y = jc.response.col(r).data();
    for (int k = 0; k < nz; ++k) y[k] = jc.row_jacobian(r, k);
    ldlt_solve<NZ>(M, jc.inv_pivot.data(), nz, y);
  }
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i < nr; ++i) {
      double s = 0;
      for (int k = 0; k < nz; ++k) s += jc.row_jacobian(i, k) * jc.response(k, j);
      jc.schur(i, j) = s;
    }
  for (int r = 0; r < nr; ++r) {
    double s = -jc.row_gamma[r];
    for (int k = 0; k < nz; ++k) s -= jc.row_jacobian(r, k) * zddot[k];
    jc.row_lambda[r] = s;
  }
  if (!factorize_ldlt(jc.schur.data(), jc.schur_pivot.data(), nr)) return false;
  solve_ldlt(jc.schur.data(), jc.schur_pivot.data(), nr, jc.row_lambda.data());
  for (int r = 0; r < nr; ++r) {
    const double* y = jc.response.col(r).data();
    for (int k = 0; k < nz; ++k) zddot[k] += y[k] * jc.row_lambda[r];
  }
  return true;
}

// lambda in the maximal layout: the multiplier rows', NaN for the rows the tree satisfies,
// and the pinned foot's reaction: the ground's force on the foot is the whole system's m a
// less the applied forces and the contacts' normal forces (the joints' forces are internal,
// the stops' pure moments).
void set_multipliers(const Model& m, Workspace& ws) {
  const JointCoordinates& jc = ws.joint;
  ws.lambda.setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int r = 0; r < jc.multiplier_rows.rows; ++r) ws.lambda[jc.multiplier_row[r]] = jc.row_lambda[r];
  if (!jc.pinned) return;
  Vec2 reaction = Vec2::Zero();
  for (std::size_t b = 0; b < m.bodies.size(); ++b)
    reaction += Vec2(ws.a[3 * b], ws.a[3 * b + 1]) * m.bodies[b].mass - Vec2(ws.f[3 * b], ws.f[3 * b + 1]);
  for (int row : jc.contact_rows) reaction.y() -= ws.lambda[row];
  ws.lambda[ws.layout.foot_row] = reaction.x();
  ws.lambda[ws.layout.foot_row + 1] = reaction.y();
}

template <int NZ>
bool solve_tree(Workspace& ws, const double* z, const double* zdot, double* zddot) {
  const Model& m = *ws.model;
  JointCoordinates& jc = ws.joint;
  const int nz = NZ > 0 ? NZ : jc.count;
  set_angles(jc, z, ws.q);
  Rotations& R = jc.rotations;
  R.set(ws.q);
  place_links(m, jc, R, z, ws.q);
  fill_linear_jacobian<NZ>(jc);
  jacobian_times<NZ>(jc, zdot, nullptr, ws.v.data());
  centripetal_bias(jc, ws.v);
  const bool merged = ws.layout.rows > 0 && ws.merged.clusters.merges();
  ws.dissipation = applied_forces(m, R, ws.q, ws.v, ws.f, merged ? ws.merged.clusters.of_body.data() : nullptr);
  assemble_tree_system<NZ>(jc, ws.f);
  if (!ldlt_factorize<NZ>(jc.mass.data(), jc.inv_pivot.data(), nz)) return false;
  std::copy(jc.force.data(), jc.force.data() + nz, zddot);
  ldlt_solve<NZ>(jc.mass.data(), jc.inv_pivot.data(), nz, zddot);
  if (jc.multiplier_rows.rows > 0 && !add_multiplier_rows<NZ>(m, ws, R, zddot)) return false;
  std::copy(zddot, zddot + nz, jc.accelerations.data());
  return true;
}

template <int NZ>
void finish_tree(Workspace& ws) {
  jacobian_times<NZ>(ws.joint, ws.joint.accelerations.data(), ws.joint.bias.data(), ws.a.data());
  set_multipliers(*ws.model, ws);
}

template <int NZ>
double error_sum(const Workspace& ws, const double* dz, const double* dzdot, const double* atol_q, const double* atol_v,
                 double rtol) {
  const JointCoordinates& jc = ws.joint;
  const int n = static_cast<int>(jc.jacobian.rows()), nz = NZ > 0 ? NZ : jc.count;
  const double* J = jc.jacobian.data();
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    double dq = 0, dv = 0;
    for (int k = 0; k < nz; ++k) {
      dq += J[i + k * n] * dz[k];
      dv += J[i + k * n] * dzdot[k];
    }
    const double sq = atol_q[i] + rtol * std::abs(ws.q[i]), sv = atol_v[i] + rtol * std::abs(ws.v[i]);
    const double inverse = 1.0 / (sq * sv);  // one division for both
    sum += ((dq * sv) * (dq * sv) + (dv * sq) * (dv * sq)) * (inverse * inverse);
  }
  return sum;
}

template <int NZ>
constexpr JointCoordinates::Kernels kTreeKernels{solve_tree<NZ>, finish_tree<NZ>, error_sum<NZ>};

template <int... Sizes>
const JointCoordinates::Kernels* tree_kernels(std::integer_sequence<int, Sizes...>, int nz) {
  const JointCoordinates::Kernels* out = &kTreeKernels<0>;
  ((nz == Sizes + 1 && (out = &kTreeKernels<Sizes + 1>, true)) || ...);
  return out;
}

}  // namespace

bool solve_joint_accelerations(Workspace& ws, const double* z, const double* zdot, double* zddot) {
  return ws.joint.kernels->solve(ws, z, zdot, zddot);
}

void finish_joint_dynamics(Workspace& ws) { ws.joint.kernels->finish(ws); }

double maximal_error_sum(const Workspace& ws, const double* dz, const double* dzdot, const double* atol_q,
                         const double* atol_v, double rtol) {
  return ws.joint.kernels->error_sum(ws, dz, dzdot, atol_q, atol_v, rtol);
}

bool solve_joint_dynamics(Workspace& ws, const double* z, const double* zdot, double* zddot) {
  if (!solve_joint_accelerations(ws, z, zdot, zddot)) return false;
  finish_joint_dynamics(ws);
  return true;
}

void select_tree_kernels(JointCoordinates& jc) {
  jc.kernels = tree_kernels(std::make_integer_sequence<int, kFixedCoordinates>(), jc.count);
}

}  // namespace jumpsim
