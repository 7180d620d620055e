// The optimisation driver on configs/zero_stiffness.json (the efficiency target of issue 4:
// after the scan, each root to |dk| <= 0.01 N/m in <= 30 simulations).
//   ./build/bench/bench_optim --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
//   BM_ZeroStiffness/threads:T  the whole study (64-point scan + refinement) on T threads;
//                               counters: simulations (all), refine_sims (after the scan, per
//                               root), dk (|root - reference root|, N/m)
//   BM_RefineBracket            the refinement of the scan's bracket alone (one thread);
//                               counters: refine_sims, dk
// The reference root is the same bracket refined to xtol_abs 1e-9 N/m.
//
//   BM_CalibratePrototype/threads:T  configs/calibrate_prototype.json (least squares from
//                               configs/prototype_start.json) on T threads; counters:
//                               simulations, objective (issue 18's target: <= 0.660 in <= 34,000
//                               simulations and <= 5 % of the Nelder-Mead fit's 215 s)
#include "optim/drivers.hpp"
#include "optim/roots.hpp"
#include "optim/study.hpp"
#include "sweep/evaluate.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <stdexcept>

namespace {

namespace op = jumpsim::optim;
namespace sw = jumpsim::sweep;

struct Fixture {
  Fixture()
      : study(op::load_optimize_study(std::string(JUMPSIM_SOURCE_DIR) + "/configs/zero_stiffness.json")),
        evaluator(study.model_document, study.model_file) {
    point = [this](double k) {
      const sw::PointResult r = evaluator.evaluate(sw::PointValues{{study.zero.param.param, k}});
      op::Sample s;
      s.x = k;
      if (r.simulated && r.result.status == jumpsim::Status::ok) s.f = study.zero.output->get(r.result);
      else s.status = r.status;
      return s;
    };
    const nlohmann::json result = op::run_zero_crossing(study, {});
    if (result.at("roots").size() != 1) throw std::runtime_error("expected one root in configs/zero_stiffness.json");
    const nlohmann::json& root = result["roots"][0];
    lo = point(root["bracket"][0].get<double>());
    hi = point(root["bracket"][1].get<double>());
    op::RootSettings tight = study.zero.roots;
    tight.xtol_abs = 1e-9;
    reference = op::refine_bracket(tight, lo, hi, point).roots.at(0).value;
  }
  op::OptimizeStudy study;
  sw::PointEvaluator evaluator;
  op::PointFn point;
  op::Sample lo, hi;
  double reference = 0;
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_ZeroStiffness(benchmark::State& state) {
  Fixture& f = fixture();
  op::RunSettings settings;
  settings.threads = static_cast<int>(state.range(0));
  nlohmann::json result;
  for (auto _ : state) result = op::run_zero_crossing(f.study, settings);
  state.counters["simulations"] = result.at("simulations").get<double>();
  state.counters["refine_sims"] = result["roots"][0]["simulations"].get<double>();
  state.counters["dk"] = std::abs(result["roots"][0]["value"].get<double>() - f.reference);
}
BENCHMARK(BM_ZeroStiffness)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RefineBracket(benchmark::State& state) {
  Fixture& f = fixture();
  op::Refinement r;
  for (auto _ : state) r = op::refine_bracket(f.study.zero.roots, f.lo, f.hi, f.point);
  state.counters["refine_sims"] = r.simulations;
  state.counters["dk"] = std::abs(r.roots.at(0).value - f.reference);
}
BENCHMARK(BM_RefineBracket)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CalibratePrototype(benchmark::State& state) {
  static const op::OptimizeStudy study =
      op::load_optimize_study(std::string(JUMPSIM_SOURCE_DIR) + "/configs/calibrate_prototype.json");
  op::RunSettings settings;
  settings.threads = static_cast<int>(state.range(0));
  nlohmann::json result;
  for (auto _ : state) result = op::run_calibrate(study, settings);
  state.counters["simulations"] = result.at("simulations").get<double>();
  state.counters["objective"] = result.at("objective").get<double>();
}
BENCHMARK(BM_CalibratePrototype)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
