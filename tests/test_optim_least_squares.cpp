// The Ceres least-squares driver (optim/least_squares) on closed-form residual functions: it
// recovers known parameters, respects bounds, survives failed points in its Jacobians and
// trial steps, and returns the same for any batch order.
#include "optim/least_squares.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace jumpsim::optim {
namespace {

SearchSpec search_of(std::vector<Parameter> parameters) {
  SearchSpec s;
  s.parameters = std::move(parameters);
  return s;
}

// A batch from a per-point function; counts the points it was given.
struct Closed {
  std::function<ResidualEvaluation(const std::vector<double>&)> f;
  mutable long points = 0;
  ResidualBatch batch() const {
    return [this](const std::vector<std::vector<double>>& xs) {
      std::vector<ResidualEvaluation> out;
      for (const auto& x : xs) out.push_back(f(x));
      points += static_cast<long>(xs.size());
      return out;
    };
  }
};

ResidualEvaluation ok(std::vector<double> r) {
  ResidualEvaluation e;
  e.residuals = std::move(r);
  return e;
}

ResidualEvaluation failed(const std::string& why) {
  ResidualEvaluation e;
  e.ok = false;
  e.status = "slip";
  e.message = why;
  return e;
}

// Rosenbrock's valley as residuals, with its minimum at (1, 1) (and a scale of 1e-3 on the
// second parameter, so that the bound-normalised coordinates matter).
ResidualEvaluation rosenbrock(const std::vector<double>& x) {
  const double a = x[0], b = x[1] * 1e3;
  return ok({10 * (b - a * a), 1 - a});
}

TEST(LeastSquares, RecoversTheMinimumOfAClosedFormFunction) {
  const Closed c{rosenbrock};
  for (TrustRegion method : {TrustRegion::levenberg_marquardt, TrustRegion::dogleg, TrustRegion::subspace_dogleg})
    for (Differences d : {Differences::forward, Differences::central}) {
      LeastSquaresSpec spec;
      spec.method = method;
      spec.differences = d;
      spec.max_iterations = 200;
      const SearchSpec s = search_of({{"a", "/a", -2, 2, -1.2}, {"b", "/b", -2e-3, 2e-3, 1e-3}});
      const LeastSquaresReport r = least_squares(s, spec, 2, c.batch());
      ASSERT_EQ(r.best, 0) << trust_region_name(method);
      const LeastSquaresStart& st = r.starts[0];
      EXPECT_EQ(st.termination, "CONVERGENCE") << st.message;
      EXPECT_NEAR(st.x[0], 1, 1e-6) << trust_region_name(method) << " " << differences_name(d);
      EXPECT_NEAR(st.x[1], 1e-3, 1e-9) << trust_region_name(method) << " " << differences_name(d);
      EXPECT_LT(st.objective, 1e-12);
      EXPECT_EQ(st.failures, 0);
      // The history has the start, the trial points and the Jacobians' points, all counted.
      EXPECT_EQ(static_cast<long>(r.history.size()), r.evaluations);
      EXPECT_STREQ(r.history.front().role, "start");
      // Forward differences: n points a Jacobian; central: 2n.
      const long per_jacobian = d == Differences::forward ? 2 : 4;
      long jacobian_points = 0;
      for (const Record& rec : r.history) jacobian_points += std::string(rec.role) == "jacobian";
      EXPECT_EQ(jacobian_points, per_jacobian * st.jacobians);
    }
}

TEST(LeastSquares, AnActiveBoundHoldsItsParameterAndTheRestIsFitted) {
  // r = (a - 3, b - 0.5): a is bounded at 2, so the fit ends at (2, 0.5).
  const Closed c{[](const std::vector<double>& x) { return ok({x[0] - 3, x[1] - 0.5}); }};
  const SearchSpec s = search_of({{"a", "/a", 0, 2, 1}, {"b", "/b", 0, 1, 0.9}});
  const LeastSquaresReport r = least_squares(s, LeastSquaresSpec{}, 2, c.batch());
  const LeastSquaresStart& st = r.starts.at(0);
  EXPECT_EQ(st.x[0], 2.0);
  EXPECT_NEAR(st.x[1], 0.5, 1e-7);
  EXPECT_NEAR(st.objective, 1.0, 1e-12);
  // The step: relative_step of each parameter's bound width.
  EXPECT_DOUBLE_EQ(r.steps[0], 2e-6);
  EXPECT_DOUBLE_EQ(r.steps[1], 1e-6);
}

TEST(LeastSquares, FailedTrialStepsAndJacobianPointsAreSurvived) {
  // The minimum (0.9, 0.2) sits beyond a wall a + b = 1 past which the simulation "fails" (as
  // a lost relock does). Rejected steps shrink the region until the steps stay on the good side,
  // so the fit ends just short of the wall; it cannot slide along it (no failure says which way
  // the wall runs), so it stops near where its path met it, not at the constrained minimum.
  const Closed c{[](const std::vector<double>& x) {
    if (x[0] + x[1] >= 1) return failed("beyond the wall");
    return ok({x[0] - 0.9, x[1] - 0.2});
  }};
  const SearchSpec s = search_of({{"a", "/a", 0, 1, 0.1}, {"b", "/b", 0, 1, 0.1}});
  LeastSquaresSpec spec;
  spec.max_iterations = 500;
  const LeastSquaresReport r = least_squares(s, spec, 2, c.batch());
  const LeastSquaresStart& st = r.starts.at(0);
  EXPECT_GT(st.failures, 0);
  EXPECT_EQ(r.failures, st.failures);
  EXPECT_GT(st.unsuccessful_steps, 0);
  EXPECT_GT(st.one_sided_columns + st.held_columns, 0);
  EXPECT_LT(st.x[0] + st.x[1], 1);
  EXPECT_GT(st.x[0] + st.x[1], 0.99);
  // From 0.65 at the start; the constrained minimum (0.85, 0.15) has 0.005.
  EXPECT_LT(st.objective, 0.01);
  EXPECT_GT(st.objective, 0.005 - 1e-9);
  // Failed points are in the history with their status.
  long failed_records = 0;
  for (const Record& rec : r.history) failed_records += rec.evaluation.status == "slip";
  EXPECT_EQ(failed_records, st.failures);
}

TEST(LeastSquares, AStartThatFailsIsReportedAndTheOthersStillRun) {
  const Closed c{[](const std::vector<double>& x) { return x[0] > 0.5 ? failed("no") : ok({x[0] - 0.2}); }};
  SearchSpec s = search_of({{"a", "/a", 0, 1, 0.9}});
  s.starts = 4;
  s.seed = 3;
  const LeastSquaresReport r = least_squares(s, LeastSquaresSpec{}, 1, c.batch());
  ASSERT_EQ(r.starts.size(), 4u);
  EXPECT_EQ(r.starts[0].termination, "NOT_RUN");
  EXPECT_TRUE(std::isnan(r.starts[0].objective));
  ASSERT_GE(r.best, 1);
  EXPECT_NEAR(r.starts[static_cast<std::size_t>(r.best)].x[0], 0.2, 1e-8);
}

TEST(LeastSquares, NothingFittedWhenEveryStartFails) {
  const Closed c{[](const std::vector<double>&) { return failed("never"); }};
  SearchSpec s = search_of({{"a", "/a", 0, 1, 0.5}});
  s.starts = 2;
  const LeastSquaresReport r = least_squares(s, LeastSquaresSpec{}, 1, c.batch());
  EXPECT_EQ(r.best, -1);
  EXPECT_EQ(r.failures, 2);
}

TEST(LeastSquares, ANonFiniteResidualIsAFailure) {
  const Closed c{[](const std::vector<double>& x) { return ok({x[0] > 0.6 ? NAN : x[0] - 0.7}); }};
  const SearchSpec s = search_of({{"a", "/a", 0, 1, 0.1}});
  const LeastSquaresReport r = least_squares(s, LeastSquaresSpec{}, 1, c.batch());
  EXPECT_GT(r.failures, 0);
  EXPECT_LE(r.starts[0].x[0], 0.6);
  bool nan_record = false;
  for (const Record& rec : r.history) nan_record |= rec.evaluation.status == "nan_output";
  EXPECT_TRUE(nan_record);
}

TEST(LeastSquares, TheSameResultWhateverTheBatchOrder) {
  // A batch evaluated back to front (as another thread count might finish it) gives the same
  // points the same results, so the fit is bit-identical.
  const Closed forward_order{rosenbrock};
  const ResidualBatch reversed = [](const std::vector<std::vector<double>>& xs) {
    std::vector<ResidualEvaluation> out(xs.size());
    for (std::size_t k = xs.size(); k-- > 0;) out[k] = rosenbrock(xs[k]);
    return out;
  };
  const SearchSpec s = search_of({{"a", "/a", -2, 2, -1.2}, {"b", "/b", -2e-3, 2e-3, 1e-3}});
  const LeastSquaresReport a = least_squares(s, LeastSquaresSpec{}, 2, forward_order.batch());
  const LeastSquaresReport b = least_squares(s, LeastSquaresSpec{}, 2, reversed);
  EXPECT_EQ(a.starts[0].x, b.starts[0].x);
  EXPECT_EQ(a.starts[0].objective, b.starts[0].objective);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(LeastSquares, AnInterruptStopsTheStartsAndKeepsTheBestSoFar) {
  std::atomic<bool> stop{false};
  long calls = 0;
  const ResidualBatch batch = [&](const std::vector<std::vector<double>>& xs) {
    if (++calls == 3) stop = true;
    std::vector<ResidualEvaluation> out;
    for (const auto& x : xs) out.push_back(rosenbrock(x));
    return out;
  };
  SearchSpec s = search_of({{"a", "/a", -2, 2, -1.2}, {"b", "/b", -2e-3, 2e-3, 1e-3}});
  s.starts = 3;
  const LeastSquaresReport r = least_squares(s, LeastSquaresSpec{}, 2, batch, &stop);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.starts[0].termination, "USER_SUCCESS");
  EXPECT_EQ(r.starts[1].termination, "NOT_RUN");
  EXPECT_EQ(r.starts[2].termination, "NOT_RUN");
  EXPECT_EQ(r.best, 0);
}

TEST(LeastSquares, AnExceptionInsideABatchIsRethrown) {
  const ResidualBatch batch = [](const std::vector<std::vector<double>>& xs) -> std::vector<ResidualEvaluation> {
    if (xs.size() > 1) throw std::runtime_error("bug in the Jacobian's batch");
    return {ok({xs[0][0]})};
  };
  const SearchSpec s = search_of({{"a", "/a", 0, 1, 0.5}, {"b", "/b", 0, 1, 0.5}});
  EXPECT_THROW(
      {
        try {
          least_squares(s, LeastSquaresSpec{}, 1, batch);
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "bug in the Jacobian's batch");
          throw;
        }
      },
      std::runtime_error);
}

}  // namespace
}  // namespace jumpsim::optim
