// minimize / maximize mode: the best design within bounds, subject to bounds on outputs.
#include "drivers.hpp"
#include "report.hpp"

#include "core/outputs.hpp"

#include <algorithm>

namespace jumpsim::optim {

using nlohmann::json;

namespace {

sweep::PointValues values_of(const SearchSpec& s, const std::vector<double>& x) {
  sweep::PointValues v;
  for (std::size_t i = 0; i < x.size(); ++i) v.push_back({s.parameters[i].param, x[i]});
  return v;
}

// The outputs the history reports: the objective, then each constrained output once, then how
// the EPJ ended (epj_end, relocked), as a sweep CSV reports them.
std::vector<const sweep::OutputField*> reported_outputs(const MinimizeSpec& m) {
  std::vector<const sweep::OutputField*> out{m.objective};
  for (const Constraint& c : m.constraints)
    if (std::find(out.begin(), out.end(), c.output) == out.end()) out.push_back(c.output);
  for (const char* outcome : {sweep::kEpjEnd, "relocked"})
    if (const sweep::OutputField* f = sweep::find_output(outcome); std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
  return out;
}

}  // namespace

json run_design(const OptimizeStudy& study, const RunSettings& settings) {
  const SearchSpec& s = study.search;
  const MinimizeSpec& m = study.minimize;
  const bool maximize = study.goal == Goal::maximize;
  const sweep::PointEvaluator evaluator(study.model_document, study.model_file, settings.simulate);
  const std::vector<const sweep::OutputField*> reported = reported_outputs(m);

  const Problem problem = [&](const std::vector<double>& x) {
    const sweep::PointResult r = evaluator.evaluate(values_of(s, x));
    Evaluation e;
    e.status = r.status;
    e.message = r.message;
    for (const sweep::OutputField* f : reported) e.outputs.push_back(r.simulated ? f->get(r.result) : NAN);
    if (!r.simulated || r.result.status != Status::ok) {
      e.ok = false;
      return e;
    }
    if (const std::string why = unmet_requirement(study.require, r.result); !why.empty()) {
      e.ok = false;
      e.status = kUnmetRequire;
      e.message = why;
      return e;
    }
    const double y = m.objective->get(r.result);
    e.objective = maximize ? -y : y;
    for (const Constraint& c : m.constraints) {
      const double v = c.output->get(r.result);
      e.constraints.push_back(c.is_max ? v - c.bound : c.bound - v);
    }
    return e;
  };
  MinimizeSettings ms;
  ms.search = s;
  ms.constraints = static_cast<unsigned>(m.constraints.size());
  ms.threads = settings.threads;
  ms.stop = settings.stop;
  const MinimizeReport rep = minimize(ms, problem);

  std::vector<HistoryColumn> columns;
  for (const sweep::OutputField* f : reported) columns.push_back({f->name, f});
  write_file(study.csv, history_csv(s, columns, rep.history));

  json out = {{"objective", m.objective->name},
              {"sense", maximize ? "maximize" : "minimize"},
              {"algorithm", algorithm_name(s.algorithm)},
              {"evaluations", rep.evaluations},
              {"failed_evaluations", rep.failures},
              {"history", study.csv}};
  if (rep.interrupted) out["interrupted"] = true;
  if (s.local_algorithm) out["local_algorithm"] = algorithm_name(*s.local_algorithm);
  json constraints = json::array();
  for (const Constraint& c : m.constraints) constraints.push_back(c.text);
  out["constraints"] = constraints;
  out["starts"] = starts_json(s, rep, maximize ? -1 : 1);
  if (rep.best < 0) {
    out["best"] = nullptr;
    out["message"] = "every evaluation failed: no design to report (see the history)";
    return out;
  }
  const StartReport& best = rep.starts[static_cast<std::size_t>(rep.best)];
  // The best point once more, for its full result (the searches kept only their outputs).
  const sweep::PointResult r = evaluator.evaluate(values_of(s, best.x));
  json b = {{"start", best.start}, {"parameters", parameters_json(s, best.x)}, {"feasible", best.feasible},
            {"nlopt_code", result_code_name(best.code)}, {"nlopt_result", best.result}};
  b[m.objective->name] = r.simulated ? json(m.objective->get(r.result)) : json(nullptr);
  json checks = json::array();
  for (const Constraint& c : m.constraints) {
    const double v = r.simulated ? c.output->get(r.result) : NAN;
    checks.push_back({{"constraint", c.text}, {"value", number_or_null(v)},
                      {"satisfied", std::isfinite(v) && (c.is_max ? v <= c.bound + s.constraint_tol : v >= c.bound - s.constraint_tol)}});
  }
  b["constraints"] = checks;
  if (r.simulated) {
    b["result"] = result_to_json(sweep::point_model(study.model_document, values_of(s, best.x), study.model_file), r.result);
  } else {
    b["result"] = {{"status", r.status}, {"message", r.message}};
  }
  out["best"] = b;
  out["simulations"] = rep.evaluations + 1;
  if (!best.feasible) out["message"] = "no start found a design that satisfies every constraint; best is the least infeasible";
  return out;
}

}  // namespace jumpsim::optim
