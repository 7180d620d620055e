// Constrained dynamics on small workspaces (core/dynamics.cpp, with core/constraints.cpp and
// core/forces.cpp underneath): accelerations that satisfy every constraint row, projections
// onto the constraint manifold, and plastic impacts that conserve what they must and never
// add kinetic energy.
#include "core/constraints.hpp"
#include "core/dynamics.hpp"
#include "core/events.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "core/workspace.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace jumpsim {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;
using test::model_from;

// J v = 0 after a projection or an impulse holds to the conditioning of J M^-1 J^T, relative
// to |J| |v|: the prototype's rear frame (6e-7 kg m^2) against its body (0.1 kg) spreads the
// diagonal of M^-1 over seven decades. (Measured: ~2e-12.)
constexpr double kImpulseJvTol = 1e-10;

MatrixXd mass_matrix(const Workspace& ws) { return ws.inv_mass.cwiseInverse().asDiagonal(); }

ConstraintEval constraints_at(const Workspace& ws, const VectorXd& q, const VectorXd& v) {
  ConstraintEval ce;
  ce.J.resize(ws.layout.rows, ws.n);
  ce.c.resize(ws.layout.rows);
  ce.gamma.resize(ws.layout.rows);
  evaluate_constraints(*ws.model, ws.mode, ws.layout, q, v, ce);
  return ce;
}

double kinetic(const Workspace& ws, const VectorXd& v) { return 0.5 * v.dot(mass_matrix(ws) * v); }

// A velocity satisfying J v = 0 for the workspace's current mode.
VectorXd admissible_velocity(Workspace& ws, const VectorXd& q, std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> U(-scale, scale);
  VectorXd v(ws.n);
  for (int i = 0; i < ws.n; ++i) v[i] = U(rng);
  project_velocities(ws, q, v);
  return v;
}

// A pose on the workspace's constraint manifold near the model's assembled pose.
VectorXd admissible_pose(Workspace& ws, std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> U(-spread, spread);
  VectorXd q = ws.model->initial_q;
  for (int i = 0; i < ws.n; ++i) q[i] += U(rng);
  const double res = project_positions(ws, q, 1e-14, 30);
  EXPECT_LT(res, 1e-12);
  return q;
}

// The prototype with the EPJ open and the foot pinned, or fully airborne.
// `stop` for the leg's stops; the stops on the EPJ's opening (joint "epj") in `epj_stop`.
Mode prototype_mode(const Model& m, bool foot, EpjState epj, StopState stop, StopState epj_stop = StopState::free) {
  Mode mode = initial_mode(m);
  mode.foot_pinned = foot;
  mode.epj = epj;
  mode.contact_active.assign(m.contacts.size(), 0);
  for (std::size_t s = 0; s < m.stops.size(); ++s) mode.stops[s] = m.stops[s].joint == m.epj_joint ? epj_stop : stop;
  return mode;
}

json pendulum_document(double mass, double inertia, double d, double angle) {
  return {{"gravity", 9.81},
          {"bodies", json::array({{{"name", "bob"}, {"mass", mass}, {"inertia", inertia}, {"com", {0.0, 0.0}},
                                   {"angle", angle}, {"points", {{"pivot", {0.0, d}}}}}})},
          {"ground", {{"foot", "bob.pivot"}, {"mu", 100.0}}}};
}

// ---------------------------------------------------------------------------------------------
// solve_dynamics

TEST(Dynamics, PendulumAccelerationAndPivotForceMatchTheClosedForm) {
  const double m = 1.3, I = 0.021, d = 0.4, g = 9.81;
  const Model model = model_from(pendulum_document(m, I, d, 0.0));
  Workspace ws(model);
  for (double theta : {0.0, 0.3, -1.1, 2.5}) {
    for (double omega : {0.0, 1.7, -4.0}) {
      // CoM below the pivot at (0, 0): r = CoM - pivot = R(theta) (0, -d).
      const Vec2 r = rotate(theta, Vec2(0.0, -d));
      VectorXd q(3), v(3);
      q << r.x(), r.y(), theta;
      v << omega * perp(r).x(), omega * perp(r).y(), omega;
      ASSERT_TRUE(solve_dynamics(ws, q, v));
      const double alpha = -m * g * d * std::sin(theta) / (I + m * d * d);
      EXPECT_NEAR(ws.a[2], alpha, 1e-12 * (1 + std::abs(alpha)));
      const Vec2 a_com = alpha * perp(r) - omega * omega * r;
      EXPECT_NEAR(ws.a[0], a_com.x(), 1e-12 * (1 + a_com.norm()));
      EXPECT_NEAR(ws.a[1], a_com.y(), 1e-12 * (1 + a_com.norm()));
      // The pin force on the body is m a_com - weight, in the foot rows (x, then y).
      const Vec2 pin = m * a_com + Vec2(0.0, m * g);
      EXPECT_NEAR(ws.lambda[ws.layout.foot_row], pin.x(), 1e-11 * (1 + pin.norm()));
      EXPECT_NEAR(ws.lambda[ws.layout.foot_row + 1], pin.y(), 1e-11 * (1 + pin.norm()));
      EXPECT_EQ(ws.dissipation, 0.0);
    }
  }
}

struct NamedMode {
  std::string name;
  Mode mode;
};

std::vector<NamedMode> prototype_modes(const Model& m) {
  std::vector<NamedMode> out;
  out.push_back({"initial", initial_mode(m)});
  out.push_back({"stance, EPJ at stop", prototype_mode(m, true, EpjState::at_stop, StopState::free)});
  out.push_back({"stance, EPJ open", prototype_mode(m, true, EpjState::open, StopState::free)});
  out.push_back({"stance, EPJ open, leg at stop", prototype_mode(m, true, EpjState::open, StopState::at_stop)});
  out.push_back({"flight, EPJ open", prototype_mode(m, false, EpjState::open, StopState::free)});
  out.push_back({"flight, EPJ open, leg locked", prototype_mode(m, false, EpjState::open, StopState::locked)});
  out.push_back({"flight, rigid", prototype_mode(m, false, EpjState::relocked, StopState::locked)});
  const bool opening_stop = std::any_of(m.stops.begin(), m.stops.end(), [&](const JointStop& s) { return s.joint == m.epj_joint; });
  if (opening_stop)
    out.push_back({"flight, EPJ on its opening stop, leg locked",
                   prototype_mode(m, false, EpjState::open, StopState::locked, StopState::at_stop)});
  Mode nose = prototype_mode(m, true, EpjState::open, StopState::free);
  nose.contact_active = initial_mode(m).contact_active;  // the initial contacts, EPJ open
  out.push_back({"stance + initial contacts, EPJ open", nose});
  return out;
}

// solve_dynamics at an admissible state near the assembled pose (trial 0: at it, moving),
// with the applied forces and the constraints there.
struct SolvedState {
  VectorXd q, v, f;
  ConstraintEval ce;
  bool solved = false;
};
SolvedState solve_at_random_state(Workspace& ws, std::mt19937& rng, int trial) {
  SolvedState st;
  st.q = admissible_pose(ws, rng, trial == 0 ? 0.0 : 0.01);
  st.v = admissible_velocity(ws, st.q, rng, 3.0);
  st.solved = solve_dynamics(ws, st.q, st.v);
  st.ce = constraints_at(ws, st.q, st.v);
  st.f.resize(ws.n);
  applied_forces(*ws.model, st.q, st.v, st.f);
  return st;
}

// The multipliers of a weld's rows, which the solve on merged clusters leaves NaN: those
// that make M a - f - J^T lambda smallest (zero if the solve is right), by least squares.
VectorXd with_weld_multipliers(const Workspace& ws, const ConstraintEval& ce, const VectorXd& f) {
  VectorXd lambda = ws.lambda;
  std::vector<int> dropped;
  for (int r = 0; r < ws.layout.rows; ++r)
    if (std::isnan(lambda[r])) dropped.push_back(r), lambda[r] = 0;
  if (dropped.empty()) return lambda;
  const VectorXd residual = mass_matrix(ws) * ws.a - f - ce.J.transpose() * lambda;
  MatrixXd Jd(ws.n, dropped.size());
  for (std::size_t i = 0; i < dropped.size(); ++i) Jd.col(i) = ce.J.row(dropped[i]).transpose();
  const VectorXd fitted = Jd.colPivHouseholderQr().solve(residual);
  for (std::size_t i = 0; i < dropped.size(); ++i) lambda[dropped[i]] = fitted[i];
  return lambda;
}

TEST(Dynamics, AccelerationsSatisfyEveryConstraintRow) {
  const Model m = model_from(test::prototype_document());
  std::mt19937 rng(11);
  for (const NamedMode& nm : prototype_modes(m)) {
    SCOPED_TRACE(nm.name);
    Workspace ws(m);
    ws.set_mode(nm.mode);
    ASSERT_GT(ws.layout.rows, 0);
    for (int trial = 0; trial < 5; ++trial) {
      const SolvedState st = solve_at_random_state(ws, rng, trial);
      ASSERT_TRUE(st.solved);
      const VectorXd &v = st.v, &f = st.f;
      const ConstraintEval& ce = st.ce;
      ws.lambda = with_weld_multipliers(ws, ce, f);
      // Acceleration level: J a + gamma = 0, relative to the size of the terms that cancel in
      // it (a = M^-1 f + M^-1 J^T lambda; the EPJ spring's internal forces make both large).
      const VectorXd Ja = ce.J * ws.a;
      const VectorXd free_part = ws.inv_mass.cwiseProduct(f).cwiseAbs();
      const VectorXd reaction_part = ws.inv_mass.cwiseProduct(ce.J.transpose() * ws.lambda).cwiseAbs();
      const double scale = (ce.J.cwiseAbs() * (free_part + reaction_part)).maxCoeff() + ce.gamma.cwiseAbs().maxCoeff();
      EXPECT_LT((Ja + ce.gamma).cwiseAbs().maxCoeff(), 1e-13 * scale);
      // Newton-Euler with the constraint forces: M a = f + J^T lambda.
      const VectorXd residual = mass_matrix(ws) * ws.a - f - ce.J.transpose() * ws.lambda;
      const double fscale = f.cwiseAbs().maxCoeff() + (ce.J.transpose() * ws.lambda).cwiseAbs().maxCoeff();
      EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-12 * fscale);
      // Velocity level stays satisfied (J v = 0 was imposed) and the constraint forces do no work.
      EXPECT_LT(std::abs(v.dot(ce.J.transpose() * ws.lambda)), 1e-11 * fscale * v.cwiseAbs().maxCoeff());
    }
  }
}

// Where welds hold (the EPJ shut or relocked, the leg locked), the right-hand side solves on
// clusters of welded bodies (Clusters) with the welds' rows left out. Its accelerations and
// the multipliers of the rows it keeps are those of the whole system's KKT equations
//   [M J^T; J 0] [a; -lambda] = [f; -gamma]
// solved densely, with every spring's force in f; the rows it drops are exactly the welds' and
// the joints' inside a cluster, and the springs it leaves out (those inside a cluster: the
// EPJ spring while the EPJ is shut) change nothing but rounding.
TEST(Dynamics, MergedWeldsGiveTheWholeSystemsAccelerationsAndForces) {
  const Model m = model_from(test::prototype_document());
  const int body = m.body_index("body"), frame = m.body_index("rear_frame"), femur = m.body_index("femur"),
            tibia = m.body_index("tibia");
  std::mt19937 rng(17);
  int merged_modes = 0;
  for (const NamedMode& nm : prototype_modes(m)) {
    SCOPED_TRACE(nm.name);
    Workspace ws(m);
    ws.set_mode(nm.mode);
    const Clusters& C = ws.merged.clusters;
    const bool epj_weld = nm.mode.epj == EpjState::shut || nm.mode.epj == EpjState::relocked;
    const bool leg_weld = std::find(nm.mode.stops.begin(), nm.mode.stops.end(), StopState::locked) != nm.mode.stops.end();
    EXPECT_EQ(C.of_body[body] == C.of_body[frame], epj_weld);
    EXPECT_EQ(C.of_body[femur] == C.of_body[tibia], leg_weld);
    EXPECT_NE(C.of_body[frame], C.of_body[femur]);  // the hip is a joint, never a weld
    EXPECT_EQ(C.merges(), epj_weld || leg_weld);
    EXPECT_EQ(C.rows, ws.layout.rows - 3 * (epj_weld + leg_weld));
    if (!C.merges()) continue;
    ++merged_modes;
    for (int trial = 0; trial < 4; ++trial) {
      const SolvedState st = solve_at_random_state(ws, rng, trial);
      ASSERT_TRUE(st.solved);
      const VectorXd& f = st.f;
      const ConstraintEval& ce = st.ce;
      const int n = ws.n, rows = ws.layout.rows;
      MatrixXd K = MatrixXd::Zero(n + rows, n + rows);
      K.topLeftCorner(n, n) = mass_matrix(ws);
      K.topRightCorner(n, rows) = ce.J.transpose();
      K.bottomLeftCorner(rows, n) = ce.J;
      VectorXd rhs(n + rows);
      rhs << f, -ce.gamma;
      const VectorXd x = K.fullPivLu().solve(rhs);
      const VectorXd a = x.head(n), lambda = -x.tail(rows);
      const double a_scale = a.cwiseAbs().maxCoeff(), force_scale = lambda.cwiseAbs().maxCoeff() + f.cwiseAbs().maxCoeff();
      EXPECT_LT((ws.a - a).cwiseAbs().maxCoeff(), 1e-9 * a_scale);
      for (int r = 0; r < rows; ++r) {
        EXPECT_EQ(std::isnan(ws.lambda[r]), C.row[r] < 0) << "row " << r;
        if (C.row[r] >= 0) {
          EXPECT_NEAR(ws.lambda[r], lambda[r], 1e-9 * force_scale) << "row " << r;
        }
      }
    }
  }
  EXPECT_GE(merged_modes, 3);
}

// A hanging chain of ten links (nine joints + the pinned top: 20 rows) takes the factorisation's
// any-size path (sizes up to 16 rows are compiled apart); both must satisfy the same equations.
json chain_document(int links) {
  // std::string(prefix) + ..., not prefix + ...: GCC 12 warns (-Wrestrict) on the inlined
  // insert of operator+(const char*, std::string&&), a known false positive of GCC 12.
  auto named = [](const char* prefix, int i) { return std::string(prefix) + std::to_string(i); };
  json bodies = json::array(), joints = json::array();
  for (int i = 0; i < links; ++i) {
    json b = {{"name", named("link", i)}, {"mass", 0.1 + 0.01 * i}, {"inertia", 1e-4 * (1 + i)}, {"com", {0.0, 0.0}},
              {"points", {{"top", {0.0, 0.05}}, {"bottom", {0.0, -0.05}}}}};
    if (i == 0) b["angle"] = 0.3;
    bodies.push_back(b);
    if (i > 0)
      joints.push_back({{"name", named("j", i)}, {"parent", named("link", i - 1)}, {"parent_point", "bottom"},
                        {"child", named("link", i)}, {"child_point", "top"}, {"angle", 0.1 * ((i % 3) - 1)}});
  }
  return {{"gravity", 9.81}, {"bodies", bodies}, {"joints", joints}, {"ground", {{"foot", "link0.top"}, {"mu", 100.0}}}};
}

TEST(Dynamics, ChainBeyondTheFixedSizesSatisfiesEveryRow) {
  for (int links : {8, 10}) {  // 16 rows (the largest fixed size) and 20 (any size)
    SCOPED_TRACE(links);
    const Model m = model_from(chain_document(links));
    Workspace ws(m);
    ASSERT_EQ(ws.layout.rows, 2 * links);
    std::mt19937 rng(5);
    const VectorXd q = admissible_pose(ws, rng, 0.02);
    const VectorXd v = admissible_velocity(ws, q, rng, 2.0);
    ASSERT_TRUE(solve_dynamics(ws, q, v));
    const ConstraintEval ce = constraints_at(ws, q, v);
    VectorXd f(ws.n);
    applied_forces(m, q, v, f);
    const double scale = (ce.J.cwiseAbs() * ws.a.cwiseAbs()).maxCoeff() + ce.gamma.cwiseAbs().maxCoeff();
    EXPECT_LT((ce.J * ws.a + ce.gamma).cwiseAbs().maxCoeff(), 1e-12 * scale);
    const VectorXd residual = mass_matrix(ws) * ws.a - f - ce.J.transpose() * ws.lambda;
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-12 * (f.cwiseAbs().maxCoeff() + (ce.J.transpose() * ws.lambda).cwiseAbs().maxCoeff()));
  }
}

TEST(Dynamics, JacobianAndVelocityProductMatchFiniteDifferences) {
  const Model m = model_from(test::prototype_document());
  std::mt19937 rng(5);
  for (const NamedMode& nm : prototype_modes(m)) {
    SCOPED_TRACE(nm.name);
    Workspace ws(m);
    ws.set_mode(nm.mode);
    const VectorXd q = admissible_pose(ws, rng, 0.01);
    std::uniform_real_distribution<double> U(-3.0, 3.0);
    VectorXd v(ws.n);
    for (int i = 0; i < ws.n; ++i) v[i] = U(rng);  // any v: gamma = (dJ/dt) v needs no J v = 0
    const ConstraintEval ce = constraints_at(ws, q, v);
    const double h = 1e-6;
    MatrixXd J_fd(ws.layout.rows, ws.n);
    for (int i = 0; i < ws.n; ++i) {
      VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      J_fd.col(i) = (constraints_at(ws, qp, v).c - constraints_at(ws, qm, v).c) / (2 * h);
    }
    EXPECT_LT((J_fd - ce.J).cwiseAbs().maxCoeff(), 1e-8);
    const VectorXd gamma_fd = (constraints_at(ws, q + h * v, v).J - constraints_at(ws, q - h * v, v).J) * v / (2 * h);
    EXPECT_LT((gamma_fd - ce.gamma).cwiseAbs().maxCoeff(), 1e-7 * (1 + ce.gamma.cwiseAbs().maxCoeff()));
  }
}

TEST(Dynamics, DegenerateRowsAreReported) {
  // A box pinned at its foot with both bottom corners also held: four rows on three coordinates.
  const Model m = model_from(test::box_document());
  Workspace ws(m);
  Mode mode = initial_mode(m);
  mode.contact_active[0] = mode.contact_active[1] = 1;
  ws.set_mode(mode);
  ASSERT_EQ(ws.layout.rows, 4);
  EXPECT_FALSE(solve_dynamics(ws, m.initial_q, VectorXd::Zero(3)));
  EXPECT_EQ(free_dof(ws, m.initial_q, ws.layout.rows), 0);
  // One corner only: three independent rows, the box is held.
  mode.contact_active[1] = 0;
  ws.set_mode(mode);
  EXPECT_TRUE(solve_dynamics(ws, m.initial_q, VectorXd::Zero(3)));
  EXPECT_EQ(free_dof(ws, m.initial_q, ws.layout.rows), 0);
}

// The applied forces behind solve_dynamics: springs and dampers are internal (no net force,
// no net moment), gravity is the only external load, and their power is what the energy
// function says it is: f . v = -dU/dt - dissipation.
TEST(Dynamics, AppliedForcesAreInternalAndMatchTheEnergy) {
  json doc = test::prototype_document();
  if (doc.contains("epj")) doc["epj"]["damping"] = 0.7;
  for (auto& s : doc["torsion_springs"]) s["damping"] = 0.003;
  const Model m = model_from(doc);
  const int n = m.dof_coordinates();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    VectorXd q = m.initial_q, v(n), f(n);
    for (int i = 0; i < n; ++i) {
      q[i] += 0.05 * U(rng);  // anywhere, on the manifold or not
      v[i] = 2 * U(rng);
    }
    const double dissipation = applied_forces(m, q, v, f);
    EXPECT_GE(dissipation, 0.0);
    Vec2 net = Vec2::Zero();
    double moment = 0, weight_moment = 0, scale = 0;
    for (std::size_t b = 0; b < m.bodies.size(); ++b) {
      const int k = static_cast<int>(b);
      const Vec2 fb(f[3 * k], f[3 * k + 1]);
      net += fb;
      moment += f[3 * k + 2] + cross(body_com(q, k), fb);  // about the world origin
      weight_moment += cross(body_com(q, k), Vec2(0.0, -m.bodies[b].mass * m.gravity));
      scale += fb.norm() + std::abs(f[3 * k + 2]);
    }
    EXPECT_NEAR(net.x(), 0.0, 1e-12 * scale);
    EXPECT_NEAR(net.y(), -m.total_mass() * m.gravity, 1e-12 * scale);
    EXPECT_NEAR(moment, weight_moment, 1e-12 * scale);
    // Power balance against the potential energy (gravity + springs) along v.
    const double h = 1e-6;
    const Energy ep = energy(m, q + h * v, v), em = energy(m, q - h * v, v);
    const double dU = ((ep.gravity + ep.elastic) - (em.gravity + em.elastic)) / (2 * h);
    EXPECT_NEAR(f.dot(v), -dU - dissipation, 1e-6 * (std::abs(f.dot(v)) + dissipation + 1e-3));
  }
}

// ---------------------------------------------------------------------------------------------
// project_positions / project_velocities

TEST(Dynamics, PositionProjectionLandsOnTheManifold) {
  const Model m = model_from(test::prototype_document());
  std::mt19937 rng(2);
  for (const NamedMode& nm : prototype_modes(m)) {
    SCOPED_TRACE(nm.name);
    Workspace ws(m);
    ws.set_mode(nm.mode);
    for (int trial = 0; trial < 5; ++trial) {
      const VectorXd on = admissible_pose(ws, rng, 0.01);
      // Already on the manifold: projection is the identity.
      VectorXd q = on;
      EXPECT_LT(project_positions(ws, q, 1e-13), 1e-12);
      EXPECT_LT((q - on).cwiseAbs().maxCoeff(), 1e-12);
      // Knocked off by 1e-3: back on to < 1e-12 with the default iteration count.
      std::uniform_real_distribution<double> U(-1e-3, 1e-3);
      for (int i = 0; i < ws.n; ++i) q[i] += U(rng);
      ASSERT_GT(constraints_at(ws, q, ws.v).c.cwiseAbs().maxCoeff(), 1e-6);
      const double res = project_positions(ws, q, 1e-13);
      EXPECT_LT(res, 1e-12);
      EXPECT_LT(constraints_at(ws, q, ws.v).c.cwiseAbs().maxCoeff(), 1e-12);  // the reported residual is the real one
      // Independent check of each revolute joint's closure.
      for (const Joint& j : m.joints)
        EXPECT_LT((world_point(q, j.parent, j.parent_point) - world_point(q, j.child, j.child_point)).norm(), 1e-12);
    }
  }
}

TEST(Dynamics, PositionProjectionIsTheLeastMoveInTheMassMetric) {
  // For a tiny displacement d off the manifold the correction is the mass-orthogonal one:
  // it undoes d's normal part and leaves its tangent part (t^T M dq = 0 for J t = 0).
  const Model m = model_from(test::prototype_document());
  std::mt19937 rng(9);
  Workspace ws(m);
  ws.set_mode(prototype_mode(m, true, EpjState::open, StopState::free));
  const VectorXd on = admissible_pose(ws, rng, 0.01);
  const ConstraintEval ce = constraints_at(ws, on, ws.v);
  std::uniform_real_distribution<double> U(-1e-7, 1e-7);
  VectorXd q = on;
  for (int i = 0; i < ws.n; ++i) q[i] += U(rng);
  const VectorXd before = q;
  project_positions(ws, q, 1e-15);
  const VectorXd dq = q - before;
  const MatrixXd N = ce.J.fullPivLu().kernel();  // tangent directions at the pose
  ASSERT_GT(N.cols(), 0);
  const VectorXd tangential = N.transpose() * mass_matrix(ws) * dq;
  EXPECT_LT(tangential.cwiseAbs().maxCoeff(), 1e-6 * (N.transpose() * mass_matrix(ws)).cwiseAbs().maxCoeff() * dq.cwiseAbs().maxCoeff());
}

TEST(Dynamics, VelocityProjectionGivesJvZeroAndOnlyRemovesEnergy) {
  const Model m = model_from(test::prototype_document());
  std::mt19937 rng(4);
  for (const NamedMode& nm : prototype_modes(m)) {
    SCOPED_TRACE(nm.name);
    Workspace ws(m);
    ws.set_mode(nm.mode);
    const VectorXd q = admissible_pose(ws, rng, 0.01);
    std::uniform_real_distribution<double> U(-2.0, 2.0);
    VectorXd v(ws.n);
    for (int i = 0; i < ws.n; ++i) v[i] = U(rng);
    const VectorXd v0 = v;
    project_velocities(ws, q, v);
    const ConstraintEval ce = constraints_at(ws, q, v);
    EXPECT_LT((ce.J * v).cwiseAbs().maxCoeff(), kImpulseJvTol * (ce.J.cwiseAbs() * v0.cwiseAbs()).maxCoeff());
    EXPECT_LE(kinetic(ws, v), kinetic(ws, v0));
  }
}

// ---------------------------------------------------------------------------------------------
// apply_impulse

struct ImpactCheck {
  double jv = 0, linear = 0, angular = 0, energy_gain = 0, pythagoras = 0;
};

// Applies the impulse for the workspace's mode to v; measures what it must preserve.
ImpactCheck impact(Workspace& ws, const VectorXd& q, VectorXd& v) {
  const Model& m = *ws.model;
  const VectorXd v0 = v;
  const Momentum p0 = momentum(m, q, v0);
  const double ke0 = kinetic(ws, v0);
  apply_impulse(ws, q, v);
  const ConstraintEval ce = constraints_at(ws, q, v);
  const Momentum p1 = momentum(m, q, v);
  ImpactCheck c;
  c.jv = (ce.J * v).cwiseAbs().maxCoeff() / ((ce.J.cwiseAbs() * v0.cwiseAbs()).maxCoeff() + 1e-300);
  c.linear = (p1.linear - p0.linear).norm() / (m.total_mass() * v0.cwiseAbs().maxCoeff());
  double L_scale = 0;  // size of the angular momentum's terms
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    const int k = static_cast<int>(b);
    L_scale += m.bodies[b].inertia * std::abs(v0[3 * k + 2]) +
               m.bodies[b].mass * (body_com(q, k) - p0.com).norm() * Vec2(v0[3 * k], v0[3 * k + 1]).norm();
  }
  c.angular = std::abs(p1.angular - p0.angular) / L_scale;
  c.energy_gain = (kinetic(ws, v) - ke0) / ke0;
  // A plastic impact is the mass-orthogonal projection: KE0 = KE1 + KE(v0 - v1).
  c.pythagoras = std::abs(ke0 - kinetic(ws, v) - kinetic(ws, v0 - v)) / ke0;
  return c;
}

TEST(Dynamics, InternalImpactsConserveMomentumAndNeverAddEnergy) {
  // The airborne prototype: the leg reaching its locking stop, the EPJ relocking, or both
  // at once (which leaves one rigid body).
  const Model m = model_from(test::prototype_document());
  struct Case {
    const char* name;
    EpjState epj_before, epj_after;
    StopState stop_before, stop_after;
  };
  const Case cases[] = {
      {"leg stop locks", EpjState::open, EpjState::open, StopState::free, StopState::locked},
      {"EPJ relocks", EpjState::open, EpjState::relocked, StopState::locked, StopState::locked},
      {"both at once", EpjState::open, EpjState::relocked, StopState::free, StopState::locked},
  };
  std::mt19937 rng(21);
  for (const Case& cs : cases) {
    SCOPED_TRACE(cs.name);
    Workspace ws(m);
    for (int trial = 0; trial < 20; ++trial) {
      ws.set_mode(prototype_mode(m, false, cs.epj_before, cs.stop_before));
      const VectorXd q = admissible_pose(ws, rng, 0.01);
      VectorXd v = admissible_velocity(ws, q, rng, 2.0);
      ws.set_mode(prototype_mode(m, false, cs.epj_after, cs.stop_after));
      const ImpactCheck c = impact(ws, q, v);
      EXPECT_LT(c.jv, kImpulseJvTol);
      EXPECT_LT(c.linear, 1e-13);
      EXPECT_LT(c.angular, 1e-12);
      EXPECT_LE(c.energy_gain, 1e-14);
      EXPECT_LT(c.pythagoras, 1e-12);
      if (cs.epj_after == EpjState::relocked && cs.stop_after == StopState::locked) {
        // One rigid body: every body turns at L / I about the common CoM.
        ASSERT_EQ(free_dof(ws, q, ws.layout.internal_rows), 3);
        const Momentum p = momentum(m, q, v);
        double I = 0;
        for (std::size_t b = 0; b < m.bodies.size(); ++b)
          I += m.bodies[b].inertia + m.bodies[b].mass * (body_com(q, static_cast<int>(b)) - p.com).squaredNorm();
        for (std::size_t b = 0; b < m.bodies.size(); ++b)
          EXPECT_NEAR(v[3 * b + 2], p.angular / I, 1e-12 * (1 + std::abs(p.angular / I)));
      }
    }
  }
}

TEST(Dynamics, ImpulsesNeverAddEnergyEvenFromInconsistentVelocities) {
  // Arbitrary pre-impact velocities (not even satisfying the old constraints) on every mode.
  const Model m = model_from(test::prototype_document());
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  for (const NamedMode& nm : prototype_modes(m)) {
    SCOPED_TRACE(nm.name);
    Workspace ws(m);
    ws.set_mode(nm.mode);
    for (int trial = 0; trial < 20; ++trial) {
      const VectorXd q = admissible_pose(ws, rng, 0.01);
      VectorXd v(ws.n);
      for (int i = 0; i < ws.n; ++i) v[i] = U(rng);
      const ImpactCheck c = impact(ws, q, v);
      EXPECT_LT(c.jv, kImpulseJvTol);
      EXPECT_LE(c.energy_gain, 1e-14);
      EXPECT_LT(c.pythagoras, 1e-12);
    }
  }
}

TEST(Dynamics, ACornerLandingStopsTheCornerAndConservesWhatTheImpulseCannotChange) {
  // A free box falling and spinning onto one corner (frictionless plastic contact): the
  // corner's normal velocity vanishes, the impulse pushes, horizontal momentum and the
  // angular momentum about the corner are unchanged, energy is lost.
  const Model m = model_from(test::box_document());
  Workspace ws(m);
  Mode mode = initial_mode(m);
  mode.foot_pinned = false;
  mode.contact_active.assign(m.contacts.size(), 0);
  mode.contact_active[1] = 1;  // outline[1], the bottom right corner
  ws.set_mode(mode);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const double theta = 0.5 * U(rng);
    VectorXd q(3);
    q << 0.0, 0.0, theta;
    q[1] = -world_point(q, 0, m.contacts[1].local).y();  // corner on the ground
    VectorXd v(3);
    v << U(rng), -1.0 - std::abs(U(rng)), 10 * U(rng);
    const Vec2 corner = world_point(q, 0, m.contacts[1].local);
    const Vec2 corner_velocity = world_velocity(q, v, 0, m.contacts[1].local);
    if (corner_velocity.y() >= 0) continue;  // not approaching
    const double mass = m.bodies[0].mass, I = m.bodies[0].inertia;
    auto L_corner = [&](const VectorXd& w) {
      return I * w[2] + mass * cross(body_com(q, 0) - corner, Vec2(w[0], w[1]));
    };
    const double L0 = L_corner(v), px0 = mass * v[0];
    const VectorXd v0 = v;
    const ImpactCheck c = impact(ws, q, v);
    EXPECT_LT(c.jv, 1e-12);
    EXPECT_LE(c.energy_gain, 0.0);
    EXPECT_LT(c.pythagoras, 1e-12);
    EXPECT_GT(ws.lambda[ws.layout.contact_row[1]], 0.0);  // pushing
    EXPECT_NEAR(world_velocity(q, v, 0, m.contacts[1].local).y(), 0.0, 1e-13);
    EXPECT_NEAR(mass * v[0], px0, 1e-14);
    EXPECT_NEAR(L_corner(v), L0, 1e-13 * (std::abs(L0) + I * std::abs(v0[2]) + 1));
    // Closed form: vertical impulse P at the corner, v+ = v- + P (0, 1)/m, w+ = w- + P rx / I,
    // with the corner's vertical velocity brought to zero.
    const Vec2 r = corner - body_com(q, 0);
    const double P = -corner_velocity.y() / (1.0 / mass + r.x() * r.x() / I);
    EXPECT_NEAR(ws.lambda[ws.layout.contact_row[1]], P, 1e-12 * std::abs(P));
    EXPECT_NEAR(v[1], v0[1] + P / mass, 1e-12);
    EXPECT_NEAR(v[2], v0[2] + P * r.x() / I, 1e-11);
  }
}

}  // namespace
}  // namespace jumpsim
