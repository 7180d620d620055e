#include "least_squares.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

namespace jumpsim::optim {

namespace {

double sum_of_squares(const std::vector<double>& r) {
  double s = 0;
  for (double v : r) s += v * v;
  return s;
}

// One start's problem: the residuals in u, the cache of recent centre points (Ceres evaluates
// an accepted trial point again with its Jacobian), and the start's counters and history.
class StartProblem {
  struct Side {  // one finite-difference point: column's u moved by step
    std::size_t column;
    double step;
  };

 public:
  StartProblem(const SearchSpec& search, const LeastSquaresSpec& spec, std::size_t m, const ResidualBatch& batch, LeastSquaresStart& rep,
               std::vector<Record>& history)
      : s_(search), spec_(spec), m_(m), n_(search.parameters.size()), batch_(batch), rep_(rep), history_(history) {}

  std::size_t residual_count() const { return m_; }
  std::size_t parameter_count() const { return n_; }

  std::vector<double> x_of(const std::vector<double>& u) const {
    std::vector<double> x(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const Parameter& p = s_.parameters[i];
      x[i] = u[i] >= 1 ? p.hi : p.lo + u[i] * (p.hi - p.lo);  // u = 1 lands on hi exactly
    }
    return x;
  }

  // The residuals at u (from the cache when Ceres asks again for a point it has just seen).
  ResidualEvaluation centre(const std::vector<double>& u, const char* role) {
    for (const auto& [cu, ev] : recent_)
      if (cu == u) return ev;
    ResidualEvaluation ev = run({u}, role).front();
    recent_.insert(recent_.begin(), {u, ev});
    if (recent_.size() > 4) recent_.pop_back();
    return ev;
  }

  // d r / d u by finite differences around u, whose residuals are r0 (m x n).
  //
  // A failed side is taken again on the other side, where that lies within the bounds. A side
  // that fails marks a wall within one step in that direction: an assembly that no longer
  // fits, a relock that is lost. Where descent (-J^T r) would move the parameter into it (or
  // out through its bound), its
  // column is zero for this iteration, which holds it (the step's component is then zero) while
  // the others move; a parameter with no side left is held too.
  Eigen::MatrixXd jacobian(const std::vector<double>& u, const std::vector<double>& r0) {
    const double h = spec_.relative_step;
    const bool central = spec_.differences == Differences::central;
    std::vector<Side> sides;
    for (std::size_t i = 0; i < n_; ++i) {
      const bool up = u[i] + h <= 1, down = u[i] - h >= 0;
      if (central && up && down) sides.push_back({i, h}), sides.push_back({i, -h});
      else sides.push_back({i, up ? h : -h});
    }
    std::vector<ResidualEvaluation> results = run_sides(u, sides);
    std::vector<int> wall(n_, 0);  // +1 / -1: the side that failed
    std::vector<Side> retry;
    for (std::size_t k = 0; k < sides.size(); ++k) {
      if (results[k].ok) continue;
      const Side& sd = sides[k];
      wall[sd.column] = wall[sd.column] ? 2 : (sd.step > 0 ? 1 : -1);  // 2: both sides failed
      const double other = u[sd.column] - sd.step;
      if (!central && other >= 0 && other <= 1) retry.push_back({sd.column, -sd.step});
    }
    if (!retry.empty()) {
      const std::vector<ResidualEvaluation> more = run_sides(u, retry);
      for (std::size_t k = 0; k < retry.size(); ++k)
        if (!more[k].ok) wall[retry[k].column] = 2;
      sides.insert(sides.end(), retry.begin(), retry.end());
      results.insert(results.end(), more.begin(), more.end());
    }
    const auto m = static_cast<Eigen::Index>(m_);
    const Eigen::Map<const Eigen::VectorXd> r(r0.data(), m);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, static_cast<Eigen::Index>(n_));
    std::vector<Eigen::Index> held;
    for (std::size_t i = 0; i < n_; ++i) {
      const auto col = static_cast<Eigen::Index>(i);
      const ResidualEvaluation *plus = nullptr, *minus = nullptr;
      double step_plus = 0, step_minus = 0;
      for (std::size_t k = 0; k < sides.size(); ++k)
        if (sides[k].column == i && results[k].ok) {
          if (sides[k].step > 0) plus = &results[k], step_plus = sides[k].step;
          else minus = &results[k], step_minus = sides[k].step;
        }
      if (plus && minus) {
        for (Eigen::Index row = 0; row < m; ++row)
          J(row, col) = (plus->residuals[static_cast<std::size_t>(row)] - minus->residuals[static_cast<std::size_t>(row)]) / (step_plus - step_minus);
      } else if (plus || minus) {
        const ResidualEvaluation& one = plus ? *plus : *minus;
        const double step = plus ? step_plus : step_minus;
        for (Eigen::Index row = 0; row < m; ++row)
          J(row, col) = (one.residuals[static_cast<std::size_t>(row)] - r(row)) / step;
        if (wall[i]) ++rep_.one_sided_columns;
      }
      const double descent = -J.col(col).dot(r);  // the sign in which descent moves u_i
      // A bound is a wall too: a parameter on it that descent pushes outwards is held, so that
      // the step (and Ceres' model of its decrease) is that of the free parameters alone.
      const bool pushed_out = (u[i] >= 1 && descent > 0) || (u[i] <= 0 && descent < 0);
      if (pushed_out || wall[i] == 2 || (wall[i] != 0 && descent * wall[i] > 0)) held.push_back(col);
    }
    ++rep_.jacobians;
    jacobian_u_ = u;
    rep_.jacobian_u = J;  // the derivatives as measured, for the identifiability analysis
    for (Eigen::Index col : held) J.col(col).setZero();
    rep_.held_columns += static_cast<int>(held.size());
    return J;
  }

  const std::vector<double>& jacobian_point() const { return jacobian_u_; }

  void keep(std::exception_ptr e) {
    if (!error_) error_ = e;
  }
  std::exception_ptr error() const { return error_; }

 private:
  std::vector<ResidualEvaluation> run_sides(const std::vector<double>& u, const std::vector<Side>& sides) {
    std::vector<std::vector<double>> points;
    for (const Side& sd : sides) {
      std::vector<double> v = u;
      v[sd.column] += sd.step;
      points.push_back(std::move(v));
    }
    return run(points, "jacobian");
  }

  std::vector<ResidualEvaluation> run(const std::vector<std::vector<double>>& us, const char* role) {
    std::vector<std::vector<double>> xs;
    for (const auto& u : us) xs.push_back(x_of(u));
    std::vector<ResidualEvaluation> out = batch_(xs);
    for (std::size_t k = 0; k < out.size(); ++k) {
      ResidualEvaluation& ev = out[k];
      if (ev.ok && (ev.residuals.size() != m_ || !std::all_of(ev.residuals.begin(), ev.residuals.end(), [](double r) { return std::isfinite(r); }))) {
        ev.ok = false;
        if (ev.status == "ok") ev.status = "nan_output";
        if (ev.message.empty()) ev.message = "a residual is not a number";
      }
      Record rec;
      rec.start = rep_.start;
      rec.index = rep_.evaluations++;
      rec.x = xs[k];
      rec.role = role;
      rec.evaluation.ok = ev.ok;
      rec.evaluation.outputs = ev.outputs;
      rec.evaluation.status = ev.status;
      rec.evaluation.message = ev.message;
      rec.evaluation.objective = ev.ok ? sum_of_squares(ev.residuals) : NAN;
      rec.objective_seen = rec.evaluation.objective;
      if (!ev.ok) ++rep_.failures;
      history_.push_back(std::move(rec));
    }
    return out;
  }

  const SearchSpec& s_;
  const LeastSquaresSpec& spec_;
  std::size_t m_, n_;
  const ResidualBatch& batch_;
  LeastSquaresStart& rep_;
  std::vector<Record>& history_;
  std::vector<std::pair<std::vector<double>, ResidualEvaluation>> recent_;
  std::vector<double> jacobian_u_;
  std::exception_ptr error_;
};

// The residuals as Ceres sees them: one parameter block of n values in u.
class SimulatedResiduals final : public ceres::CostFunction {
 public:
  explicit SimulatedResiduals(StartProblem& p) : p_(p) {
    set_num_residuals(static_cast<int>(p.residual_count()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(p.parameter_count()));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (p_.error()) return false;
    try {
      const std::vector<double> u(parameters[0], parameters[0] + p_.parameter_count());
      const ResidualEvaluation c = p_.centre(u, jacobians ? "start" : "trial");
      if (!c.ok) return false;  // a trial step: Ceres rejects it and shrinks the region
      std::copy(c.residuals.begin(), c.residuals.end(), residuals);
      if (jacobians && jacobians[0]) {
        const Eigen::MatrixXd J = p_.jacobian(u, c.residuals);
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], J.rows(), J.cols()) = J;
      }
      return true;
    } catch (...) {
      // Kept for least_squares() to rethrow once the callback has aborted the solve. A false
      // from a Jacobian's evaluation would end the solve as well, but Ceres logs that to stderr.
      p_.keep(std::current_exception());
      if (!jacobians) return false;
      std::fill(residuals, residuals + p_.residual_count(), 0.0);
      if (jacobians[0]) std::fill(jacobians[0], jacobians[0] + p_.residual_count() * p_.parameter_count(), 0.0);
      return true;
    }
  }

 private:
  StartProblem& p_;
};

// Stops the solve at an interrupt or after an exception inside an evaluation.
class StopWatch final : public ceres::IterationCallback {
 public:
  StopWatch(const std::atomic<bool>* stop, const StartProblem& p) : stop_(stop), p_(p) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (p_.error()) return ceres::SOLVER_ABORT;
    return stop_ && stop_->load() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* stop_;
  const StartProblem& p_;
};

ceres::Solver::Options solver_options(const LeastSquaresSpec& spec) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  switch (spec.method) {
    case TrustRegion::levenberg_marquardt: o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT; break;
    case TrustRegion::dogleg:
      o.trust_region_strategy_type = ceres::DOGLEG;
      o.dogleg_type = ceres::TRADITIONAL_DOGLEG;
      break;
    case TrustRegion::subspace_dogleg:
      o.trust_region_strategy_type = ceres::DOGLEG;
      o.dogleg_type = ceres::SUBSPACE_DOGLEG;
      break;
  }
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = spec.max_iterations;
  o.function_tolerance = spec.function_tolerance;
  o.gradient_tolerance = spec.gradient_tolerance;
  o.parameter_tolerance = spec.parameter_tolerance;
  o.initial_trust_region_radius = spec.initial_trust_region_radius;
  o.max_trust_region_radius = std::max(o.max_trust_region_radius, spec.initial_trust_region_radius);
  // With bounds Ceres follows each trust-region step by a projected line search whose every
  // point needs a gradient, i.e. a whole Jacobian of simulations: off.
  o.max_num_line_search_step_size_iterations = 0;
  o.num_threads = 1;  // the batches are the parallel part; one thread keeps Ceres' order fixed
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("ceres::Solver::Options::IsValid: " + why);
  return o;
}

LeastSquaresStart run_start(const SearchSpec& search, const LeastSquaresSpec& spec, std::size_t m, const ResidualBatch& batch,
                            const std::atomic<bool>* stop, std::uint64_t start, std::vector<Record>& history) {
  LeastSquaresStart rep;
  rep.start = start;
  rep.x0 = start_point(search, start);
  const std::size_t n = search.parameters.size();
  std::vector<double> u(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Parameter& p = search.parameters[i];
    u[i] = std::clamp((rep.x0[i] - p.lo) / (p.hi - p.lo), 0.0, 1.0);
  }
  StartProblem problem(search, spec, m, batch, rep, history);
  // The start point first: Ceres reports a start that fails as a failure of its own (and logs it).
  if (!problem.centre(u, "start").ok) {
    rep.x = rep.x0;
    rep.objective = NAN;
    rep.termination = "NOT_RUN";
    rep.message = "the start point's simulation failed (see the history): nothing was fitted from this start";
    return rep;
  }
  SimulatedResiduals cost(problem);
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem cp(po);
  cp.AddResidualBlock(&cost, nullptr, u.data());
  for (std::size_t i = 0; i < n; ++i) {
    cp.SetParameterLowerBound(u.data(), static_cast<int>(i), 0.0);
    cp.SetParameterUpperBound(u.data(), static_cast<int>(i), 1.0);
  }
  ceres::Solver::Options options = solver_options(spec);
  StopWatch watch(stop, problem);
  options.callbacks.push_back(&watch);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &cp, &summary);
  if (problem.error()) std::rethrow_exception(problem.error());

  rep.termination = ceres::TerminationTypeToString(summary.termination_type);
  rep.message = summary.message;
  rep.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  rep.successful_steps = summary.num_successful_steps;
  rep.unsuccessful_steps = summary.num_unsuccessful_steps;
  if (summary.termination_type == ceres::FAILURE) rep.message = "ceres::Solve: " + summary.message;
  rep.x = problem.x_of(u);
  const ResidualEvaluation at_end = problem.centre(u, "trial");
  rep.objective = at_end.ok ? sum_of_squares(at_end.residuals) : NAN;
  if (at_end.ok && problem.jacobian_point() != u) problem.jacobian(u, at_end.residuals);
  return rep;
}

}  // namespace

LeastSquaresReport least_squares(const SearchSpec& search, const LeastSquaresSpec& spec, std::size_t residual_count,
                                 const ResidualBatch& batch, const std::atomic<bool>* stop) {
  LeastSquaresReport out;
  for (const Parameter& p : search.parameters) out.steps.push_back(spec.relative_step * (p.hi - p.lo));
  for (std::uint64_t k = 0; k < search.starts; ++k) {
    if (stop && stop->load()) {
      LeastSquaresStart r;
      r.start = k;
      r.x0 = r.x = start_point(search, k);
      r.objective = NAN;
      r.termination = "NOT_RUN";
      r.message = "not run: interrupted";
      out.starts.push_back(std::move(r));
      continue;
    }
    out.starts.push_back(run_start(search, spec, residual_count, batch, stop, k, out.history));
  }
  out.interrupted = stop && stop->load();
  for (std::size_t k = 0; k < out.starts.size(); ++k) {
    const LeastSquaresStart& r = out.starts[k];
    out.evaluations += r.evaluations;
    out.failures += r.failures;
    if (std::isnan(r.objective)) continue;
    if (out.best < 0 || r.objective < out.starts[static_cast<std::size_t>(out.best)].objective) out.best = static_cast<int>(k);
  }
  return out;
}

}  // namespace jumpsim::optim
