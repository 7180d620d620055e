// calibrate mode: weighted least squares of outputs of one or more cases against targets.
#include "drivers.hpp"
#include "report.hpp"

#include "core/outputs.hpp"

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

}  // namespace

json run_calibrate(const OptimizeStudy& study, const RunSettings& settings) {
  const SearchSpec& s = study.search;
  const CalibrateSpec& c = study.calibrate;
  const sweep::PointEvaluator evaluator(study.model_document, study.model_file, settings.simulate);
  // The starts run in parallel; the few cases of one evaluation run in sequence (a parallel
  // region per evaluation of a millisecond costs more than it gains on a busy machine).
  const int case_threads = 1;

  const Problem problem = [&](const std::vector<double>& x) {
    const std::vector<sweep::PointResult> results = evaluator.evaluate(case_points(study, x), case_threads);
    Evaluation e;
    e.objective = 0;
    for (std::size_t k = 0; k < results.size(); ++k)
      if (!results[k].simulated || results[k].result.status != Status::ok) {
        e.ok = false;
        e.status = results[k].status;
        e.message = "case " + c.cases[k].name + ": " + results[k].message;
        break;
      }
    for (const TargetFit& f : fit_targets(c, results)) {
      e.outputs.push_back(f.value);
      e.objective += f.weighted_square;
    }
    return e;
  };
  MinimizeSettings ms;
  ms.search = s;
  ms.threads = settings.threads;
  ms.stop = settings.stop;
  const MinimizeReport rep = minimize(ms, problem);

  std::vector<std::string> columns;
  for (const Target& t : c.targets) columns.push_back(target_column(study, t));
  write_file(study.csv, history_csv(s, columns, rep));

  json out = {{"algorithm", algorithm_name(s.algorithm)}, {"evaluations", rep.evaluations},
              {"simulations", rep.evaluations * static_cast<long>(c.cases.size())}, {"failed_evaluations", rep.failures},
              {"history", study.csv}, {"starts", starts_json(s, rep)}};
  if (rep.interrupted) out["interrupted"] = true;
  if (s.local_algorithm) out["local_algorithm"] = algorithm_name(*s.local_algorithm);
  json cases = json::array();
  for (const Case& k : c.cases) {
    json set = json::object();
    for (const Override& o : k.set) set[o.pointer] = o.value;
    cases.push_back({{"name", k.name}, {"set", set}});
  }
  out["cases"] = cases;
  if (rep.best < 0) {
    out["fitted"] = nullptr;
    out["message"] = "every evaluation failed: nothing was fitted (see the history)";
    return out;
  }
  const StartReport& best = rep.starts[static_cast<std::size_t>(rep.best)];
  // The fitted point once more, for the residual table.
  const std::vector<sweep::PointResult> results = evaluator.evaluate(case_points(study, best.x), settings.threads);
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
  for (std::size_t i = 0; i < best.x.size(); ++i) fitted_model[json::json_pointer(s.parameters[i].param)] = best.x[i];
  write_file(study.fitted_model, fitted_model.dump(2) + "\n");
  out["fitted"] = parameters_json(s, best.x);
  out["objective"] = number_or_null(objective);
  out["residuals"] = residuals;
  out["case_status"] = statuses;
  out["best_start"] = best.start;
  out["nlopt_code"] = result_code_name(best.code);
  out["nlopt_result"] = best.result;
  out["fitted_model"] = study.fitted_model;
  return out;
}

}  // namespace jumpsim::optim
