// zero_crossing mode: the roots of one output against one parameter, optionally traced
// along a second parameter (a curve of roots, into a CSV).
#include "drivers.hpp"
#include "report.hpp"

#include "core/load.hpp"
#include "core/outputs.hpp"

#include <omp.h>

#include <exception>

namespace jumpsim::optim {

using nlohmann::json;

namespace {

// A completed jump gives the output; one without the study's required outcomes is a failed
// sample (unmet_require), like one whose output did not happen.
Sample sample_of(double x, const sweep::PointResult& r, const sweep::OutputField& output, const std::vector<Requirement>& require) {
  Sample s;
  s.x = x;
  s.status = r.status;
  s.message = r.message;
  if (r.simulated) s.epj_end = epj_end_name(r.result.epj_end);
  if (r.simulated && r.result.status == Status::ok) {
    if (const std::string why = unmet_requirement(require, r.result); !why.empty()) {
      s.status = kUnmetRequire;
      s.message = why;
      return s;
    }
    s.f = output.get(r.result);
    if (!s.ok()) {
      s.status = "nan_output";
      s.message = std::string(output.name) + " did not happen in this jump";
    }
  }
  return s;
}

// The roots of the study's output for fixed extra values (the trace's), on `threads` threads.
RootReport roots_with(const OptimizeStudy& study, const sweep::PointEvaluator& evaluator, const sweep::PointValues& fixed, int threads) {
  const ZeroCrossingSpec& z = study.zero;
  auto values_at = [&](double x) {
    sweep::PointValues v = fixed;
    v.push_back({z.param.param, x});
    return v;
  };
  const PointFn point = [&](double x) { return sample_of(x, evaluator.evaluate(values_at(x)), *z.output, study.require); };
  const BatchFn batch = [&](const std::vector<double>& xs) {
    std::vector<sweep::PointValues> points;
    for (double x : xs) points.push_back(values_at(x));
    const std::vector<sweep::PointResult> results = evaluator.evaluate(points, threads);
    std::vector<Sample> out;
    for (std::size_t i = 0; i < xs.size(); ++i) out.push_back(sample_of(xs[i], results[i], *z.output, study.require));
    return out;
  };
  RootSettings settings = z.roots;
  settings.threads = threads;
  return find_roots(settings, batch, point);
}

std::string trace_csv(const OptimizeStudy& study, const std::vector<RootReport>& reports) {
  const ZeroCrossingSpec& z = study.zero;
  std::string out = csv_line({z.trace->name, "root", z.param.name, "kind", z.output->name, "bracket_lo", "bracket_hi", "simulations",
                              "failed_scan_points", "message"});
  for (std::size_t t = 0; t < reports.size(); ++t) {
    const std::string tv = format_number(z.trace->values[t]);
    const RootReport& r = reports[t];
    if (r.roots.empty()) {
      out += csv_line({tv, "", "nan", "none", "nan", "nan", "nan", std::to_string(r.simulations), std::to_string(r.failed_scan_points), r.message});
      continue;
    }
    for (std::size_t k = 0; k < r.roots.size(); ++k) {
      const Root& root = r.roots[k];
      out += csv_line({tv, std::to_string(k), format_number(root.value), root_kind_name(root.kind), format_number(root.output),
                       format_number(root.bracket_lo), format_number(root.bracket_hi), std::to_string(root.simulations),
                       std::to_string(r.failed_scan_points), root.message});
    }
  }
  return out;
}

}  // namespace

json run_zero_crossing(const OptimizeStudy& study, const RunSettings& settings) {
  const ZeroCrossingSpec& z = study.zero;
  const sweep::PointEvaluator evaluator(study.model_document, study.model_file, settings.simulate);
  json out = {{"param", name_pointer(study.model_document, z.param.param)}, {"name", z.param.name}, {"output", z.output->name}, {"bounds", {z.param.lo, z.param.hi}}};
  if (!z.trace) {
    const RootReport r = roots_with(study, evaluator, {}, settings.threads);
    out.update(roots_json(r));
    return out;
  }
  // A curve of roots: each trace value is one independent search, so the values run in
  // parallel and each search on one thread.
  const std::vector<double>& values = z.trace->values;
  std::vector<RootReport> reports(values.size());
  std::vector<std::exception_ptr> errors(values.size());
  const auto count = static_cast<std::int64_t>(values.size());
  const int team = settings.threads > 0 ? settings.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(team) if (count > 1 && team > 1)
  for (std::int64_t t = 0; t < count; ++t) {
    const auto k = static_cast<std::size_t>(t);
    try {
      reports[k] = roots_with(study, evaluator, {{z.trace->param, values[k]}}, count > 1 ? 1 : settings.threads);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
  for (std::size_t k = 0; k < errors.size(); ++k)
    if (errors[k]) {
      try {
        std::rethrow_exception(errors[k]);
      } catch (const std::exception& e) {
        throw EvaluationError(z.trace->name + " = " + format_number(values[k]) + ": " + e.what());
      }
    }
  write_file(study.csv, trace_csv(study, reports));
  json trace = json::array();
  long simulations = 0;
  for (std::size_t k = 0; k < reports.size(); ++k) {
    json entry = {{z.trace->name, values[k]}};
    entry.update(roots_json(reports[k]));
    trace.push_back(entry);
    simulations += reports[k].simulations;
  }
  out["trace"] = {{"name", z.trace->name}, {"param", name_pointer(study.model_document, z.trace->param)}, {"values", values}};
  out["csv"] = study.csv;
  out["simulations"] = simulations;
  out["curve"] = trace;
  return out;
}

}  // namespace jumpsim::optim
