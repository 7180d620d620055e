// Closed-form rigid flight (core/flight.cpp): make_ballistic, Ballistic::state_at / com_at /
// apex_time and find_touchdown, checked against hand-derived closed forms for a rigid body
// thrown with a known velocity and spin.
#include "core/events.hpp"
#include "core/flight.hpp"
#include "core/forces.hpp"
#include "core/kinematics.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::model_from;

// One body whose only ground contact is its foot, placed at the CoM: the foot's height is
// the CoM's height whatever the spin, so touchdown has a closed form.
json point_foot_body(double gravity) {
  return {{"gravity", gravity},
          {"bodies", json::array({{{"name", "ball"}, {"mass", 0.7}, {"inertia", 3.0e-3}, {"com", {0.0, 0.0}},
                                   {"angle", 0.0}, {"points", {{"c", {0.0, 0.0}}}}}})},
          {"ground", {{"foot", "ball.c"}}}};
}

// One body with a long arm: the foot is at distance R from the CoM, no outline.
json arm_body(double gravity, double R) {
  return {{"gravity", gravity},
          {"bodies", json::array({{{"name", "bar"}, {"mass", 1.3}, {"inertia", 0.02}, {"com", {0.0, 0.0}},
                                   {"angle", 0.0}, {"points", {{"tip", {R, 0.0}}}}}})},
          {"ground", {{"foot", "bar.tip"}}}};
}

// A box: four outline vertices plus the foot at the middle of its bottom edge.
json box_body(double gravity) {
  return {{"gravity", gravity},
          {"bodies", json::array({{{"name", "box"}, {"mass", 2.0}, {"inertia", 0.05}, {"com", {0.0, 0.0}},
                                   {"angle", 0.0}, {"points", {{"foot", {0.02, -0.05}}}},
                                   {"outline", {{-0.1, -0.05}, {0.1, -0.05}, {0.1, 0.05}, {-0.1, 0.05}}}}})},
          {"ground", {{"foot", "box.foot"}}}};
}

Eigen::VectorXd vec3(double a, double b, double c) { return (Eigen::VectorXd(3) << a, b, c).finished(); }

double contact_height(const Model& m, const Eigen::VectorXd& q, int contact) {
  const BodyPoint& p = contact >= 0 ? m.contacts[contact] : m.foot.point;
  return world_point(q, p.body, p.local).y();
}

TEST(Flight, ApexAndLandingOfASpinningBodyMatchTheClosedForm) {
  const double g = 9.81;
  const Model m = model_from(point_foot_body(g));
  ASSERT_TRUE(m.contacts.empty());
  const double t0 = 0.3, x0 = -0.2, y0 = 0.15, theta0 = 0.4;
  const double vx = 1.7, vy = 2.3, omega = -23.0;
  const Ballistic b = make_ballistic(m, t0, vec3(x0, y0, theta0), vec3(vx, vy, omega));
  EXPECT_NEAR(b.omega, omega, 1e-12);
  EXPECT_NEAR(b.vcom0.x(), vx, 1e-15);
  EXPECT_NEAR(b.vcom0.y(), vy, 1e-15);

  // Apex: vy - g s = 0.
  const double s_apex = vy / g;
  EXPECT_NEAR(b.apex_time(), t0 + s_apex, 1e-12);
  EXPECT_NEAR(b.com_at(t0 + s_apex).y(), y0 + vy * vy / (2 * g), 1e-12);

  // Landing: y0 + vy s - g s^2 / 2 = 0, the positive root.
  const double s_land = (vy + std::sqrt(vy * vy + 2 * g * y0)) / g;
  const Touchdown td = find_touchdown(m, b, 10.0);
  ASSERT_TRUE(td.found);
  EXPECT_EQ(td.contact, -1);  // the foot
  EXPECT_NEAR(td.t, t0 + s_land, 1e-10 * (t0 + s_land));
  EXPECT_NEAR(b.com_at(td.t).x() - x0, vx * s_land, 1e-10);

  Eigen::VectorXd q, v;
  b.state_at(td.t, q, v);
  EXPECT_NEAR(q[0], x0 + vx * s_land, 1e-10);
  EXPECT_NEAR(q[1], 0.0, 1e-10);
  EXPECT_NEAR(q[2], theta0 + omega * s_land, 1e-9);
  EXPECT_NEAR(v[0], vx, 1e-12);
  EXPECT_NEAR(v[1], vy - g * s_land, 1e-10);
  EXPECT_NEAR(v[2], omega, 1e-12);

  // Nothing before t_end: not found.
  EXPECT_FALSE(find_touchdown(m, b, t0 + 0.9 * s_land).found);
}

TEST(Flight, LandingOfAnOffsetPointWithoutSpin) {
  // The foot at distance R, body tilted by alpha and not spinning: the foot stays at a fixed
  // offset R sin(alpha) from the CoM's height.
  const double g = 9.81, R = 0.3, alpha = -0.6;
  const Model m = model_from(arm_body(g, R));
  const double x0 = 0.1, y0 = 0.5, vx = -0.8, vy = 1.1;
  const Ballistic b = make_ballistic(m, 0.0, vec3(x0, y0, alpha), vec3(vx, vy, 0.0));
  const double h0 = y0 + R * std::sin(alpha);
  const double s_land = (vy + std::sqrt(vy * vy + 2 * g * h0)) / g;
  const Touchdown td = find_touchdown(m, b, 10.0);
  ASSERT_TRUE(td.found);
  EXPECT_EQ(td.contact, -1);
  EXPECT_NEAR(td.t, s_land, 1e-10 * s_land);
  EXPECT_NEAR(b.com_at(td.t).x() - x0, vx * s_land, 1e-10);
}

TEST(Flight, ApexOfABodyAlreadyFallingIsTheStart) {
  const Model m = model_from(point_foot_body(9.81));
  const Ballistic b = make_ballistic(m, 1.25, vec3(0, 1, 0), vec3(0.5, -0.2, 3.0));
  EXPECT_DOUBLE_EQ(b.apex_time(), 1.25);
}

// Gravity 0, no vertical CoM velocity: the tip of a spinning arm at height
// h + R sin(phi0 + omega s) dips below the ground only for |psi + pi/2| < acos(h / R). With a
// window of 1e-4 rad (2e-5 s at 5 rad/s) both ends of whatever interval find_touchdown
// samples are almost surely clear of the ground, so only the dip search can find it; five
// placements of the dip make a lucky sample inside the window irrelevant.
TEST(Flight, ADipBelowTheGroundBetweenSamplesIsFound) {
  const double R = 0.2, omega = 5.0, window = 1e-4;
  const double h = R * std::cos(window);
  const Model m = model_from(arm_body(0.0, R));
  for (double s_low : {0.0123456, 0.1372, 0.2918, 0.4445, 0.61803}) {
    const double phi0 = -M_PI / 2 - omega * s_low;  // lowest point at s_low
    const Ballistic b = make_ballistic(m, 0.0, vec3(0.0, h, phi0), vec3(0.4, 0.0, omega));
    ASSERT_NEAR(b.omega, omega, 1e-12);
    const double s_enter = s_low - window / omega;
    const Touchdown td = find_touchdown(m, b, 1.0);
    ASSERT_TRUE(td.found) << "dip at " << s_low << " missed";
    EXPECT_EQ(td.contact, -1);
    EXPECT_NEAR(td.t, s_enter, 1e-10 * s_enter) << "dip at " << s_low;
    Eigen::VectorXd q, v;
    b.state_at(td.t, q, v);
    EXPECT_NEAR(contact_height(m, q, -1), 0.0, 1e-15);
  }
}

// A spinning box with gravity: no closed form for which vertex lands first, so check the
// answer's defining properties against a dense independent scan.
TEST(Flight, FirstTouchdownOfASpinningBoxIsTheEarliestZeroOfAnyContact) {
  const Model m = model_from(box_body(9.81));
  ASSERT_EQ(m.contacts.size(), 4u);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const double y0 = 0.25 + 0.2 * U(rng), theta0 = 3 * U(rng);
    const double vx = U(rng), vy = 1.5 * U(rng), omega = 40 * U(rng);
    const Ballistic b = make_ballistic(m, 0.1, vec3(0.0, y0, theta0), vec3(vx, vy, omega));
    const Touchdown td = find_touchdown(m, b, 5.0);
    ASSERT_TRUE(td.found) << "trial " << trial;
    Eigen::VectorXd q, v;
    b.state_at(td.t, q, v);
    EXPECT_NEAR(contact_height(m, q, td.contact), 0.0, 1e-12) << "trial " << trial;
    const BodyPoint& p = td.contact >= 0 ? m.contacts[td.contact] : m.foot.point;
    EXPECT_LE(world_velocity(q, v, p.body, p.local).y(), 1e-12) << "trial " << trial;  // coming down
    // Dense scan: no contact below the ground before td.t.
    const int n = 20000;
    double lowest = 1e300;
    for (int i = 0; i < n; ++i) {
      const double t = b.t0 + (td.t - b.t0) * i / n;
      b.state_at(t, q, v);
      for (int c = -1; c < static_cast<int>(m.contacts.size()); ++c) lowest = std::min(lowest, contact_height(m, q, c));
    }
    EXPECT_GT(lowest, -1e-12) << "trial " << trial << ": a contact went below the ground before the reported touchdown";
  }
}

// A rigid multi-body state (the prototype's assembled pose moved as one body): the ballistic
// recovers the common spin, conserves momentum and energy in closed form, keeps every joint
// closed and its positions integrate to its velocities.
TEST(Flight, BallisticOfARigidAssemblyIsExactRigidMotion) {
  const Model m = model_from(test::prototype_document());
  const int nb = static_cast<int>(m.bodies.size());
  const double M = m.total_mass(), g = m.gravity;
  Eigen::VectorXd q = m.initial_q;
  // Lift it clear and give it a rigid velocity field about its CoM.
  for (int b = 0; b < nb; ++b) q[3 * b + 1] += 0.5;
  const Momentum at_rest = momentum(m, q, Eigen::VectorXd::Zero(3 * nb));
  const Vec2 vc(1.9, 2.7);
  const double omega = -17.0;
  Eigen::VectorXd v(3 * nb);
  for (int b = 0; b < nb; ++b) {
    v.segment<2>(3 * b) = vc + omega * perp(body_com(q, b) - at_rest.com);
    v[3 * b + 2] = omega;
  }
  const double t0 = 0.05;
  const Ballistic bal = make_ballistic(m, t0, q, v);
  EXPECT_NEAR(bal.omega, omega, 1e-12 * std::abs(omega));
  EXPECT_NEAR((bal.com0 - at_rest.com).norm(), 0.0, 1e-15);
  EXPECT_NEAR((bal.vcom0 - vc).norm(), 0.0, 1e-13);
  EXPECT_NEAR(bal.apex_time(), t0 + vc.y() / g, 1e-13);

  const Momentum p0 = momentum(m, q, v);
  const double E0 = energy(m, q, v).total();
  Eigen::VectorXd qt, vt, qp, vp, qm, vm;
  for (double s : {0.0, 0.013, 0.1, 0.377}) {
    const double t = t0 + s;
    bal.state_at(t, qt, vt);
    const Momentum p = momentum(m, qt, vt);
    EXPECT_NEAR((p.com - bal.com_at(t)).norm(), 0.0, 1e-13);
    EXPECT_NEAR(p.linear.x(), M * vc.x(), 1e-13);
    EXPECT_NEAR(p.linear.y(), M * (vc.y() - g * s), 1e-13);
    EXPECT_NEAR(p.angular, p0.angular, 1e-12 * std::abs(p0.angular));
    EXPECT_NEAR(energy(m, qt, vt).total(), E0, 1e-12 * std::abs(E0));
    for (std::size_t j = 0; j < m.joints.size(); ++j) {
      const Joint& jt = m.joints[j];
      EXPECT_LT((world_point(qt, jt.parent, jt.parent_point) - world_point(qt, jt.child, jt.child_point)).norm(), 1e-13);
      EXPECT_NEAR(joint_angle(m, qt, static_cast<int>(j)), joint_angle(m, q, static_cast<int>(j)), 1e-12);
    }
    // Positions are the time integral of the velocities.
    const double h = 1e-5;
    bal.state_at(t + h, qp, vp);
    bal.state_at(t - h, qm, vm);
    EXPECT_LT(((qp - qm) / (2 * h) - vt).cwiseAbs().maxCoeff(), 1e-7);
    // ... and the velocities of the accelerations of a rigid body under gravity alone.
    for (int b = 0; b < nb; ++b) {
      const Vec2 accel = Vec2(0.0, -g) - omega * omega * (body_com(qt, b) - p.com);
      EXPECT_LT((((vp - vm) / (2 * h)).segment<2>(3 * b) - accel).norm(), 1e-5 * accel.norm());
      EXPECT_NEAR(vp[3 * b + 2], omega, 1e-12 * std::abs(omega));
    }
  }
}

// A non-rigid state: the ballistic is the rigid body with the same CoM motion and angular
// momentum (omega = L / I), so L about the CoM is preserved.
TEST(Flight, BallisticSpinOfANonRigidStateKeepsTheAngularMomentum) {
  const Model m = model_from(test::prototype_document());
  const int nb = static_cast<int>(m.bodies.size());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::VectorXd v(3 * nb);
  for (int i = 0; i < v.size(); ++i) v[i] = 2 * U(rng);
  const Momentum p0 = momentum(m, m.initial_q, v);
  const Ballistic bal = make_ballistic(m, 0.0, m.initial_q, v);
  double I = 0;
  for (int b = 0; b < nb; ++b) I += m.bodies[b].inertia + m.bodies[b].mass * (body_com(m.initial_q, b) - p0.com).squaredNorm();
  EXPECT_NEAR(bal.omega, p0.angular / I, 1e-12 * std::abs(p0.angular / I));
  Eigen::VectorXd qt, vt;
  bal.state_at(0.2, qt, vt);
  EXPECT_NEAR(momentum(m, qt, vt).angular, p0.angular, 1e-12 * std::abs(p0.angular));
  EXPECT_NEAR(momentum(m, qt, vt).com_velocity.x(), p0.com_velocity.x(), 1e-13);
}

}  // namespace
}  // namespace jumpsim
