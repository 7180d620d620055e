#include "constraints.hpp"

#include "kinematics.hpp"

#include <algorithm>
#include <array>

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
  layout_rows(model, mode, l);
  return l;
}

void layout_rows(const Model& model, const Mode& mode, RowLayout& l) {
  l.epj_row = l.foot_row = -1;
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
}

void rows_by_body(const Model& model, const RowLayout& layout, std::vector<std::vector<int>>& out) {
  out.resize(model.bodies.size());  // keeps the rows' storage: a mode changes at every event
  for (auto& rows : out) rows.clear();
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

void cluster_bodies(const Model& model, const Mode& mode, const RowLayout& layout,
                    const std::vector<std::vector<int>>& rows_of_body, Clusters& c) {
  // Reuses c's storage: a mode changes at every event.
  const int nb = static_cast<int>(model.bodies.size());
  std::array<int, kMaxBodies> root, fill;
  for (int b = 0; b < nb; ++b) root[b] = b;
  auto find = [&](int b) {
    while (root[b] != b) b = root[b] = root[root[b]];
    return b;
  };
  auto weld = [&](const Joint& j) { root[find(j.child)] = find(j.parent); };
  const bool epj_welded = layout.epj_row >= 0 && (mode.epj == EpjState::shut || mode.epj == EpjState::relocked);
  if (epj_welded) weld(model.joints[model.epj_joint]);
  for (std::size_t s = 0; s < model.stops.size(); ++s)
    if (mode.stops[s] == StopState::locked) weld(model.joints[model.stops[s].joint]);

  c.count = 0;
  c.of_body.assign(nb, -1);
  for (int b = 0; b < nb; ++b)  // numbered by their first body
    if (find(b) == b) c.of_body[b] = c.count++;
  for (int b = 0; b < nb; ++b) c.of_body[b] = c.of_body[find(b)];
  c.first.assign(c.count + 1, 0);
  for (int b = 0; b < nb; ++b) ++c.first[c.of_body[b] + 1];
  for (int k = 0; k < c.count; ++k) fill[k] = c.first[k + 1] += c.first[k];
  c.members.resize(nb);
  for (int b = nb - 1; b >= 0; --b) c.members[--fill[c.of_body[b]]] = b;

  constexpr int kDropped = -2;
  c.row.assign(layout.rows, -1);
  for (std::size_t j = 0; j < model.joints.size(); ++j)
    if (c.of_body[model.joints[j].parent] == c.of_body[model.joints[j].child]) c.row[2 * j] = c.row[2 * j + 1] = kDropped;
  if (epj_welded) c.row[layout.epj_row] = kDropped;
  for (std::size_t s = 0; s < model.stops.size(); ++s)
    if (mode.stops[s] == StopState::locked) c.row[layout.stop_row[s]] = kDropped;
  c.rows = 0;
  for (int& r : c.row) r = r == kDropped ? -1 : c.rows++;

  c.rows_of_cluster.resize(c.count);
  for (auto& rows : c.rows_of_cluster) rows.clear();
  for (int b = 0; b < nb; ++b)
    for (int r : rows_of_body[b])
      if (c.row[r] >= 0) c.rows_of_cluster[c.of_body[b]].push_back(c.row[r]);
  for (auto& rows : c.rows_of_cluster) {
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  }
}

namespace {

// The coordinates the rows are written in: each body's own (x, y, theta of its CoM).
struct BodyCoordinates {
  static constexpr bool kResiduals = true;
  const Eigen::VectorXd& v;
  int column(int b) const { return 3 * b; }
  Vec2 arm(const Rotations& R, int b, const Vec2& local) const { return R.arm(b, local); }
  double rate(int b) const { return v[3 * b + 2]; }
  int row(int r) const { return r; }
};

// Or its cluster's (Clusters): arms from the cluster's CoM, the rows inside a cluster left out.
struct ClusterCoordinates {
  static constexpr bool kResiduals = false;
  const ClusterFrame& f;
  int column(int b) const { return 3 * f.clusters->of_body[b]; }
  Vec2 arm(const Rotations& R, int b, const Vec2& local) const { return R.arm(b, local) + f.offset[b]; }
  double rate(int b) const { return f.rate[f.clusters->of_body[b]]; }
  int row(int r) const { return f.clusters->row[r]; }
};

// Row pair for "point of body b minus something": d(P)/dq and the centripetal term. Returns
// the point's arm from the body's CoM in world axes.
template <class Coordinates>
Vec2 point_rows(const Coordinates& X, const Rotations& R, int b, const Vec2& local, double sign, int row,
                ConstraintEval& out) {
  const Vec2 r = X.arm(R, b, local);
  const double w = X.rate(b);
  const Eigen::Index m = out.J.rows();
  const int col = X.column(b);
  double* J = out.J.data() + row;  // column-major: (row, col) at row + col m
  J[col * m] += sign;
  J[1 + (col + 1) * m] += sign;
  J[(col + 2) * m] += sign * -r.y();
  J[1 + (col + 2) * m] += sign * r.x();
  const double centripetal = sign * -w * w;
  out.gamma[row] += centripetal * r.x();
  out.gamma[row + 1] += centripetal * r.y();
  return r;
}

template <class Coordinates>
void angle_row(const Coordinates& X, int parent, int child, double scale, int row, ConstraintEval& out) {
  out.J(row, X.column(child) + 2) += scale;
  out.J(row, X.column(parent) + 2) -= scale;
}

template <class Coordinates>
void fill_rows(const Model& model, const Mode& mode, const RowLayout& layout, const Coordinates& X, const Rotations& R,
               const Eigen::VectorXd& q, ConstraintEval& out) {
  constexpr bool residuals = Coordinates::kResiduals;
  out.J.setZero();
  if constexpr (residuals) out.c.setZero();
  out.gamma.setZero();
  int layout_row = 0;
  for (const Joint& j : model.joints) {
    const int row = X.row(layout_row);
    layout_row += 2;
    if (row < 0) continue;
    const Vec2 parent_arm = point_rows(X, R, j.parent, j.parent_point, +1.0, row, out);
    const Vec2 child_arm = point_rows(X, R, j.child, j.child_point, -1.0, row, out);
    if constexpr (residuals) out.c.segment<2>(row) = body_com(q, j.parent) + parent_arm - body_com(q, j.child) - child_arm;
  }
  for (const Coupling& cp : model.couplings) {
    const int row = X.row(layout_row++);
    if (row < 0) continue;
    const Joint& j = model.joints[cp.joint];
    const Joint& d = model.joints[cp.driver];
    angle_row(X, j.parent, j.child, 1.0, row, out);
    angle_row(X, d.parent, d.child, -cp.ratio, row, out);
    if constexpr (residuals) out.c[row] = joint_angle(model, q, cp.joint) - cp.ratio * joint_angle(model, q, cp.driver) - cp.offset;
  }
  if (layout.epj_row >= 0 && X.row(layout.epj_row) >= 0) {  // phi - phi0 >= 0 (held at 0 while shut or relocked)
    const int row = X.row(layout.epj_row);
    const Joint& j = model.joints[model.epj_joint];
    angle_row(X, j.parent, j.child, model.epj.sense, row, out);
    if constexpr (residuals) out.c[row] = epj_opening(model, q);
  }
  for (std::size_t s = 0; s < model.stops.size(); ++s) {
    if (layout.stop_row[s] < 0 || X.row(layout.stop_row[s]) < 0) continue;
    const int row = X.row(layout.stop_row[s]);
    const JointStop& st = model.stops[s];
    const Joint& j = model.joints[st.joint];
    angle_row(X, j.parent, j.child, -st.side, row, out);  // c = side (limit - q) >= 0
    if constexpr (residuals) out.c[row] = st.side * (st.limit - joint_angle(model, q, st.joint));
  }
  if (layout.foot_row >= 0 && X.row(layout.foot_row) >= 0) {
    const int row = X.row(layout.foot_row);
    const BodyPoint& f = model.foot.point;
    const Vec2 foot_arm = point_rows(X, R, f.body, f.local, +1.0, row, out);
    if constexpr (residuals) out.c.segment<2>(row) = body_com(q, f.body) + foot_arm - mode.foot_anchor;
  }
  for (std::size_t k = 0; k < model.contacts.size(); ++k) {
    if (layout.contact_row[k] < 0) continue;
    const int row = X.row(layout.contact_row[k]);
    const BodyPoint& p = model.contacts[k];
    const Vec2 a = X.arm(R, p.body, p.local);
    const double w = X.rate(p.body);
    out.J(row, X.column(p.body) + 1) += 1.0;
    out.J(row, X.column(p.body) + 2) += a.x();
    out.gamma[row] += -w * w * a.y();
    if constexpr (residuals) out.c[row] = q[3 * p.body + 1] + a.y();
  }
}

}  // namespace

void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& v, ConstraintEval& out) {
  evaluate_constraints(model, mode, layout, Rotations(q), q, v, out);
}

void evaluate_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Rotations& R,
                          const Eigen::VectorXd& q, const Eigen::VectorXd& v, ConstraintEval& out) {
  fill_rows(model, mode, layout, BodyCoordinates{v}, R, q, out);
}

void evaluate_merged_constraints(const Model& model, const Mode& mode, const RowLayout& layout, const Rotations& R,
                                 const Eigen::VectorXd& q, const ClusterFrame& frame, ConstraintEval& out) {
  fill_rows(model, mode, layout, ClusterCoordinates{frame}, R, q, out);
}

}  // namespace jumpsim
