#include "minimize.hpp"

#include "core/outputs.hpp"
#include "sweep/points.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <random>

namespace jumpsim::optim {

std::vector<double> start_point(const SearchSpec& search, std::uint64_t start) {
  std::vector<double> x;
  if (start == 0) {
    for (const Parameter& p : search.parameters) x.push_back(p.start);
    return x;
  }
  std::mt19937_64 rng(sweep::point_seed(search.seed, start));
  for (const Parameter& p : search.parameters) {
    double lo = p.lo, hi = p.hi;
    if (search.start_spread > 0) {
      const double half = 0.5 * search.start_spread * (p.hi - p.lo);
      lo = std::max(p.lo, p.start - half);
      hi = std::min(p.hi, p.start + half);
    }
    x.push_back(lo + (hi - lo) * sweep::unit_open(rng()));
  }
  return x;
}

namespace {

std::string point_text(const SearchSpec& s, const std::vector<double>& x) {
  std::string out;
  for (std::size_t i = 0; i < x.size(); ++i) out += (i ? ", " : "") + s.parameters[i].name + " = " + format_number(x[i]);
  return out;
}

double worst_violation(const std::vector<double>& g) {
  double v = 0;
  for (double gi : g) v = std::max(v, gi);
  return v;
}

// Is (f, v) better than the best so far? Feasible beats infeasible; then lower objective,
// or lower violation among infeasible points.
bool better(bool feasible, double f, double v, const StartReport& best, bool have) {
  if (!have) return true;
  if (feasible != best.feasible) return feasible;
  return feasible ? f < best.objective : v < best.max_violation;
}

// The search stopped because it converged, not because it ran out of evaluations or time,
// reached stopval, or was stopped.
bool converged(nlopt_result code) {
  return code == NLOPT_SUCCESS || code == NLOPT_FTOL_REACHED || code == NLOPT_XTOL_REACHED;
}

StartReport run_start(const MinimizeSettings& settings, const Problem& problem, std::uint64_t start, std::vector<Record>& history) {
  const SearchSpec& s = settings.search;
  const unsigned n = static_cast<unsigned>(s.parameters.size());
  StartReport rep;
  rep.start = start;
  rep.x0 = start_point(s, start);
  rep.objective = NAN;
  std::vector<double> lo, hi;
  for (const Parameter& p : s.parameters) lo.push_back(p.lo), hi.push_back(p.hi);

  Optimizer opt(s.algorithm, n);
  opt.set_bounds(lo, hi);
  opt.set_stop(s.stop);
  if (s.local_algorithm) {
    StopCriteria local = s.stop;
    local.maxtime = 0;
    opt.set_local(*s.local_algorithm, local);
  }
  // Stochastic global algorithms draw from NLopt's generator: seeded per start.
  nlopt_srand(sweep::point_seed(s.seed ^ 0x6e6c6f7074ull, start));

  bool have_best = false, have_value = false;
  double worst = 0, best_value = 0;
  int consecutive = 0;
  std::string stop_reason;
  opt.set_problem(
      [&](const std::vector<double>& x, std::vector<double>& g) {
        Record rec;
        rec.start = start;
        rec.index = rep.evaluations++;
        rec.x = x;
        try {
          rec.evaluation = problem(x);
        } catch (const std::exception& e) {
          throw EvaluationError("start " + std::to_string(start) + ", evaluation " + std::to_string(rec.index) + " at " + point_text(s, x) +
                                ": " + e.what());
        }
        Evaluation& ev = rec.evaluation;
        if (ev.ok && (!std::isfinite(ev.objective) || ev.constraints.size() != settings.constraints)) {
          ev.ok = false;
          if (ev.status == "ok") ev.status = "nan_output";
          if (ev.message.empty()) ev.message = "the objective or a constraint output is not a number";
        }
        if (ev.ok)
          for (double gi : ev.constraints)
            if (!std::isfinite(gi)) {
              ev.ok = false;
              ev.status = ev.status == "ok" ? "nan_output" : ev.status;
              ev.message = ev.message.empty() ? "a constraint output is not a number" : ev.message;
            }
        double f;
        if (ev.ok) {
          consecutive = 0;
          f = ev.objective;
          std::copy(ev.constraints.begin(), ev.constraints.end(), g.begin());
          worst = have_value ? std::max(worst, f) : f;
          best_value = have_value ? std::min(best_value, f) : f;
          have_value = true;
          const double v = worst_violation(ev.constraints);
          const bool feasible = v <= s.constraint_tol;
          if (better(feasible, f, v, rep, have_best)) {
            have_best = true;
            rep.x = x;
            rep.objective = f;
            rep.max_violation = v;
            rep.feasible = feasible;
          }
        } else {
          ++rep.failures;
          // A failed simulation is a point to move away from: worse than anything seen.
          f = s.failures.penalty ? *s.failures.penalty : have_value ? worst + std::max(1.0, worst - best_value) : 1e3;
          std::fill(g.begin(), g.end(), 1.0);
          if (++consecutive >= s.failures.max_consecutive) {
            stop_reason = std::to_string(consecutive) + " simulations in a row failed (last: " + ev.status + " at " + point_text(s, x) + ")";
            opt.stop_now();
          }
        }
        rec.objective_seen = f;
        history.push_back(std::move(rec));
        if (settings.stop && settings.stop->load() && stop_reason.empty()) {
          stop_reason = "interrupted";
          opt.stop_now();
        }
        return f;
      },
      settings.constraints, s.constraint_tol);
  Outcome o = opt.optimize(rep.x0);
  // Restart from the best point while the last round converged and improved on the one before.
  double before = HUGE_VAL;
  while (rep.restarts < s.restarts && converged(o.code) && have_best && rep.feasible && rep.objective < before &&
         stop_reason.empty()) {
    before = rep.objective;
    ++rep.restarts;
    o = opt.optimize(rep.x);
  }
  rep.code = o.code;
  rep.result = result_words(o.code);
  if (o.code == NLOPT_FORCED_STOP && !stop_reason.empty()) rep.result += ": " + stop_reason;
  if (!have_best) rep.x = o.x;
  return rep;
}

}  // namespace

MinimizeReport minimize(const MinimizeSettings& settings, const Problem& problem) {
  const std::uint64_t starts = settings.search.starts;
  std::vector<StartReport> reports(starts);
  std::vector<std::vector<Record>> histories(starts);
  std::vector<std::exception_ptr> errors(starts);
  const auto count = static_cast<std::int64_t>(starts);
  const int team = settings.threads > 0 ? settings.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(team) if (count > 1 && team > 1)
  for (std::int64_t i = 0; i < count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (settings.stop && settings.stop->load()) {  // interrupted before this start began
      StartReport& r = reports[k];
      r.start = static_cast<std::uint64_t>(i);
      r.x0 = r.x = start_point(settings.search, r.start);
      r.objective = NAN;
      r.code = NLOPT_FORCED_STOP;
      r.result = "not run: interrupted";
      continue;
    }
    try {
      reports[k] = run_start(settings, problem, static_cast<std::uint64_t>(i), histories[k]);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);

  MinimizeReport out;
  out.starts = std::move(reports);
  out.interrupted = settings.stop && settings.stop->load();
  for (std::size_t k = 0; k < out.starts.size(); ++k) {
    const StartReport& r = out.starts[k];
    out.evaluations += r.evaluations;
    out.failures += r.failures;
    if (std::isnan(r.objective)) continue;
    if (out.best < 0 || better(r.feasible, r.objective, r.max_violation, out.starts[static_cast<std::size_t>(out.best)], true))
      out.best = static_cast<int>(k);
  }
  for (auto& h : histories)
    for (auto& rec : h) out.history.push_back(std::move(rec));
  return out;
}

}  // namespace jumpsim::optim
