// The Dormand-Prince integrator on closed-form cases: accuracy against the exact solution,
// its interpolant between the steps, the roots it locates (time, direction, order within a
// step), the stop time, a right-hand side that fails, and its counters.
#include "core/explicit_rk.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace jumpsim {
namespace {

// y = (x, v) with x'' = -x: x = cos t, v = -sin t from (1, 0).
int oscillator(double, const double* y, double* ydot, void*) {
  ydot[0] = y[1];
  ydot[1] = -y[0];
  return 0;
}

// Root functions of the oscillator: x (falls through zero at pi/2, rises at 3 pi/2) and
// x - level (level = 0.5 unless user points to another: falls at acos(level)).
int oscillator_roots(double, const double* y, double* g, void* user) {
  g[0] = y[0];
  g[1] = y[0] - (user ? *static_cast<const double*>(user) : 0.5);
  return 0;
}

// The integrator from (1, 0) at t = 0; rhs and max_step other than the oscillator's for the
// tests that need them.
struct Oscillator {
  DormandPrince rk;
  std::vector<double> y{1.0, 0.0};
  explicit Oscillator(double atol, int roots = 0, double* level = nullptr, RkRhs rhs = oscillator, double max_step = 0) {
    rk.resize(2, 2);
    rk.set_functions(rhs, oscillator_roots, level);
    const double a[2] = {atol, atol};
    rk.set_tolerances(0.0, a, max_step);
    rk.set_root_count(roots);
    rk.reinit(0.0, y.data());
  }
  RkFlag run_to(double t_stop, double& t) {
    RkFlag flag;
    do flag = rk.advance(t_stop, t, y.data());
    while (flag == RkFlag::step);
    return flag;
  }
};

TEST(DormandPrince, ReachesTheExactSolutionToItsTolerance) {
  for (double atol : {1e-6, 1e-9, 1e-12}) {
    Oscillator o(atol);
    double t = 0;
    ASSERT_EQ(o.run_to(10.0, t), RkFlag::stop);
    EXPECT_EQ(t, 10.0) << "the stop time is reached exactly, not stepped past";
    // Ten periods' worth of local errors below atol each: the global error a few hundred atol.
    EXPECT_NEAR(o.y[0], std::cos(10.0), 300 * atol) << atol;
    EXPECT_NEAR(o.y[1], -std::sin(10.0), 300 * atol) << atol;
  }
}

TEST(DormandPrince, FewerStepsAtLooserTolerancesByTheFifthRoot) {
  Oscillator tight(1e-12), loose(1e-7);
  double t = 0;
  tight.run_to(10.0, t);
  loose.run_to(10.0, t);
  // Steps scale like atol^(-1/5): 1e5 in tolerance is 10x in steps.
  const double ratio = static_cast<double>(tight.rk.steps()) / static_cast<double>(loose.rk.steps());
  EXPECT_GT(ratio, 6.0);
  EXPECT_LT(ratio, 15.0);
}

TEST(DormandPrince, TheInterpolantIsFourthOrderAccurateInsideAStep) {
  Oscillator o(1e-10);
  double t = 0;
  double worst = 0;
  for (int i = 0; i < 20 && o.rk.advance(10.0, t, o.y.data()) == RkFlag::step; ++i) {
    const double a = o.rk.step_start(), b = o.rk.step_end();
    for (double theta : {0.1, 0.37, 0.5, 0.81}) {
      const double tau = a + theta * (b - a);
      double y[2];
      o.rk.interpolate(tau, y);
      worst = std::max({worst, std::abs(y[0] - std::cos(tau)), std::abs(y[1] + std::sin(tau))});
    }
    double end[2];
    o.rk.interpolate(b, end);
    EXPECT_EQ(end[0], o.y[0]) << "at the step's end the interpolant is the step's state";
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(DormandPrince, LocatesTheEarliestDecreasingRootFirstThenTheNext) {
  Oscillator o(1e-10, 2);
  double t = 0;
  ASSERT_EQ(o.run_to(10.0, t), RkFlag::root);
  EXPECT_NEAR(t, M_PI / 3, 1e-9);  // x = 0.5
  EXPECT_EQ(o.rk.roots()[0], 0);
  EXPECT_EQ(o.rk.roots()[1], -1);
  EXPECT_NEAR(o.y[0], 0.5, 1e-9);
  ASSERT_EQ(o.run_to(10.0, t), RkFlag::root);
  EXPECT_NEAR(t, M_PI / 2, 1e-9);  // x = 0, falling
  EXPECT_EQ(o.rk.roots()[0], -1);
  EXPECT_EQ(o.rk.roots()[1], 0);
  // x rises through zero at 3 pi/2 and 0.5 at 5 pi/3: not roots. The next falling ones are
  // 2 pi + pi/3 and 2 pi + pi/2.
  ASSERT_EQ(o.run_to(10.0, t), RkFlag::root);
  EXPECT_NEAR(t, 2 * M_PI + M_PI / 3, 1e-8);
}

TEST(DormandPrince, TwoRootsInsideOneStepComeInTimeOrder) {
  // x = 0.01 at acos(0.01), 0.01 s before x = 0 at pi/2: in one of the steps of ~0.5 s.
  double level = 0.01;
  Oscillator o(1e-3, 2, &level);
  double t = 0;
  ASSERT_EQ(o.run_to(10.0, t), RkFlag::root);
  const double step_end = o.rk.step_end();
  EXPECT_NEAR(t, std::acos(level), 1e-3);
  EXPECT_EQ(o.rk.roots()[1], -1);
  EXPECT_EQ(o.rk.roots()[0], 0);
  ASSERT_GT(o.rk.last_step(), 0.1);
  ASSERT_EQ(o.run_to(10.0, t), RkFlag::root);
  EXPECT_NEAR(t, M_PI / 2, 1e-3);
  EXPECT_EQ(o.rk.step_end(), step_end) << "the second root is in the same step: no new step was taken";
  EXPECT_EQ(o.rk.roots()[0], -1);
}

TEST(DormandPrince, ARootAtTheStopTimeIsFoundBeforeTheStop) {
  Oscillator o(1e-10, 1);
  double t = 0;
  EXPECT_EQ(o.run_to(M_PI / 2 + 1e-6, t), RkFlag::root);
  EXPECT_NEAR(t, M_PI / 2, 1e-9);
  EXPECT_EQ(o.run_to(M_PI / 2 + 1e-6, t), RkFlag::stop);
  EXPECT_EQ(t, M_PI / 2 + 1e-6);
}

// The right-hand side fails beyond x < 0.2: steps that cross it are retried smaller until the
// step cannot shrink any further, and the run fails with a message.
int fails_below(double, const double* y, double* ydot, void*) {
  if (y[0] < 0.2) return 1;
  ydot[0] = y[1];
  ydot[1] = -y[0];
  return 0;
}

TEST(DormandPrince, ARightHandSideThatFailsEndsWithAMessage) {
  Oscillator o(1e-9, 0, nullptr, fails_below);
  double t = 0;
  EXPECT_EQ(o.run_to(10.0, t), RkFlag::failure);
  EXPECT_NE(o.rk.message().find("no step size meets the tolerances"), std::string::npos) << o.rk.message();
  EXPECT_NE(o.rk.message().find("the right-hand side failing"), std::string::npos) << o.rk.message();
  EXPECT_GT(o.y[0], 0.2) << "the state stays where the right-hand side holds";
  EXPECT_NEAR(o.rk.step_end(), std::acos(0.2), 1e-3);
}

TEST(DormandPrince, CountsItsStepsAndRightHandSides) {
  Oscillator o(1e-9);
  double t = 0;
  o.run_to(1.0, t);
  // First same as last: six new right-hand sides a step, plus the start and the first step's
  // estimate; more only for rejected steps.
  EXPECT_GE(o.rk.rhs_evaluations(), 6 * o.rk.steps() + 2);
  EXPECT_LE(o.rk.rhs_evaluations(), 6 * o.rk.steps() + 2 + 6 * 3);
  o.rk.reinit(0.0, o.y.data());
  EXPECT_EQ(o.rk.steps(), 0);
  EXPECT_EQ(o.rk.rhs_evaluations(), 0);
}

TEST(DormandPrince, MaxStepBoundsEveryStep) {
  Oscillator o(1e-6, 0, nullptr, oscillator, 0.01);
  double t = 0;
  while (o.rk.advance(1.0, t, o.y.data()) == RkFlag::step) EXPECT_LE(o.rk.last_step(), 0.01 * (1 + 1e-12));
  EXPECT_GE(o.rk.steps(), 100);
}

}  // namespace
}  // namespace jumpsim
