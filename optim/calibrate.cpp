// calibrate mode: weighted least squares of outputs of one or more cases against targets, by
// an NLopt search on the sum of weighted squares or by a Ceres trust region on the residuals.
#include "drivers.hpp"
#include "identifiability.hpp"
#include "least_squares.hpp"
#include "report.hpp"

#include "core/outputs.hpp"

#include <cmath>

namespace jumpsim::optim {

using nlohmann::json;

namespace {

// The points of one evaluation: every case with the fitted values set, then the case's own
// values, which win: a case may hold a fitted parameter at a value of its own (the paper's
// zero crossing at k = 1566 N/m while the baseline stiffness is fitted).
std::vector<sweep::PointValues> case_points(const OptimizeStudy& study, const std::vector<double>& x) {
  std::vector<sweep::PointValues> points;
  for (const Case& c : study.calibrate.cases) {
    sweep::PointValues v;
    for (std::size_t i = 0; i < x.size(); ++i) v.push_back({study.search.parameters[i].param, x[i]});
    v.insert(v.end(), c.set.begin(), c.set.end());
    points.push_back(std::move(v));
  }
  return points;
}

std::string target_column(const OptimizeStudy& study, const Target& t) {
  return study.calibrate.cases.size() > 1 ? study.calibrate.cases[t.case_index].name + "." + t.output->name : std::string(t.output->name);
}

// Each target's output in one evaluation's case results, its residual and weighted square
// (NaN where the case was not simulated).
struct TargetFit {
  double value, residual, weighted_square;
};
std::vector<TargetFit> fit_targets(const CalibrateSpec& c, const std::vector<sweep::PointResult>& results) {
  std::vector<TargetFit> fits;
  for (const Target& t : c.targets) {
    const sweep::PointResult& r = results[t.case_index];
    const double y = r.simulated ? t.output->get(r.result) : NAN;
    const double res = target_residual(t, y);
    fits.push_back({y, res, t.weight * res * res});
  }
  return fits;
}

// The first case that failed (not simulated, or not ok), as "case NAME: message"; "" if none.
// A case without the study's or its own required outcomes fails too (status unmet_require).
bool first_failure(const OptimizeStudy& study, const std::vector<sweep::PointResult>& results, std::string& status, std::string& message) {
  const CalibrateSpec& c = study.calibrate;
  for (std::size_t k = 0; k < results.size(); ++k) {
    if (!results[k].simulated || results[k].result.status != Status::ok) {
      status = results[k].status;
      message = "case " + c.cases[k].name + ": " + results[k].message;
      return true;
    }
    for (const std::vector<Requirement>* require : {&study.require, &c.cases[k].require})
      if (const std::string why = unmet_requirement(*require, results[k].result); !why.empty()) {
        status = kUnmetRequire;
        message = "case " + c.cases[k].name + ": " + why;
        return true;
      }
  }
  return false;
}

json cases_json(const CalibrateSpec& c) {
  json cases = json::array();
  for (const Case& k : c.cases) {
    json set = json::object();
    for (const Override& o : k.set) set[o.pointer] = o.value;
    json c = {{"name", k.name}, {"set", set}};
    if (!k.require.empty()) {
      json require = json::object();
      for (const Requirement& q : k.require) require[q.output->name] = q.output->kind == sweep::OutputKind::boolean
                                                                          ? json(q.value != 0)
                                                                          : json(sweep::output_text(*q.output, q.value));
      c["require"] = require;
    }
    cases.push_back(c);
  }
  return cases;
}

// The history's output columns: each target's output, then how each case's EPJ ended.
std::vector<HistoryColumn> target_columns(const OptimizeStudy& study) {
  std::vector<HistoryColumn> columns;
  for (const Target& t : study.calibrate.targets) columns.push_back({target_column(study, t)});
  const sweep::OutputField* epj_end = sweep::find_output(sweep::kEpjEnd);
  const std::vector<Case>& cases = study.calibrate.cases;
  for (const Case& c : cases)
    columns.push_back({cases.size() > 1 ? c.name + "." + epj_end->name : std::string(epj_end->name), epj_end});
  return columns;
}

// Each case's epj_end, for the history's last columns (target_columns).
void append_case_outcomes(const std::vector<sweep::PointResult>& results, std::vector<double>& outputs) {
  const sweep::OutputField* epj_end = sweep::find_output(sweep::kEpjEnd);
  for (const sweep::PointResult& r : results) outputs.push_back(r.simulated ? epj_end->get(r.result) : NAN);
}

// The fitted point simulated once more: its residual table, case statuses and the fitted
// model file, into `out`.
void report_fit(const OptimizeStudy& study, const RunSettings& settings, const sweep::PointEvaluator& evaluator, const std::vector<double>& x,
                json& out) {
  const SearchSpec& s = study.search;
  const CalibrateSpec& c = study.calibrate;
  const std::vector<sweep::PointResult> results = evaluator.evaluate(case_points(study, x), settings.threads);
  out["simulations"] = out["simulations"].get<long>() + static_cast<long>(c.cases.size());
  json residuals = json::array();
  double objective = 0;
  const std::vector<TargetFit> fits = fit_targets(c, results);
  for (std::size_t i = 0; i < c.targets.size(); ++i) {
    const Target& t = c.targets[i];
    const TargetFit& f = fits[i];
    objective += f.weighted_square;
    residuals.push_back({{"case", c.cases[t.case_index].name}, {"output", t.output->name}, {"target", t.value},
                         {"side", target_side_key(t.side)}, {"value", number_or_null(f.value)},
                         {"residual", number_or_null(f.residual)}, {"weight", t.weight},
                         {"weighted_square", number_or_null(f.weighted_square)}, {"status", results[t.case_index].status}});
  }
  json statuses = json::object();
  for (std::size_t k = 0; k < results.size(); ++k) statuses[c.cases[k].name] = results[k].status;
  json fitted_model = study.model_document;
  for (std::size_t i = 0; i < x.size(); ++i) fitted_model[json::json_pointer(s.parameters[i].param)] = x[i];
  write_file(study.fitted_model, json_text(fitted_model) + "\n");
  out["fitted"] = parameters_json(s, x);
  out["objective"] = number_or_null(objective);
  out["residuals"] = residuals;
  out["case_status"] = statuses;
  out["fitted_model"] = study.fitted_model;
}

json run_calibrate_nlopt(const OptimizeStudy& study, const RunSettings& settings, const sweep::PointEvaluator& evaluator) {
  const SearchSpec& s = study.search;
  const CalibrateSpec& c = study.calibrate;
  // The starts run in parallel; the few cases of one evaluation run in sequence (a parallel
  // region per evaluation of a millisecond costs more than it gains on a busy machine).
  const int case_threads = 1;

  const Problem problem = [&](const std::vector<double>& x) {
    const std::vector<sweep::PointResult> results = evaluator.evaluate(case_points(study, x), case_threads);
    Evaluation e;
    e.objective = 0;
    if (first_failure(study, results, e.status, e.message)) e.ok = false;
    for (const TargetFit& f : fit_targets(c, results)) {
      e.outputs.push_back(f.value);
      e.objective += f.weighted_square;
    }
    append_case_outcomes(results, e.outputs);
    return e;
  };
  MinimizeSettings ms;
  ms.search = s;
  ms.threads = settings.threads;
  ms.stop = settings.stop;
  const MinimizeReport rep = minimize(ms, problem);
  write_file(study.csv, history_csv(s, target_columns(study), rep.history));

  json out = {{"algorithm", algorithm_name(s.algorithm)}, {"evaluations", rep.evaluations},
              {"simulations", rep.evaluations * static_cast<long>(c.cases.size())}, {"failed_evaluations", rep.failures},
              {"history", study.csv}, {"starts", starts_json(s, rep)}};
  if (rep.interrupted) out["interrupted"] = true;
  if (s.local_algorithm) out["local_algorithm"] = algorithm_name(*s.local_algorithm);
  out["cases"] = cases_json(c);
  if (rep.best < 0) {
    out["fitted"] = nullptr;
    out["message"] = "every evaluation failed: nothing was fitted (see the history)";
    return out;
  }
  const StartReport& best = rep.starts[static_cast<std::size_t>(rep.best)];
  report_fit(study, settings, evaluator, best.x, out);
  out["best_start"] = best.start;
  out["nlopt_code"] = result_code_name(best.code);
  out["nlopt_result"] = best.result;
  return out;
}

// Which parameters the targets determine, from the best start's final Jacobian.
json identifiability_json(const SearchSpec& s, const LeastSquaresSpec& ls, const LeastSquaresStart& best) {
  const Identifiability id = identifiability(best.jacobian_u, ls.rank_tol);
  json params = json::array();
  for (std::size_t i = 0; i < id.determined.size(); ++i) {
    const Parameter& p = s.parameters[i];
    const double x = best.x[i];
    // At a bound to a millionth of the range: a fit whose optimum lies on the bound approaches
    // it to the solver's tolerance, not always onto it.
    const double margin = 1e-6 * (p.hi - p.lo);
    json at_bound = nullptr;
    if (x <= p.lo + margin) at_bound = "lo";
    else if (x >= p.hi - margin) at_bound = "hi";
    params.push_back({{"name", p.name}, {"determined", id.determined[i]}, {"verdict", determined_verdict(id.determined[i])},
                      {"at_bound", at_bound}});
  }
  json directions = json::array();
  for (std::size_t j = 0; j < id.singular_values.size(); ++j) {
    json combination = json::object();
    for (const Component& c : id.combinations[j]) combination[s.parameters[c.parameter].name] = c.weight;
    directions.push_back({{"singular_value", id.singular_values[j]}, {"determined", static_cast<int>(j) < id.rank},
                          {"combination", combination}});
  }
  const std::size_t n = s.parameters.size();
  return {{"rank", id.rank},
          {"rank_tol", ls.rank_tol},
          {"undetermined_directions", static_cast<int>(n) - id.rank},
          {"singular_values", id.singular_values},
          {"parameters", params},
          {"directions", directions},
          {"units", "singular values of d(sqrt(weight) x residual) / du, u = (x - lo) / (hi - lo): per whole bound width"}};
}

json least_squares_starts_json(const SearchSpec& s, const LeastSquaresReport& rep) {
  json out = json::array();
  for (const LeastSquaresStart& st : rep.starts)
    out.push_back({{"start", st.start},
                   {"from", parameters_json(s, st.x0)},
                   {"best", parameters_json(s, st.x)},
                   {"objective", number_or_null(st.objective)},
                   {"iterations", st.iterations},
                   {"successful_steps", st.successful_steps},
                   {"unsuccessful_steps", st.unsuccessful_steps},
                   {"evaluations", st.evaluations},
                   {"failures", st.failures},
                   {"jacobians", st.jacobians},
                   {"one_sided_columns", st.one_sided_columns},
                   {"held_columns", st.held_columns},
                   {"ceres_termination", st.termination},
                   {"ceres_message", st.message}});
  return out;
}

json run_calibrate_least_squares(const OptimizeStudy& study, const RunSettings& settings, const sweep::PointEvaluator& evaluator) {
  const SearchSpec& s = study.search;
  const CalibrateSpec& c = study.calibrate;
  const LeastSquaresSpec& ls = *c.least_squares;
  const std::size_t cases = c.cases.size();

  // Every point's cases in one parallel batch, regrouped per point.
  const ResidualBatch batch = [&](const std::vector<std::vector<double>>& xs) {
    std::vector<sweep::PointValues> points;
    for (const auto& x : xs)
      for (auto& p : case_points(study, x)) points.push_back(std::move(p));
    const std::vector<sweep::PointResult> all = evaluator.evaluate(points, settings.threads);
    std::vector<ResidualEvaluation> out(xs.size());
    for (std::size_t k = 0; k < xs.size(); ++k) {
      const std::vector<sweep::PointResult> results(all.begin() + static_cast<std::ptrdiff_t>(k * cases),
                                                    all.begin() + static_cast<std::ptrdiff_t>((k + 1) * cases));
      ResidualEvaluation& e = out[k];
      if (first_failure(study, results, e.status, e.message)) e.ok = false;
      const std::vector<TargetFit> fits = fit_targets(c, results);
      for (std::size_t i = 0; i < fits.size(); ++i) {
        e.outputs.push_back(fits[i].value);
        e.residuals.push_back(std::sqrt(c.targets[i].weight) * fits[i].residual);
      }
      append_case_outcomes(results, e.outputs);
    }
    return out;
  };
  const LeastSquaresReport rep = least_squares(s, ls, c.targets.size(), batch, settings.stop);
  write_file(study.csv, history_csv(s, target_columns(study), rep.history, "objective"));

  json steps = json::object();
  for (std::size_t i = 0; i < s.parameters.size(); ++i) steps[s.parameters[i].name] = rep.steps[i];
  json out = {{"algorithm", trust_region_name(ls.method)},
              {"solver", "ceres"},
              {"evaluations", rep.evaluations},
              {"simulations", rep.evaluations * static_cast<long>(cases)},
              {"failed_evaluations", rep.failures},
              {"history", study.csv},
              {"jacobian", {{"differences", differences_name(ls.differences)}, {"relative_step", ls.relative_step}, {"steps", steps}}},
              {"starts", least_squares_starts_json(s, rep)}};
  if (rep.interrupted) out["interrupted"] = true;
  out["cases"] = cases_json(c);
  if (rep.best < 0) {
    out["fitted"] = nullptr;
    out["message"] = "every start's first simulation failed: nothing was fitted (see the history)";
    return out;
  }
  const LeastSquaresStart& best = rep.starts[static_cast<std::size_t>(rep.best)];
  report_fit(study, settings, evaluator, best.x, out);
  out["best_start"] = best.start;
  out["ceres_termination"] = best.termination;
  out["ceres_message"] = best.message;
  out["identifiability"] = identifiability_json(s, ls, best);
  return out;
}

}  // namespace

json run_calibrate(const OptimizeStudy& study, const RunSettings& settings) {
  const sweep::PointEvaluator evaluator(study.model_document, study.model_file, settings.simulate);
  return study.calibrate.least_squares ? run_calibrate_least_squares(study, settings, evaluator)
                                       : run_calibrate_nlopt(study, settings, evaluator);
}

}  // namespace jumpsim::optim
