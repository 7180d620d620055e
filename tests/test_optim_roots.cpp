// Zero crossings of closed-form functions (optim/roots): several roots, a touch, a jump, no
// root, failed points, exceptions, the bracket kept, thread independence, efficiency.
#include "optim/nlopt_checked.hpp"
#include "optim/roots.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace jumpsim::optim {
namespace {

using F = std::function<double(double)>;

PointFn point_of(F f) {
  return [f](double x) {
    Sample s;
    s.x = x;
    s.f = f(x);
    if (!s.ok()) s.status = "slip", s.message = "failed";
    return s;
  };
}
BatchFn batch_of(F f) {
  return [f](const std::vector<double>& xs) {
    std::vector<Sample> out;
    for (double x : xs) out.push_back(point_of(f)(x));
    return out;
  };
}
RootReport roots(F f, double lo, double hi, int scan, double xtol = 1e-9, int threads = 1) {
  RootSettings s;
  s.lo = lo, s.hi = hi, s.scan = scan, s.xtol_abs = xtol, s.threads = threads;
  return find_roots(s, batch_of(f), point_of(f));
}

TEST(OptimRoots, ThreeCrossingsInIncreasingOrder) {
  const RootReport r = roots([](double x) { return (x - 1.1) * (x - 2.3) * (x - 3.7); }, 0, 5, 11);
  ASSERT_EQ(r.roots.size(), 3u);
  const double expected[] = {1.1, 2.3, 3.7};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.roots[i].kind, RootKind::crossing);
    EXPECT_NEAR(r.roots[i].value, expected[i], 1e-8);
    EXPECT_LE(r.roots[i].bracket_lo, r.roots[i].value);
    EXPECT_GE(r.roots[i].bracket_hi, r.roots[i].value);
    EXPECT_GT(r.roots[i].simulations, 0);
    EXPECT_LE(std::abs(r.roots[i].output), 1e-7);
  }
  EXPECT_TRUE(r.message.empty());
  EXPECT_EQ(r.scan.size(), 11u);
  long spent = 11;
  for (const Root& root : r.roots) spent += root.simulations;
  EXPECT_EQ(r.simulations, spent);
}

TEST(OptimRoots, ThreeRootsInsideOneScanBracketGiveTrueRoots) {
  // One scan bracket [1, 2] holds three roots: whatever the refinement reports is a root
  // (an odd number of them), never a point between them.
  const auto f = [](double x) { return (x - 1.2) * (x - 1.5) * (x - 1.8); };
  const RootReport r = roots(f, 0, 3, 4, 1e-10);
  ASSERT_FALSE(r.roots.empty());
  EXPECT_EQ(r.roots.size() % 2, 1u);
  for (const Root& root : r.roots) {
    EXPECT_EQ(root.kind, RootKind::crossing);
    EXPECT_NEAR(f(root.value), 0, 1e-9);
    EXPECT_GE(root.value, 1.0);
    EXPECT_LE(root.value, 2.0);
  }
}

TEST(OptimRoots, TouchIsReportedAsTouch) {
  const RootReport r = roots([](double x) { return (x - 2.5) * (x - 2.5); }, 0, 4, 10);
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_EQ(r.roots[0].kind, RootKind::touch);
  EXPECT_NEAR(r.roots[0].value, 2.5, 1e-4);
  EXPECT_LE(std::abs(r.roots[0].output), 1e-9);
}

TEST(OptimRoots, NarrowDipBetweenScanPointsGivesTwoCrossings) {
  // f dips below zero between two scan points: a touch candidate that turns out to cross twice.
  const RootReport r = roots([](double x) { return (x - 2.5) * (x - 2.5) - 1e-4; }, 0, 4, 10);
  ASSERT_EQ(r.roots.size(), 2u);
  EXPECT_EQ(r.roots[0].kind, RootKind::crossing);
  EXPECT_EQ(r.roots[1].kind, RootKind::crossing);
  EXPECT_NEAR(r.roots[0].value, 2.49, 1e-7);
  EXPECT_NEAR(r.roots[1].value, 2.51, 1e-7);
}

TEST(OptimRoots, NearMissIsNoRoot) {
  const RootReport r = roots([](double x) { return (x - 2.5) * (x - 2.5) + 0.01; }, 0, 4, 10);
  EXPECT_TRUE(r.roots.empty());
  EXPECT_NE(r.message.find("no zero crossing"), std::string::npos);
}

TEST(OptimRoots, JumpIsADiscontinuityNotARoot) {
  // The sign changes by a jump at 2.2 (a new sequence of events), plus a true crossing at 4.
  const F f = [](double x) { return x < 2.2 ? -0.5 + 0.05 * x : 0.3 - 0.1 * (x - 1); };
  const RootReport r = roots(f, 0, 5, 12, 1e-8);
  ASSERT_EQ(r.roots.size(), 2u);
  EXPECT_EQ(r.roots[0].kind, RootKind::discontinuity);
  EXPECT_NEAR(r.roots[0].value, 2.2, 1e-7);
  EXPECT_LE(r.roots[0].refined_hi - r.roots[0].refined_lo, 1e-8);
  EXPECT_LE(r.roots[0].refined_lo, 2.2);
  EXPECT_GE(r.roots[0].refined_hi, 2.2);
  EXPECT_TRUE(std::isnan(r.roots[0].output));
  EXPECT_NE(r.roots[0].message.find("jumps"), std::string::npos);
  EXPECT_EQ(r.roots[1].kind, RootKind::crossing);
  EXPECT_NEAR(r.roots[1].value, 4.0, 1e-7);
}

TEST(OptimRoots, OnlyAJumpMeansNoCrossing) {
  const RootReport r = roots([](double x) { return x < 1.234 ? -1.0 : 1.0 + x; }, 0, 3, 7, 1e-6);
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_EQ(r.roots[0].kind, RootKind::discontinuity);
  EXPECT_NEAR(r.roots[0].value, 1.234, 1e-6);
  EXPECT_NE(r.message.find("no zero crossing"), std::string::npos);
  EXPECT_NE(r.message.find("discontinuities"), std::string::npos);
}

TEST(OptimRoots, NoRootSaysSo) {
  const RootReport r = roots([](double x) { return 1 + x * x; }, -2, 2, 9);
  EXPECT_TRUE(r.roots.empty());
  EXPECT_EQ(r.simulations, 9);
  EXPECT_EQ(r.message, "no zero crossing in [-2, 2]");
}

TEST(OptimRoots, ExactZeroOnAScanPoint) {
  const RootReport r = roots([](double x) { return x - 1; }, 0, 2, 3);
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_EQ(r.roots[0].value, 1.0);
  EXPECT_EQ(r.roots[0].kind, RootKind::crossing);
  EXPECT_EQ(r.roots[0].simulations, 0);
}

TEST(OptimRoots, FailedScanPointsAreReportedAndBracketedAcross) {
  // f fails on [1.4, 1.9]; the sign change from 1.25 to 2.0 spans the failed points.
  const F f = [](double x) { return x > 1.4 && x < 1.9 ? NAN : x - 1.95; };
  const RootReport r = roots(f, 0, 3, 13, 1e-9);
  EXPECT_EQ(r.failed_scan_points, 2);
  int failed = 0;
  for (const Sample& s : r.scan)
    if (!s.ok()) {
      ++failed;
      EXPECT_EQ(s.status, "slip");
    }
  EXPECT_EQ(failed, 2);
  EXPECT_NE(r.message.find("2 of 13 scanned points failed"), std::string::npos);
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_NEAR(r.roots[0].value, 1.95, 1e-8);
  EXPECT_EQ(r.roots[0].failed_scan_points, 2);
  EXPECT_NE(r.roots[0].message.find("failed"), std::string::npos);
}

TEST(OptimRoots, RefinementStopsAfterRepeatedFailures) {
  // Everything inside the bracket fails: the refinement gives up and says where the sign change lies.
  const F f = [](double x) { return x > 1.0 && x < 2.0 ? NAN : x - 1.5; };
  RootSettings s;
  s.lo = 1, s.hi = 2, s.scan = 2, s.xtol_abs = 1e-6, s.max_consecutive_failures = 3;
  const RootReport r = find_roots(s, batch_of(f), point_of(f));
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_EQ(r.roots[0].failed_simulations, 3);
  EXPECT_EQ(r.roots[0].simulations, 3);
  EXPECT_NE(r.roots[0].message.find("3 simulations in a row failed"), std::string::npos);
  EXPECT_NE(r.roots[0].message.find("not refined"), std::string::npos);
}

TEST(OptimRoots, AnExceptionBecomesAnErrorNamingThePoint) {
  const PointFn throwing = [](double x) -> Sample {
    if (x > 0.1 && x < 0.9) throw std::runtime_error("boom");
    Sample s;
    s.x = x;
    s.f = x - 0.5;
    return s;
  };
  RootSettings s;
  s.lo = 0, s.hi = 1, s.scan = 2;
  try {
    find_roots(s, batch_of([](double x) { return x - 0.5; }), throwing);
    FAIL() << "no error";
  } catch (const EvaluationError& e) {
    EXPECT_NE(std::string(e.what()).find("evaluating the point 0."), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("boom"), std::string::npos);
  }
}

TEST(OptimRoots, RefinementNeverLeavesItsBracket) {
  std::mutex m;
  double lo_seen = 1e300, hi_seen = -1e300;
  const PointFn watched = [&](double x) {
    {
      std::lock_guard lock(m);
      lo_seen = std::min(lo_seen, x), hi_seen = std::max(hi_seen, x);
    }
    Sample s;
    s.x = x;
    s.f = std::tanh(40 * (x - 0.31)) + 0.2 * x;  // steep, curved
    return s;
  };
  RootSettings s;
  s.xtol_abs = 1e-10;
  Sample a, b;
  a.x = 0.25, a.f = watched(0.25).f, b.x = 0.5, b.f = watched(0.5).f;
  lo_seen = 1e300, hi_seen = -1e300;
  const Refinement r = refine_bracket(s, a, b, watched);
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_GE(lo_seen, 0.25);
  EXPECT_LE(hi_seen, 0.5);
  EXPECT_NEAR(std::tanh(40 * (r.roots[0].value - 0.31)) + 0.2 * r.roots[0].value, 0, 1e-8);
}

TEST(OptimRoots, SameRootsForOneAndTwoThreads) {
  const F f = [](double x) { return std::sin(3 * x) + 0.1 * x; };
  const RootReport one = roots(f, 0, 10, 40, 1e-9, 1), two = roots(f, 0, 10, 40, 1e-9, 2);
  ASSERT_EQ(one.roots.size(), two.roots.size());
  ASSERT_GE(one.roots.size(), 9u);
  for (std::size_t i = 0; i < one.roots.size(); ++i) {
    EXPECT_EQ(one.roots[i].value, two.roots[i].value);
    EXPECT_EQ(one.roots[i].simulations, two.roots[i].simulations);
  }
  EXPECT_EQ(one.simulations, two.simulations);
}

TEST(OptimRoots, SmoothRootTo001InAtMost30Simulations) {
  // The efficiency target on a curve shaped like omega_final(k): a bracket 58 N/m wide
  // (64 scan points over 300..4000) refined to |dk| <= 0.01 N/m.
  const double root = 1469.4886;
  const F f = [&](double k) { return -0.0031 * (k - root) + 2e-7 * (k - root) * (k - root); };
  const RootReport r = roots(f, 300, 4000, 64, 1e-3);
  ASSERT_EQ(r.roots.size(), 1u);
  EXPECT_LE(std::abs(r.roots[0].value - root), 0.01);
  EXPECT_LE(r.roots[0].simulations, 30);
}

TEST(OptimRoots, ScanPointsIncludeBothBounds) {
  const std::vector<double> xs = scan_points(0.1, 0.7, 7);
  ASSERT_EQ(xs.size(), 7u);
  EXPECT_EQ(xs.front(), 0.1);
  EXPECT_EQ(xs.back(), 0.7);
  EXPECT_NEAR(xs[3], 0.4, 1e-15);
}

}  // namespace
}  // namespace jumpsim::optim
