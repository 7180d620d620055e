#include "constraints.hpp"

#include "kinematics.hpp"

#include <algorithm>

namespace jumpsim {

Mode initial_mode(const Model& model) {
  Mode mode;
  mode.foot_pinned = true;
  mode.epj = model.has_epj() ? EpjState::shut : EpjState::relocked;
  mode.contact_active.assign(model.contacts.size(), 0);
  for (int c : model.initial_contacts) mode.contact_active[c] = 1;
  mode.stops.assign(model.stops.size(), StopState::free);
  mode.foot_anchor = Vec2(model.ground_x_foot, 0.0);
  return mode;
}

RowLayout layout_rows(const Model& model, const Mode& mode) {
  RowLayout l;
  l.rows = 2 * static_cast<int>(model.joints.size()) + static_cast<int>(model.couplings.size());
  if (model.has_epj() && mode.epj != EpjState::open) l.epj_row = l.rows++;
  l.stop_row.assign(model.stops.size(), -1);
  for (std::size_t s = 0; s < model.stops.size(); ++s)
    if (mode.stops[s] != StopState::free) l.stop_row[s] = l.rows++;
  l.internal_rows = l.rows;
  if (mode.foot_pinned) {
    l.foot_row = l.rows;
    l.rows += 2;
  }
  l.contact_row.assign(model.contacts.size(), -1);
  for (std::size_t c = 0; c < model.contacts.size(); ++c)
    if (mode.contact_active[c]) l.contact_row[c] = l.rows++;
  return l;
}

void rows_by_body(const Model& model, const RowLayout& layout, std::vector<std::vector<int>>& out) {
  out.assign(model.bodies.size(), {});
  auto touch = [&](int body, int row) {
    if (out[body].empty() || out[body].back() != row) out[body].push_back(row);
  };
  auto joint_rows = [&](const Joint& j, int row) {
    touch(j.parent, row);
    touch(j.child, row);
  };
  int row = 0;
  for (const Joint& j : model.joints) {
    joint_rows(j, row);
    joint_rows(j, row + 1);
    row += 2;
  }
  for (const Coupling& cp : model.couplings) {
    for (int b : {model.joints[cp.joint].parent, model.joints[cp.joint].child, model.joints[cp.driver].parent,
                  model.joints[cp.driver].child})
      touch(b, row);
    ++row;
  }
  if (layout.epj_row >= 0) joint_rows(model.joints[model.epj_joint], layout.epj_row);
  for (std::size_t s = 0; s < model.stops.size(); ++s)
    if (layout.stop_row[s] >= 0) joint_rows(model.joints[model.stops[s].joint], layout.stop_row[s]);
  if (layout.foot_row >= 0) {
    touch(model.foot.point.body, layout.foot_row);
    touch(model.foot.point.body, layout.foot_row + 1);
  }
  for (std::size_t k = 0; k < model.contacts.size(); ++k)
    if (layout.contact_row[k] >= 0) touch(model.contacts[k].body, layout.contact_row[k]);
  for (auto& rows : out) {  // rows are added in layout order except the coupling's repeated bodies
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  }
}

namespace {

// Row pair for "point of body b minus something": d(P)/dq and the centripetal term. Returns
// the point's arm from the body's CoM in world axes.
Vec2 point_rows(const Rotations& R, const Eigen::VectorXd& v, int b, const Vec2& local, double sign, int row,
                ConstraintEval& out) {
  const Vec2 r = R.arm(b, local);
  const double w = v[3 * b + 2];
  const Eigen::Index m = out.J.rows();
  double* J = out.J.data() + row;  // column-major: (row, col) at row + col m
  J[3 * b * m] += sign;
  J[1 + (3 * b + 1) * m] += sign;
  J[(3 * b + 2) * m] += sign * -r.y();
  J[1 + (3 * b + 2) * m] += sign * r.x();
  const double centripetal = sign * -w * w;
  out.gamma[row] += centripetal * r.x();
  out.gamma[row + 1] += centripetal * r.y();
  return r;
}

void angle_row(int parent, int child, double scale, int row, ConstraintEval& out) {
  out.J(row, 3 * child + 2) += scale;
  out.J(row, 3 * parent + 2) -= scale;
}

}  // namespace

void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& v, ConstraintEval& out) {
  evaluate_constraints(model, mode, layout, Rotations(q), q, v, out);
}

void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Rotations& R,
                          const Eigen::VectorXd& q, const Eigen::VectorXd& v, ConstraintEval& out) {
  out.J.setZero();
  out.c.setZero();
  out.gamma.setZero();
  int row = 0;
  for (const Joint& j : model.joints) {
    const Vec2 parent_arm = point_rows(R, v, j.parent, j.parent_point, +1.0, row, out);
    const Vec2 child_arm = point_rows(R, v, j.child, j.child_point, -1.0, row, out);
    out.c.segment<2>(row) = body_com(q, j.parent) + parent_arm - body_com(q, j.child) - child_arm;
    row += 2;
  }
  for (const Coupling& cp : model.couplings) {
    const Joint& j = model.joints[cp.joint];
    const Joint& d = model.joints[cp.driver];
    angle_row(j.parent, j.child, 1.0, row, out);
    angle_row(d.parent, d.child, -cp.ratio, row, out);
    out.c[row] = joint_angle(model, q, cp.joint) - cp.ratio * joint_angle(model, q, cp.driver) - cp.offset;
    ++row;
  }
  if (layout.epj_row >= 0) {  // phi - phi0 >= 0 (held at 0 while shut or relocked)
    const Joint& j = model.joints[model.epj_joint];
    angle_row(j.parent, j.child, model.epj.sense, layout.epj_row, out);
    out.c[layout.epj_row] = epj_opening(model, q);
  }
  for (std::size_t s = 0; s < model.stops.size(); ++s) {
    const int r = layout.stop_row[s];
    if (r < 0) continue;
    const JointStop& st = model.stops[s];
    const Joint& j = model.joints[st.joint];
    angle_row(j.parent, j.child, -st.side, r, out);  // c = side (limit - q) >= 0
    out.c[r] = st.side * (st.limit - joint_angle(model, q, st.joint));
  }
  if (layout.foot_row >= 0) {
    const BodyPoint& f = model.foot.point;
    const Vec2 foot_arm = point_rows(R, v, f.body, f.local, +1.0, layout.foot_row, out);
    out.c.segment<2>(layout.foot_row) = body_com(q, f.body) + foot_arm - mode.foot_anchor;
  }
  for (std::size_t k = 0; k < model.contacts.size(); ++k) {
    const int r = layout.contact_row[k];
    if (r < 0) continue;
    const BodyPoint& p = model.contacts[k];
    const Vec2 a = R.arm(p.body, p.local);
    const double w = v[3 * p.body + 2];
    out.J(r, 3 * p.body + 1) += 1.0;
    out.J(r, 3 * p.body + 2) += a.x();
    out.gamma[r] += -w * w * a.y();
    out.c[r] = q[3 * p.body + 1] + a.y();
  }
}

}  // namespace jumpsim
