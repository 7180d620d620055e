// One full prototype jump at default tolerances, reusing one workspace (as a sweep thread
// does). Target: <= 200 us median on one core.
//   ./build/bench/bench_simulate --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include "core/dynamics.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"

#include <benchmark/benchmark.h>

namespace {

// key: a solver setting set to value (the model's own when null), whether the model file
// has the key or leaves it at its default.
jumpsim::Model prototype(bool epj, const char* key = nullptr, const char* value = nullptr) {
  const std::string path = std::string(JUMPSIM_SOURCE_DIR) + "/configs/prototype.json";
  nlohmann::json doc = jumpsim::read_json_file(path);
  doc["epj"]["enabled"] = epj;
  if (key) doc["solver"][key] = value;
  return jumpsim::load_model(doc, path);
}

void BM_PrototypeJump(benchmark::State& state, bool epj, const char* key, const char* value) {
  const jumpsim::Model model = prototype(epj, key, value);
  jumpsim::Workspace ws(model);
  long rhs = 0, steps = 0;
  for (auto _ : state) {
    jumpsim::Result r = jumpsim::simulate(model, ws);
    benchmark::DoNotOptimize(r.omega_final);
    rhs = r.rhs_evaluations;
    steps = r.steps;
  }
  state.counters["rhs_evals"] = static_cast<double>(rhs);
  state.counters["steps"] = static_cast<double>(steps);
}

void BM_LoadModel(benchmark::State& state) {
  const nlohmann::json doc = jumpsim::read_json_file(std::string(JUMPSIM_SOURCE_DIR) + "/configs/prototype.json");
  for (auto _ : state) benchmark::DoNotOptimize(jumpsim::load_model(doc, "prototype.json").bodies.size());
}

}  // namespace

BENCHMARK_CAPTURE(BM_PrototypeJump, with_epj, true, nullptr, nullptr)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PrototypeJump, without_epj, false, nullptr, nullptr)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PrototypeJump, with_epj_maximal, true, "coordinates", "maximal")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PrototypeJump, without_epj_maximal, false, "coordinates", "maximal")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PrototypeJump, with_epj_adams, true, "method", "adams")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PrototypeJump, without_epj_adams, false, "method", "adams")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LoadModel)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();

namespace {

// The constrained dynamics alone (one right-hand-side evaluation) in the initial stance mode.
void BM_SolveDynamics(benchmark::State& state) {
  const jumpsim::Model model = prototype(true);
  jumpsim::Workspace ws(model);
  const Eigen::VectorXd q = model.initial_q;
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(ws.n, 0.1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(jumpsim::solve_dynamics(ws, q, v));
    benchmark::DoNotOptimize(ws.a.data());
  }
  state.counters["rows"] = ws.layout.rows;
}

}  // namespace

BENCHMARK(BM_SolveDynamics)->Unit(benchmark::kNanosecond);
