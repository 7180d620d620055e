// Multi-start constrained minimisation (optim/minimize) on closed-form problems: a known
// constrained optimum, multi-start and thread independence, failures, exceptions.
#include "optim/minimize.hpp"
#include "optim/nlopt_checked.hpp"
#include "core/outputs.hpp"

#include <gtest/gtest.h>

#include <atomic>

#include <cmath>
#include <stdexcept>

namespace jumpsim::optim {
namespace {

SearchSpec box(std::vector<std::pair<double, double>> bounds, const char* algorithm, std::uint64_t starts = 1) {
  SearchSpec s;
  for (std::size_t i = 0; i < bounds.size(); ++i) {
    Parameter p;
    p.name = std::string("x").append(std::to_string(i));
    p.param = std::string("/x/").append(std::to_string(i));
    p.lo = bounds[i].first, p.hi = bounds[i].second;
    p.start = 0.5 * (p.lo + p.hi);
    s.parameters.push_back(p);
  }
  s.algorithm = *algorithm_from_name(algorithm);
  s.starts = starts;
  s.seed = 11;
  s.stop.xtol_rel = 1e-8;
  s.stop.maxeval = 2000;
  return s;
}

// min (x - 1)^2 + (y - 2)^2 subject to x + y <= 2: the optimum is (0.5, 1.5), f = 0.5.
Evaluation constrained_paraboloid(const std::vector<double>& x) {
  Evaluation e;
  e.objective = std::pow(x[0] - 1, 2) + std::pow(x[1] - 2, 2);
  e.constraints = {x[0] + x[1] - 2};
  e.outputs = {e.objective};
  return e;
}

TEST(OptimMinimize, FindsTheKnownConstrainedOptimum) {
  for (const char* algorithm : {"LN_COBYLA", "AUGLAG"}) {
    MinimizeSettings ms;
    ms.search = box({{-5, 5}, {-5, 5}}, algorithm);
    if (std::string(algorithm) == "AUGLAG") ms.search.local_algorithm = NLOPT_LN_BOBYQA;
    ms.search.constraint_tol = 1e-10;
    ms.constraints = 1;
    const MinimizeReport r = minimize(ms, constrained_paraboloid);
    ASSERT_EQ(r.best, 0) << algorithm;
    const StartReport& b = r.starts[0];
    EXPECT_TRUE(b.feasible) << algorithm;
    EXPECT_NEAR(b.x[0], 0.5, 1e-4) << algorithm;
    EXPECT_NEAR(b.x[1], 1.5, 1e-4) << algorithm;
    EXPECT_NEAR(b.objective, 0.5, 1e-4) << algorithm;
    EXPECT_GT(b.code, 0) << algorithm << ": " << b.result;
    EXPECT_EQ(r.history.size(), static_cast<std::size_t>(b.evaluations));
  }
}

TEST(OptimMinimize, AStopKeepsTheBestSoFarAndSkipsStartsNotBegun) {
  // The flag is raised during start 0's fifth evaluation (as a signal handler would): start 0
  // ends after it with its best point so far, starts 1 and 2 never begin.
  std::atomic<bool> stop{false};
  std::atomic<int> calls{0};
  MinimizeSettings ms;
  ms.search = box({{-5, 5}, {-5, 5}}, "LN_BOBYQA", 3);
  ms.search.stop.maxeval = 200;
  ms.threads = 1;
  ms.stop = &stop;
  const Problem p = [&](const std::vector<double>& x) {
    if (++calls == 5) stop = true;
    Evaluation e;
    e.objective = (x[0] - 1) * (x[0] - 1) + (x[1] + 2) * (x[1] + 2);
    return e;
  };
  const MinimizeReport r = minimize(ms, p);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(calls.load(), 5);
  ASSERT_EQ(r.starts.size(), 3u);
  EXPECT_EQ(r.starts[0].evaluations, 5);
  EXPECT_EQ(r.starts[0].code, NLOPT_FORCED_STOP);
  EXPECT_NE(r.starts[0].result.find("interrupted"), std::string::npos) << r.starts[0].result;
  double best = HUGE_VAL;
  for (const Record& rec : r.history) best = std::min(best, rec.evaluation.objective);
  EXPECT_EQ(r.starts[0].objective, best);
  for (int k : {1, 2}) {
    EXPECT_EQ(r.starts[k].evaluations, 0);
    EXPECT_EQ(r.starts[k].result, "not run: interrupted");
    EXPECT_TRUE(std::isnan(r.starts[k].objective));
  }
  EXPECT_EQ(r.best, 0);
  EXPECT_EQ(r.evaluations, 5);
}

TEST(OptimMinimize, UnconstrainedOptimumOnABound) {
  MinimizeSettings ms;
  ms.search = box({{2, 3}}, "LN_BOBYQA");
  const MinimizeReport r = minimize(ms, [](const std::vector<double>& x) {
    Evaluation e;
    e.objective = (x[0] - 1) * (x[0] - 1);
    return e;
  });
  EXPECT_NEAR(r.starts[0].x[0], 2.0, 1e-7);
}

// A start (or a restart from the best point) that sits a rounding error inside a bound: NLopt's
// default initial step is 3/4 of the distance to that bound, which collapses Nelder-Mead's
// simplex in that dimension (NLOPT_FAILURE, "simplex that was too small"). It happened on
// the calibration continued from a fit with a parameter converged onto its bound.
TEST(OptimMinimize, AStartARoundingErrorFromABoundStillSearches) {
  for (const char* algorithm : {"LN_NELDERMEAD", "LN_SBPLX", "LN_COBYLA", "LN_BOBYQA"}) {
    for (const double side : {-1.0, 1.0}) {
      MinimizeSettings ms;
      ms.search = box({{0.01, 0.03}, {-1, 1}}, algorithm);
      const double bound = side < 0 ? 0.01 : 0.03;
      ms.search.parameters[0].start = std::nextafter(bound, 0.02);  // one ulp inside
      ms.search.parameters[1].start = 0.5;
      ms.search.restarts = 2;
      // The optimum is on the start's bound in x0 and inside in x1.
      const MinimizeReport r = minimize(ms, [&](const std::vector<double>& x) {
        Evaluation e;
        e.objective = std::abs(x[0] - bound) + (x[1] - 0.25) * (x[1] - 0.25);
        return e;
      });
      const StartReport& b = r.starts[0];
      EXPECT_GT(b.code, 0) << algorithm << " side " << side << ": " << b.result;
      EXPECT_NEAR(b.x[0], bound, 1e-6) << algorithm;
      EXPECT_NEAR(b.x[1], 0.25, 1e-3) << algorithm;
      EXPECT_GT(b.evaluations, 10) << algorithm;
    }
  }
}

// Many local minima; the global one is near x = -0.3.
Evaluation wavy(const std::vector<double>& x) {
  Evaluation e;
  e.objective = std::sin(5 * x[0]) + 0.1 * x[0] * x[0] + 0.5 * x[0] * 0.1;
  return e;
}

TEST(OptimMinimize, MultiStartFindsTheGlobalMinimumAndIsThreadIndependent) {
  MinimizeSettings ms;
  ms.search = box({{-6, 6}}, "LN_BOBYQA", 12);
  ms.threads = 1;
  const MinimizeReport one = minimize(ms, wavy);
  ms.threads = 2;
  const MinimizeReport two = minimize(ms, wavy);
  // The global minimum on [-6, 6] by brute force.
  double best = 1e9, at = 0;
  for (double x = -6; x <= 6; x += 1e-5)
    if (wavy({x}).objective < best) best = wavy({x}).objective, at = x;
  ASSERT_GE(one.best, 0);
  EXPECT_NEAR(one.starts[static_cast<std::size_t>(one.best)].x[0], at, 1e-3);
  EXPECT_NEAR(one.starts[static_cast<std::size_t>(one.best)].objective, best, 1e-8);
  ASSERT_EQ(one.history.size(), two.history.size());
  for (std::size_t i = 0; i < one.history.size(); ++i) {
    EXPECT_EQ(one.history[i].start, two.history[i].start);
    EXPECT_EQ(one.history[i].x, two.history[i].x);
  }
  EXPECT_EQ(one.best, two.best);
  // Different starts really start elsewhere.
  EXPECT_NE(one.starts[1].x0, one.starts[2].x0);
}

TEST(OptimMinimize, StochasticGlobalAlgorithmIsReproducibleAcrossThreads) {
  MinimizeSettings ms;
  ms.search = box({{-6, 6}, {-2, 2}}, "GN_ISRES", 3);
  ms.search.stop.maxeval = 300;
  ms.constraints = 1;
  const Problem p = [](const std::vector<double>& x) {
    Evaluation e = wavy(x);
    e.objective += x[1] * x[1];
    e.constraints = {x[1] - 1};
    return e;
  };
  ms.threads = 1;
  const MinimizeReport one = minimize(ms, p);
  ms.threads = 2;
  const MinimizeReport two = minimize(ms, p);
  ASSERT_EQ(one.history.size(), two.history.size());
  for (std::size_t i = 0; i < one.history.size(); ++i) EXPECT_EQ(one.history[i].x, two.history[i].x);
}

TEST(OptimMinimize, StartPointsAreSeededAndInsideTheBounds) {
  SearchSpec s = box({{0, 1}, {10, 20}}, "LN_BOBYQA");
  s.parameters[0].start = 0.25;
  EXPECT_EQ(start_point(s, 0), (std::vector<double>{0.25, 15}));
  const std::vector<double> a = start_point(s, 3), b = start_point(s, 3);
  EXPECT_EQ(a, b);
  EXPECT_GT(a[0], 0);
  EXPECT_LT(a[0], 1);
  EXPECT_GT(a[1], 10);
  EXPECT_LT(a[1], 20);
  s.seed = 12;
  EXPECT_NE(start_point(s, 3), a);
}

TEST(OptimMinimize, StartSpreadDrawsAroundStartZeroInsideTheBounds) {
  SearchSpec s = box({{0, 1}, {10, 20}}, "LN_BOBYQA");
  s.parameters[0].start = 0.05;  // near the lower bound: the box is clipped there
  s.start_spread = 0.2;
  const std::vector<double> x0 = start_point(s, 0);
  ASSERT_EQ(x0, (std::vector<double>{0.05, 15}));
  double lowest = 1, highest = 0;
  for (std::uint64_t start = 1; start <= 200; ++start) {
    const std::vector<double> x = start_point(s, start);
    EXPECT_GT(x[0], 0);
    EXPECT_LT(x[0], 0.15);  // start +- 0.1 x width, clipped at 0
    EXPECT_GT(x[1], 14);
    EXPECT_LT(x[1], 16);
    lowest = std::min(lowest, x[0]), highest = std::max(highest, x[0]);
  }
  EXPECT_LT(lowest, 0.01);   // the whole clipped box is used
  EXPECT_GT(highest, 0.14);
  EXPECT_EQ(start_point(s, 7), start_point(s, 7));
}

// Rosenbrock's valley in 16 dimensions: Nelder-Mead's simplex collapses on its way down the
// curved valley and stops (xtol) far from the minimum at (1, ..., 1), f = 0.
Evaluation rosenbrock(const std::vector<double>& x) {
  Evaluation e;
  e.objective = 0;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) e.objective += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
  e.outputs = {e.objective};
  return e;
}

TEST(OptimMinimize, RestartsFromTheBestPointGoFurtherAndStopWhenNothingImproves) {
  MinimizeSettings ms;
  ms.search = box(std::vector<std::pair<double, double>>(16, {-2.0, 2.0}), "LN_NELDERMEAD");
  for (Parameter& p : ms.search.parameters) p.start = -1.2;
  ms.search.stop.xtol_rel = 1e-3;
  ms.search.stop.maxeval = 20000;
  const MinimizeReport once = minimize(ms, rosenbrock);
  ms.search.restarts = 50;
  const MinimizeReport restarted = minimize(ms, rosenbrock);
  const StartReport &a = once.starts[0], &b = restarted.starts[0];
  EXPECT_EQ(a.restarts, 0);
  EXPECT_GT(a.objective, 1e-3) << "the single round should stall: the test needs a problem where it does";
  EXPECT_GT(b.restarts, 0);
  EXPECT_LT(b.restarts, 50) << "restarts go on only while they improve";
  EXPECT_LT(b.objective, 1e-3 * a.objective);
  EXPECT_GT(b.evaluations, a.evaluations);
  EXPECT_EQ(restarted.history.size(), static_cast<std::size_t>(b.evaluations));
  for (std::size_t i = 0; i < restarted.history.size(); ++i) ASSERT_EQ(restarted.history[i].index, static_cast<int>(i));
  for (double xi : b.x) EXPECT_NEAR(xi, 1.0, 1e-2);
  RecordProperty("objective_once", format_number(a.objective));
  RecordProperty("objective_restarted", format_number(b.objective));
  RecordProperty("restarts", b.restarts);
}

TEST(OptimMinimize, NoRestartAfterARoundThatRanOutOfEvaluations) {
  MinimizeSettings ms;
  ms.search = box(std::vector<std::pair<double, double>>(8, {-2.0, 2.0}), "LN_NELDERMEAD");
  ms.search.stop.maxeval = 100;
  ms.search.restarts = 5;
  const MinimizeReport r = minimize(ms, rosenbrock);
  EXPECT_EQ(r.starts[0].code, NLOPT_MAXEVAL_REACHED);
  EXPECT_EQ(r.starts[0].restarts, 0);
  EXPECT_EQ(r.starts[0].evaluations, 100);
}

TEST(OptimMinimize, FailedPointsArePenalisedAndAvoided) {
  // The simulation "fails" for x > 0.7 and the objective falls towards it, so the search
  // steps into the failed region and must come back to its edge.
  MinimizeSettings ms;
  ms.search = box({{0, 1}}, "LN_COBYLA");
  ms.search.parameters[0].start = 0.2;
  ms.search.failures.max_consecutive = 50;
  const MinimizeReport r = minimize(ms, [](const std::vector<double>& x) {
    Evaluation e;
    if (x[0] > 0.7) {
      e.ok = false;
      e.status = "slip";
      e.message = "landed before the EPJ relocked";
      return e;
    }
    e.objective = -x[0];
    return e;
  });
  ASSERT_EQ(r.best, 0);
  EXPECT_LE(r.starts[0].x[0], 0.7);
  EXPECT_GE(r.starts[0].x[0], 0.69);
  EXPECT_GT(r.starts[0].failures, 0);
  EXPECT_EQ(r.failures, r.starts[0].failures);
  int failed = 0;
  for (const Record& rec : r.history)
    if (!rec.evaluation.ok) {
      ++failed;
      EXPECT_EQ(rec.evaluation.status, "slip");
    }
  EXPECT_EQ(failed, r.starts[0].failures);
}

TEST(OptimMinimize, RepeatedFailuresForceAStopThatIsReported) {
  MinimizeSettings ms;
  ms.search = box({{0, 1}, {0, 1}}, "LN_COBYLA", 2);
  ms.search.failures.max_consecutive = 4;
  const MinimizeReport r = minimize(ms, [](const std::vector<double>&) {
    Evaluation e;
    e.ok = false;
    e.status = "solver_failure";
    return e;
  });
  EXPECT_EQ(r.best, -1);
  for (const StartReport& s : r.starts) {
    EXPECT_EQ(s.code, NLOPT_FORCED_STOP);
    EXPECT_EQ(s.evaluations, 4);
    EXPECT_NE(s.result.find("forced stop"), std::string::npos) << s.result;
    EXPECT_NE(s.result.find("4 simulations in a row failed (last: solver_failure at x0 = "), std::string::npos) << s.result;
  }
}

TEST(OptimMinimize, NanObjectiveCountsAsAFailure) {
  MinimizeSettings ms;
  ms.search = box({{0, 1}}, "LN_BOBYQA");
  ms.search.failures.max_consecutive = 3;
  const MinimizeReport r = minimize(ms, [](const std::vector<double>&) {
    Evaluation e;
    e.objective = NAN;
    return e;
  });
  EXPECT_EQ(r.starts[0].failures, 3);
  EXPECT_EQ(r.history[0].evaluation.status, "nan_output");
}

TEST(OptimMinimize, AnExceptionInsideTheCallbackNamesTheStartAndPoint) {
  MinimizeSettings ms;
  ms.search = box({{0, 1}}, "LN_BOBYQA", 3);
  ms.threads = 2;
  try {
    minimize(ms, [](const std::vector<double>& x) -> Evaluation {
      if (x[0] != 0.5) throw std::logic_error("bug in the model");
      Evaluation e;
      e.objective = 1;
      return e;
    });
    FAIL() << "no error";
  } catch (const EvaluationError& e) {
    const std::string what = e.what();
    // Start 0 begins at 0.5 (fine) and throws at its second point; start 1 throws at once:
    // the error reported is the first start's.
    EXPECT_NE(what.find("start 0, evaluation 1 at x0 = "), std::string::npos) << what;
    EXPECT_NE(what.find("bug in the model"), std::string::npos);
  }
}

TEST(OptimMinimize, NloptResultCodesInWords) {
  EXPECT_EQ(result_code_name(NLOPT_XTOL_REACHED), "NLOPT_XTOL_REACHED");
  EXPECT_EQ(result_words(NLOPT_MAXEVAL_REACHED), "stopped: maxeval evaluations were spent");
  EXPECT_EQ(result_words(NLOPT_FORCED_STOP), "stopped: forced stop");
  try {
    check(NLOPT_INVALID_ARGS, "nlopt_set_lower_bounds");
    FAIL();
  } catch (const NloptError& e) {
    EXPECT_STREQ(e.what(), "nlopt_set_lower_bounds: failure: invalid arguments");
  }
  EXPECT_FALSE(algorithm_from_name("LN_NOSUCH"));
  EXPECT_EQ(*algorithm_from_name("LN_BOBYQA"), NLOPT_LN_BOBYQA);
  EXPECT_FALSE(is_derivative_free(NLOPT_LD_LBFGS));
  EXPECT_TRUE(is_derivative_free(NLOPT_GN_ISRES));
  EXPECT_TRUE(needs_local_algorithm(NLOPT_AUGLAG));
}

}  // namespace
}  // namespace jumpsim::optim
