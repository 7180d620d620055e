#include "core/joint_coordinates.hpp"

#include "core/dynamics.hpp"
#include "core/simulate.hpp"
#include "core/workspace.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace jumpsim {
namespace {

using test::model_from;

struct NamedMode {
  std::string name;
  Mode mode;
};

int stop_named(const Model& m, const std::string& name) {
  for (std::size_t s = 0; s < m.stops.size(); ++s)
    if (m.stops[s].name == name) return static_cast<int>(s);
  return -1;
}

// The modes a prototype jump passes through, and a few it may (a held stop, a landing).
std::vector<NamedMode> prototype_modes(const Model& m) {
  std::vector<NamedMode> out;
  const Mode stance = initial_mode(m);
  const int knee = stop_named(m, "leg_extension"), opening = stop_named(m, "epj_opening");
  auto add = [&](const std::string& name, auto change) {
    Mode mode = stance;
    change(mode);
    out.push_back({name, mode});
  };
  add("stance shut", [](Mode&) {});
  add("stance at stop", [](Mode& mo) { mo.epj = EpjState::at_stop; });
  add("stance at stop, nose up", [](Mode& mo) {
    mo.epj = EpjState::at_stop;
    std::fill(mo.contact_active.begin(), mo.contact_active.end(), 0);
  });
  add("stance open", [](Mode& mo) {
    mo.epj = EpjState::open;
    std::fill(mo.contact_active.begin(), mo.contact_active.end(), 0);
  });
  add("stance open, knee held", [&](Mode& mo) {
    mo.epj = EpjState::open;
    std::fill(mo.contact_active.begin(), mo.contact_active.end(), 0);
    mo.stops[knee] = StopState::at_stop;
  });
  auto airborne = [](Mode& mo) {
    mo.foot_pinned = false;
    std::fill(mo.contact_active.begin(), mo.contact_active.end(), 0);
  };
  add("flight open", [&](Mode& mo) { airborne(mo), mo.epj = EpjState::open; });
  add("flight open, knee locked", [&](Mode& mo) {
    airborne(mo), mo.epj = EpjState::open;
    mo.stops[knee] = StopState::locked;
  });
  add("flight at stop, knee locked", [&](Mode& mo) {
    airborne(mo), mo.epj = EpjState::at_stop;
    mo.stops[knee] = StopState::locked;
  });
  add("flight on the opening stop", [&](Mode& mo) {
    airborne(mo), mo.epj = EpjState::open;
    mo.stops[opening] = StopState::at_stop;
  });
  add("flight relocked, knee locked", [&](Mode& mo) {
    airborne(mo), mo.epj = EpjState::relocked;
    mo.stops[knee] = StopState::locked;
  });
  add("landing on two contacts", [&](Mode& mo) {
    airborne(mo), mo.epj = EpjState::open;
    mo.stops[knee] = StopState::locked;
    mo.contact_active[0] = mo.contact_active[1] = 1;
  });
  return out;
}

// A state on the manifold of ws's mode near the model's initial pose: random joint
// coordinates and rates about it, projected onto the multiplier rows.
void random_state(Workspace& ws, std::mt19937& rng, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const JointCoordinates& jc = ws.joint_coordinates();
  std::vector<double> z(jc.count), zdot(jc.count);
  q = ws.model->initial_q;
  v = Eigen::VectorXd::Zero(ws.n);
  joint_state(*ws.model, jc, q, v, z.data(), zdot.data());
  for (int k = 0; k < jc.count; ++k) {
    z[k] += 0.02 * u(rng);
    zdot[k] = 2.0 * u(rng);
  }
  maximal_state(*ws.model, ws.joint_coordinates(), z.data(), zdot.data(), q, v);
  project_positions(ws, q, 1e-15, 20);
  project_velocities(ws, q, v);
}

double max_abs(const Eigen::VectorXd& x) { return x.cwiseAbs().maxCoeff(); }

void expect_joint_dynamics_match(const Model& m, const NamedMode& nm, int samples) {
  SCOPED_TRACE(nm.name);
  Workspace ws(m);
  ws.set_mode(nm.mode);
  const JointCoordinates& jc = ws.joint_coordinates();
  ASSERT_TRUE(jc.supported) << jc.unsupported;
  std::mt19937 rng(7);
  for (int i = 0; i < samples; ++i) {
    Eigen::VectorXd q, v;
    random_state(ws, rng, q, v);
    ASSERT_TRUE(solve_dynamics(ws, q, v));
    const Eigen::VectorXd a = ws.a, lambda = ws.lambda;

    const int nz = jc.count;
    std::vector<double> z(nz), zdot(nz), zddot(nz);
    joint_state(m, jc, q, v, z.data(), zdot.data());
    Eigen::VectorXd q2 = q, v2 = v;
    maximal_state(m, ws.joint, z.data(), zdot.data(), q2, v2);
    EXPECT_LE(max_abs(q2 - q), 1e-12);
    EXPECT_LE(max_abs(v2 - v), 1e-12 * std::max(1.0, max_abs(v)));

    ASSERT_TRUE(solve_joint_dynamics(ws, z.data(), zdot.data(), zddot.data()));
    EXPECT_LE(max_abs(ws.a - a), 1e-9 * max_abs(a)) << "a joint:\n" << ws.a.transpose() << "\nmaximal:\n" << a.transpose();
    std::vector<int> guarded = jc.multiplier_row;
    if (ws.layout.foot_row >= 0) guarded.insert(guarded.end(), {ws.layout.foot_row, ws.layout.foot_row + 1});
    double scale = 1.0;
    for (int r : guarded) scale = std::max(scale, std::abs(lambda[r]));
    for (int r : guarded) EXPECT_NEAR(ws.lambda[r], lambda[r], 1e-9 * scale) << "row " << r;
  }
}

TEST(JointCoordinates, AccelerationsAndGuardForcesEqualTheMaximalOnesInEveryPrototypeMode) {
  for (const nlohmann::json& doc : {test::prototype_document(), test::compression_prototype_document(),
                                    test::without_module_origin(test::prototype_document())}) {
    const Model m = model_from(doc);
    for (const NamedMode& nm : prototype_modes(m)) expect_joint_dynamics_match(m, nm, 20);
  }
}

TEST(JointCoordinates, TheBoxOnItsFootMatchesTheMaximalDynamics) {
  const Model m = model_from(test::box_document());
  NamedMode stance{"box stance", initial_mode(m)};
  expect_joint_dynamics_match(m, stance, 10);
  NamedMode flight{"box flight", initial_mode(m)};
  flight.mode.foot_pinned = false;
  std::fill(flight.mode.contact_active.begin(), flight.mode.contact_active.end(), 0);
  expect_joint_dynamics_match(m, flight, 10);
}

TEST(JointCoordinates, StanceHasTheFootAngleAndTheFreeJoints) {
  const Model m = model_from(test::prototype_document());
  Workspace ws(m);
  // Shut EPJ: the tibia's angle and the knee (the hip is coupled to it).
  EXPECT_EQ(ws.joint_coordinates().count, 2);
  EXPECT_TRUE(ws.joint_coordinates().pinned);
  Mode flight = initial_mode(m);
  flight.foot_pinned = false;
  flight.epj = EpjState::open;
  std::fill(flight.contact_active.begin(), flight.contact_active.end(), 0);
  ws.set_mode(flight);
  EXPECT_EQ(ws.joint_coordinates().count, 5);  // x, y, angle; knee; EPJ
  EXPECT_TRUE(ws.joint_coordinates().multiplier_row.empty());
}

TEST(JointCoordinates, AClosedLoopFallsBackToMaximalCoordinates) {
  Model m = model_from(test::prototype_document());
  Joint loop = m.joints[0];  // a second joint between the rear frame and the femur
  loop.name = "loop";
  m.joints.push_back(loop);
  Workspace ws(m);
  EXPECT_FALSE(ws.joint_coordinates().supported);
  EXPECT_EQ(ws.joint_coordinates().unsupported, "a closed loop of joints");
}

TEST(JointCoordinates, AJumpMatchesTheMaximalCoordinatesOne) {
  const nlohmann::json doc = test::prototype_document();
  const Result joint = simulate(model_from(doc));
  const Result maximal = simulate(model_from(test::with(doc, "/solver/coordinates", "maximal")));
  ASSERT_EQ(joint.status, Status::ok);
  ASSERT_EQ(maximal.status, Status::ok);
  EXPECT_NEAR(joint.omega_final, maximal.omega_final, 1e-7);
  EXPECT_NEAR(joint.t_takeoff, maximal.t_takeoff, 1e-9);
  ASSERT_EQ(joint.events.size(), maximal.events.size());
  for (std::size_t i = 0; i < joint.events.size(); ++i) EXPECT_EQ(joint.events[i].name, maximal.events[i].name);
  EXPECT_LT(joint.rhs_evaluations, 2 * maximal.rhs_evaluations);
}

}  // namespace
}  // namespace jumpsim
