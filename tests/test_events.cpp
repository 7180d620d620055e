// The guards' arming (core/events): a distance guard released by a reset is disarmed, d +
// kPenetration, until its point has risen kArmDistance clear; arming happens at step ends
// (arm_risen_guards), never by a root search, and never turns an armed guard back.
#include "core/events.hpp"
#include "core/kinematics.hpp"
#include "core/mode.hpp"
#include "core/workspace.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::model_from;

// test::box_document() turned by theta (counter-clockwise) about its foot, which stays where it is.
Eigen::VectorXd tilted(const Model& m, double theta) {
  Eigen::VectorXd q = m.initial_q;
  const Vec2 foot = world_point(q, 0, m.foot.point.local);
  q[2] = theta;
  q.head<2>() = foot - rotate(theta, m.foot.point.local);
  return q;
}

// Its contacts are the corners: 0 bottom left, 1 bottom right (the foot is 2 cm right of the
// centre, on the bottom edge), 2 top right, 3 top left.
struct Box {
  Box() : m(model_from(test::box_document())), ws(m), gt(guard_table(m)), g(gt.count), rates(gt.count) {
    ws.set_mode(initial_mode(m));
  }
  double height(const Eigen::VectorXd& q, int contact) const {
    return world_point(q, m.contacts[contact].body, m.contacts[contact].local).y();
  }
  const double* guards(const Eigen::VectorXd& q, const Eigen::VectorXd& v = Eigen::VectorXd::Zero(3)) {
    evaluate_guards(ws, h, 0.0, q, v, g.data(), nullptr, rates.data());
    return g.data();
  }
  int contact(int k) const { return gt.contact0 + k; }
  Model m;
  Workspace ws;
  GuardTable gt;
  HybridState h;
  std::vector<double> g, rates;
};

TEST(Events, AGuardOnTheGroundIsDisarmedAndPositive) {
  Box box;
  ASSERT_EQ(box.m.contacts.size(), 4u);
  const Eigen::VectorXd q = box.m.initial_q;
  rearm_guards(box.ws, box.h, q);
  EXPECT_FALSE(box.h.armed[box.contact(0)]);
  EXPECT_FALSE(box.h.armed[box.contact(1)]);
  EXPECT_TRUE(box.h.armed[box.contact(2)]);  // the top corners are 10 cm up
  const double* g = box.guards(q);
  // Bottom corners at zero height: strictly positive, so no touchdown fires at once.
  EXPECT_NEAR(g[box.contact(0)], kPenetration, 1e-15);
  EXPECT_NEAR(g[box.contact(1)], kPenetration, 1e-15);
  // Armed: the height itself.
  EXPECT_NEAR(g[box.contact(2)], box.height(q, 2), 1e-15);
  EXPECT_NEAR(g[box.contact(2)], 0.1, 1e-12);
}

TEST(Events, ADisarmedGuardFiresOnlyBelowThePenetrationDepth) {
  Box box;
  rearm_guards(box.ws, box.h, box.m.initial_q);
  // Turning counter-clockwise about the foot sinks the bottom left corner, 12 cm from it.
  for (double depth : {0.5 * kPenetration, 2 * kPenetration}) {
    const Eigen::VectorXd q = tilted(box.m, depth / 0.12);
    ASSERT_NEAR(box.height(q, 0), -depth, 1e-12);
    const double g = box.guards(q)[box.contact(0)];
    EXPECT_NEAR(g, kPenetration - depth, 1e-12);
    EXPECT_EQ(g > 0, depth < kPenetration);
  }
}

TEST(Events, AGuardArmsOnceItsPointHasRisenClear) {
  Box box;
  rearm_guards(box.ws, box.h, box.m.initial_q);
  // The bottom right corner, 8 cm right of the foot, rises by 0.08 theta.
  const Eigen::VectorXd low = tilted(box.m, 0.5 * kArmDistance / 0.08), high = tilted(box.m, 1.5 * kArmDistance / 0.08);
  arm_risen_guards(box.h, box.guards(low));
  EXPECT_FALSE(box.h.armed[box.contact(1)]) << "armed at " << box.height(low, 1) << " m";
  EXPECT_NEAR(box.guards(low)[box.contact(1)], box.height(low, 1) + kPenetration, 1e-15);
  arm_risen_guards(box.h, box.guards(high));
  EXPECT_TRUE(box.h.armed[box.contact(1)]) << "not armed at " << box.height(high, 1) << " m";
  EXPECT_NEAR(box.guards(high)[box.contact(1)], box.height(high, 1), 1e-15);
  EXPECT_FALSE(box.h.armed[box.contact(0)]);  // the left corner went down, not up
}

TEST(Events, ArmingNeverDisarmsOnlyAResetDoes) {
  Box box;
  const Eigen::VectorXd high = tilted(box.m, 1.5 * kArmDistance / 0.08);
  rearm_guards(box.ws, box.h, high);
  ASSERT_TRUE(box.h.armed[box.contact(1)]);
  // Back down to the ground: an armed guard stays armed, so the touchdown is found at d = 0.
  const Eigen::VectorXd q = box.m.initial_q;
  arm_risen_guards(box.h, box.guards(q));
  EXPECT_TRUE(box.h.armed[box.contact(1)]);
  EXPECT_NEAR(box.guards(q)[box.contact(1)], box.height(q, 1), 1e-15);
  rearm_guards(box.ws, box.h, q);  // what follows a reset
  EXPECT_FALSE(box.h.armed[box.contact(1)]);
}

// At a step's end the guards reuse the forces of the step's own right-hand side, unless a
// guard computed from them is within kStepForceMargin of zero: then they solve for the forces
// at the state itself.
TEST(Events, GuardsUseTheStepsForcesOnlyWhenTheyAreClearOfZero) {
  Box box;
  const Eigen::VectorXd q = box.m.initial_q;
  rearm_guards(box.ws, box.h, q);
  const double* at_q = box.guards(q);
  const std::vector<double> exact(at_q, at_q + box.gt.count);
  const Eigen::VectorXd forces = box.ws.lambda;
  const int normal = box.ws.layout.foot_row + 1;
  ASSERT_TRUE(box.ws.mode.foot_pinned);
  ASSERT_GT(forces[normal], 100 * kStepForceMargin) << "the box must stand on its foot";

  Eigen::VectorXd nearby = forces;
  nearby[normal] += 1e-6;
  evaluate_guards(box.ws, box.h, 0.0, q, Eigen::VectorXd::Zero(3), box.g.data(), &nearby);
  EXPECT_EQ(box.g[box.gt.foot], nearby[normal]) << "forces clear of zero are used as they are";
  EXPECT_NE(box.g[box.gt.foot], exact[box.gt.foot]);

  Eigen::VectorXd near_zero = forces;
  near_zero[normal] = 0.5 * kStepForceMargin;
  evaluate_guards(box.ws, box.h, 0.0, q, Eigen::VectorXd::Zero(3), box.g.data(), &near_zero);
  for (int g = 0; g < box.gt.count; ++g) EXPECT_EQ(box.g[g], exact[g]) << "guard " << g << ": a guard near zero is solved for";
}

// The root functions of a phase (list_root_slots): one for the heights of the contacts off
// the ground, one for the normal forces of those on it, one for the slip margins, each the
// lowest of its guards; the foot has its own. After them, the closest approach of every slot
// of distances: minus the rate of its lowest distance.
TEST(Events, GuardsOfOneKindShareOneRootFunction) {
  Box box;
  const Eigen::VectorXd q = tilted(box.m, 0.01);  // the bottom left corner 1.2 mm down, the right one up
  rearm_guards(box.ws, box.h, q);
  RootSlots slots;
  list_root_slots(box.ws, box.h, slots);
  auto members = [&](int s) {
    return std::vector<int>(slots.members.begin() + slots.begin[s], slots.members.begin() + slots.begin[s + 1]);
  };
  // No EPJ, no stops, no apex on the ground.
  ASSERT_EQ(slots.guard_slots(), 3);
  ASSERT_EQ(slots.count(), 4);
  EXPECT_EQ(members(0), (std::vector<int>{box.contact(0), box.contact(1), box.contact(2), box.contact(3)}));
  EXPECT_EQ(members(1), std::vector<int>{box.gt.foot});
  EXPECT_EQ(members(2), (std::vector<int>{box.gt.slip_forward, box.gt.slip_backward}));
  EXPECT_EQ(slots.approach, std::vector<int>{0});  // the heights; the foot is pinned
  std::vector<double> out(slots.count());
  // Turning clockwise about the foot at 2 rad/s: the bottom left corner, 8 cm left of the
  // foot, rises at 0.16 m/s (its height rate is omega times its arm's x).
  const double omega = -2.0;
  Eigen::VectorXd v(3);
  const Vec2 arm = q.head<2>() - world_point(q, 0, box.m.foot.point.local);
  v << omega * perp(arm).x(), omega * perp(arm).y(), omega;
  box.h.armed[box.contact(0)] = 1;  // the corner below the ground is watched once armed
  const double* g = box.guards(q, v);
  gather_root_slots(slots, g, box.rates.data(), box.h.armed.data(), out.data());
  EXPECT_EQ(out[0], std::min({g[box.contact(0)], g[box.contact(1)], g[box.contact(2)], g[box.contact(3)]}));
  EXPECT_EQ(out[0], g[box.contact(0)]);  // the corner that went down
  EXPECT_EQ(out[1], g[box.gt.foot]);
  EXPECT_EQ(out[2], std::min(g[box.gt.slip_forward], g[box.gt.slip_backward]));
  const Vec2 corner_arm = world_point(q, 0, box.m.contacts[0].local) - q.head<2>();
  EXPECT_NEAR(box.rates[box.contact(0)], v[1] + omega * corner_arm.x(), 1e-15);
  EXPECT_EQ(out[3], -box.rates[box.contact(0)]);  // minus the lowest corner's rate
  EXPECT_LT(out[3], 0.0);  // rising: past its closest approach

  Mode on_corner = box.ws.mode;
  on_corner.contact_active[0] = 1;
  box.ws.set_mode(on_corner);
  list_root_slots(box.ws, box.h, slots);
  ASSERT_EQ(slots.guard_slots(), 4);
  EXPECT_EQ(members(0), (std::vector<int>{box.contact(1), box.contact(2), box.contact(3)}));
  EXPECT_EQ(members(1), std::vector<int>{box.contact(0)});  // its normal force
  EXPECT_EQ(slots.approach, std::vector<int>{0});

  Mode flying = box.ws.mode;
  flying.contact_active[0] = 0;
  flying.foot_pinned = false;
  box.ws.set_mode(flying);
  box.h.airborne = true;
  list_root_slots(box.ws, box.h, slots);
  ASSERT_EQ(slots.guard_slots(), 3);  // no slips in the air, and the apex
  EXPECT_EQ(members(0).size(), 4u);
  EXPECT_EQ(members(1), std::vector<int>{box.gt.foot});
  EXPECT_EQ(members(2), std::vector<int>{box.gt.apex});
  EXPECT_EQ(slots.approach, (std::vector<int>{0, 1}));  // the corners and the foot
}

// A distance a reset has just released (disarmed: not yet kArmDistance clear) has no closest
// approach: its rate is zero to rounding there, and minus that rate, of either sign, would make
// a spurious minimum at the reset. Its slot is kApproachOff (negative, as for a distance that
// moves away) until the distance is armed, and minus its rate from then on.
TEST(Events, ADisarmedLowestDistanceHasNoClosestApproach) {
  Box box;
  const Eigen::VectorXd q = box.m.initial_q;  // the bottom corners at zero height: disarmed
  rearm_guards(box.ws, box.h, q);
  RootSlots slots;
  list_root_slots(box.ws, box.h, slots);
  ASSERT_EQ(slots.approach, std::vector<int>{0});  // the heights
  std::vector<double> out(slots.count());
  const int approach = slots.guard_slots();
  for (double omega : {-1e-17, 0.0, 1e-17, -2.0}) {  // rounding either way, then rising fast
    Eigen::VectorXd v(3);
    const Vec2 arm = q.head<2>() - world_point(q, 0, box.m.foot.point.local);
    v << omega * perp(arm).x(), omega * perp(arm).y(), omega;
    const double* g = box.guards(q, v);
    const int lowest = lowest_member(slots, 0, g);
    ASSERT_FALSE(box.h.armed[lowest]);
    gather_root_slots(slots, g, box.rates.data(), box.h.armed.data(), out.data());
    EXPECT_EQ(out[approach], kApproachOff) << "omega " << omega;
    box.h.armed[lowest] = 1;  // armed (its guard is then the height itself)
    g = box.guards(q, v);
    const int lowest_armed = lowest_member(slots, 0, g);
    gather_root_slots(slots, g, box.rates.data(), box.h.armed.data(), out.data());
    if (box.h.armed[lowest_armed]) EXPECT_EQ(out[approach], -box.rates[lowest_armed]) << "omega " << omega;
    else EXPECT_EQ(out[approach], kApproachOff);
    rearm_guards(box.ws, box.h, q);
  }
}

// The prototype at its start (the nose on the ground, the EPJ shut, the foot pinned): six root
// functions for its 20 guards, none of which can be zero there, and the closest approaches
// of its two slots of distances.
TEST(Events, ThePrototypesStanceHasSixRootFunctions) {
  const Model m = model_from(test::prototype_document());
  Workspace ws(m);
  HybridState h;
  rearm_guards(ws, h, m.initial_q);
  const GuardTable gt = guard_table(m);
  ASSERT_EQ(gt.count, 20);  // the EPJ, 13 contacts (3 on the rear frame's arm), 2 stops, foot, 2 slips, apex
  RootSlots slots;
  list_root_slots(ws, h, slots);
  ASSERT_EQ(slots.guard_slots(), 6);  // EPJ trigger, heights, the nose's force, free stops, foot, slips
  EXPECT_EQ(slots.approach, (std::vector<int>{1, 3}));  // closest approaches: the heights, the free stops
  EXPECT_EQ(slots.members[slots.begin[0]], gt.epj);
  EXPECT_EQ(slots.begin[2] - slots.begin[1], static_cast<int>(m.contacts.size()) - 1);
  EXPECT_EQ(slots.begin[3] - slots.begin[2], 1);
  // The free stops but the EPJ's opening stop, which cannot be reached while the EPJ is shut.
  ASSERT_EQ(m.stops.size(), 2u);
  EXPECT_EQ(slots.begin[4] - slots.begin[3], 1);
  EXPECT_EQ(m.stops[slots.members[slots.begin[3]] - gt.stop0].name, "leg_extension");
  std::vector<double> g(gt.count), rates(gt.count), out(slots.count());
  evaluate_guards(ws, h, 0.0, m.initial_q, Eigen::VectorXd::Zero(ws.n), g.data(), nullptr, rates.data());
  gather_root_slots(slots, g.data(), rates.data(), h.armed.data(), out.data());
  for (int s = 0; s < slots.guard_slots(); ++s) EXPECT_NE(out[s], 0.0) << "slot " << s;
}

// A grouped root function fires every guard of its group at or below zero, and only those;
// a single one fires its guard whatever the values.
TEST(Events, AGroupFiresEveryContactThatReachedTheGround) {
  Box box;
  rearm_guards(box.ws, box.h, box.m.initial_q);
  RootSlots slots;
  list_root_slots(box.ws, box.h, slots);
  ASSERT_TRUE(slots.grouped(0));
  std::vector<double> g(box.gt.count, 1.0);
  std::vector<std::uint8_t> fired(box.gt.count, 1);
  std::vector<int> roots(slots.count(), 0);
  roots[0] = -1;
  g[box.contact(0)] = -1e-13;
  g[box.contact(1)] = 0.0;
  g[box.contact(2)] = 1e-9;
  g[box.contact(3)] = 0.1;
  fired_guards(slots, roots.data(), g.data(), fired);
  for (int k = 0; k < box.gt.count; ++k)
    EXPECT_EQ(fired[k], k == box.contact(0) || k == box.contact(1)) << "guard " << k;

  g[box.contact(0)] = 2e-16;  // rounding put the lowest just above zero: it is the one that crossed
  g[box.contact(1)] = 3e-16;
  fired_guards(slots, roots.data(), g.data(), fired);
  for (int k = 0; k < box.gt.count; ++k) EXPECT_EQ(fired[k], k == box.contact(0)) << "guard " << k;

  roots.assign(slots.count(), 0);
  roots[1] = -1;  // the foot's normal force
  fired_guards(slots, roots.data(), g.data(), fired);
  for (int k = 0; k < box.gt.count; ++k) EXPECT_EQ(fired[k], k == box.gt.foot) << "guard " << k;
}

}  // namespace
}  // namespace jumpsim
