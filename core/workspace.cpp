#include "workspace.hpp"

#include "integrator.hpp"

#include <limits>

namespace jumpsim {

Workspace::Workspace(const Model& m) : model(nullptr), n(0) { bind(m); }

void Workspace::bind(const Model& m) {
  if (integrator && !integrator_fits(*integrator, m)) integrator.reset();
  model = &m;
  n = m.dof_coordinates();
  inv_mass.resize(n);
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    inv_mass[3 * b] = inv_mass[3 * b + 1] = 1.0 / m.bodies[b].mass;
    inv_mass[3 * b + 2] = 1.0 / m.bodies[b].inertia;
  }
  q.resize(n);
  v.resize(n);
  f.resize(n);
  a.resize(n);
  dq.resize(n);
  set_mode(initial_mode(m));
}

void Workspace::set_mode(const Mode& new_mode) {
  mode = new_mode;
  layout_rows(*model, mode, layout);
  const int m = layout.rows;
  constraints.J.resize(m, n);
  constraints.c.resize(m);
  constraints.gamma.resize(m);
  lambda.resize(m);
  step_lambda.resize(m);
  step_lambda_time = std::numeric_limits<double>::quiet_NaN();
  step_lambda_pending = false;
  row_scratch.resize(m);
  A.resize(m, m);
  inv_pivot.resize(m);
  rows_by_body(*model, layout, rows_of_body);

  cluster_bodies(*model, mode, layout, rows_of_body, merged.clusters);
  const int k = merged.clusters.count, mr = merged.clusters.rows;
  merged.constraints.J.resize(mr, 3 * k);
  merged.constraints.c.resize(mr);
  merged.constraints.gamma.resize(mr);
  merged.inv_mass.resize(3 * k);
  merged.f.resize(3 * k);
  merged.a.resize(3 * k);
  merged.lambda.resize(mr);
  merged.A.resize(mr, mr);
  merged.inv_pivot.resize(mr);
  merged.offset.assign(model->bodies.size(), Vec2::Zero());
  merged.rate.assign(k, 0.0);
  joint_current = false;
}

JointCoordinates& Workspace::joint_coordinates() {
  if (!joint_current) build_joint_coordinates(*model, mode, layout, merged.clusters, joint);
  joint_current = true;
  return joint;
}

Workspace::~Workspace() = default;

}  // namespace jumpsim
