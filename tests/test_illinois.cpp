// The root search of every event (core/illinois.hpp): brackets to the tolerance, returns the
// upper end (at or below zero), and does not waste trials when a trial hits zero exactly.
#include "core/illinois.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace jumpsim {
namespace {

struct Counted {
  double (*g)(double);
  int calls = 0;
  double operator()(double t) {
    ++calls;
    return g(t);
  }
};

double falling_cubic(double t) { return 0.3 - t * t * t - 0.2 * t; }  // root near 0.5606
double falling_line(double t) { return 0.5 - t; }                     // root exactly 0.5

// The bracket [returned - tolerance, returned] holds the root: g at or below zero at the
// returned time, above it a tolerance earlier.
void expect_bracketed(double (*g)(double), double t, double tolerance) {
  EXPECT_LE(g(t), 0.0) << t;
  EXPECT_GT(g(t - tolerance), 0.0) << t;
}

TEST(Illinois, BracketsARootOfACurvedFunctionToTheTolerance) {
  for (double tolerance : {1e-6, 1e-12, 1e-15}) {
    Counted g{falling_cubic};
    const double t = illinois(g, 0.0, falling_cubic(0.0), 1.0, falling_cubic(1.0), tolerance);
    expect_bracketed(falling_cubic, t, tolerance);
    EXPECT_LE(g.calls, 12) << tolerance;  // superlinear: bisection would take 20 to 50
  }
}

// The secant of a line lands on its root exactly (g = 0 there). Plain Illinois then has g = 0
// at the upper end for ever, every secant lands on that end, and only bisection narrows the
// bracket: 50 trials. Half a tolerance off that end closes it on the next trial.
TEST(Illinois, AnExactZeroClosesTheBracketOnTheNextTrial) {
  const double tolerance = 1e-15;
  Counted g{falling_line};
  const double t = illinois(g, 0.0, 0.5, 1.0, -0.5, tolerance);
  EXPECT_EQ(t, 0.5);
  EXPECT_LE(g.calls, 2);
}

TEST(Illinois, AZeroAtTheUpperEndIsReturnedAfterOneTrial) {
  const double tolerance = 1e-15;
  Counted g{falling_line};
  const double t = illinois(g, 0.0, 0.5, 0.5, 0.0, tolerance);
  EXPECT_EQ(t, 0.5);
  EXPECT_EQ(g.calls, 1);
}

TEST(Illinois, ABracketAlreadyWithinTheToleranceIsNotSearched) {
  Counted g{falling_line};
  EXPECT_EQ(illinois(g, 0.5 - 1e-16, 1e-16, 0.5, 0.0, 1e-15), 0.5);
  EXPECT_EQ(g.calls, 0);
}

}  // namespace
}  // namespace jumpsim
