// The sweep engine's throughput and its own cost per point.
//   ./build/bench/bench_sweep --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// The study: the prototype over 201 EPJ stiffnesses x EPJ on/off (402 points; Fig. 5, finer).
//   BM_Throughput/threads:T     the whole engine (load, simulate, CSV) on T threads; items = points
//   BM_EngineOverhead           the engine with the simulation replaced by a stub returning a
//                               stored result: point values, model document, load_model,
//                               row formatting, reorder window, CSV writing
//   BM_LoadModel                load_model alone on the study's point documents
//   BM_PatchModel/...           what the engine does instead: the point's values patched into
//                               the thread's copy of the loaded model (core/patch.hpp);
//                               epj_pin also moves the EPJ's pin (the pose assembled again)
//   BM_Simulate/fresh           a fresh Workspace (and CVODE memory) per point + simulate
//   BM_Simulate/rebound         sweep::simulate_point: the thread's workspace rebound to each
//                               point's model (what the engine does)
//   BM_Simulate/reused          one Workspace per model, reused (the floor: no per-point set-up)
// Engine overhead per point = BM_EngineOverhead + (rebound - reused); its share of a
// simulation is that over BM_Simulate/reused, all per point.
#include "core/load.hpp"
#include "core/patch.hpp"
#include "core/simulate.hpp"
#include "sweep/engine.hpp"
#include "sweep/study.hpp"

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace {

namespace sw = jumpsim::sweep;
using nlohmann::json;

struct Fixture {
  Fixture() {
    dir = std::filesystem::temp_directory_path() / ("jumpsim_bench_sweep_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const json s = {{"model", std::string(JUMPSIM_SOURCE_DIR) + "/configs/prototype.json"},
                    {"sweep",
                     {{"mode", "grid"},
                      {"axes", json::array({{{"name", "epj"}, {"param", "/epj/enabled"}, {"values", {true, false}}},
                                            {{"name", "stiffness"}, {"param", "/epj/stiffness"}, {"linspace", {500, 3000, 201}}}})},
                      {"outputs", {"omega_final", "jump_height", "jump_distance"}}}},
                    {"output", {{"csv", (dir / "bench.csv").string()}}}};
    const std::string path = (dir / "study.json").string();
    std::ofstream(path) << s.dump();
    study = sw::load_study(path);
    // The documents of every point, as the engine builds them.
    std::vector<double> v(study.axes.size());
    for (std::uint64_t i = 0; i < study.points.size(); ++i) {
      json doc = study.model_document;
      study.points.values(i, v.data());
      for (std::size_t a = 0; a < v.size(); ++a)
        doc[study.axis_pointers[a]] = study.axes[a].boolean ? json(v[a] != 0) : json(v[a]);
      documents.push_back(std::move(doc));
    }
  }
  ~Fixture() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  sw::RunOptions options(int threads) const {
    sw::RunOptions o;
    o.csv = study.csv;
    o.threads = threads;
    o.quiet = true;
    return o;
  }
  std::filesystem::path dir;
  sw::Study study;
  std::vector<json> documents;
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_Throughput(benchmark::State& state) {
  const Fixture& f = fixture();
  const sw::RunOptions o = f.options(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(sw::run_study(f.study, o).rows);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.study.points.size()));
}

void BM_EngineOverhead(benchmark::State& state) {
  const Fixture& f = fixture();
  sw::RunOptions o = f.options(1);
  const jumpsim::Result stored = sw::simulate_point(jumpsim::load_model(f.documents[0], "prototype.json"));
  o.simulate = [&stored](const jumpsim::Model&) { return stored; };
  for (auto _ : state) benchmark::DoNotOptimize(sw::run_study(f.study, o).rows);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.study.points.size()));
}

void BM_LoadModel(benchmark::State& state) {
  const Fixture& f = fixture();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(jumpsim::load_model(f.documents[i], "prototype.json").bodies.size());
    i = (i + 1) % f.documents.size();
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_PatchModel(benchmark::State& state, bool pin) {
  const Fixture& f = fixture();
  const jumpsim::Model base = jumpsim::load_model(f.documents[0], "prototype.json");
  std::vector<jumpsim::PatchTarget> targets{{"/epj/stiffness"}, {"/epj/enabled", true}};
  if (pin) targets.insert(targets.end(), {{"/epj/joint_x"}, {"/epj/joint_y"}});
  const jumpsim::ModelPatch patch(base, targets);
  if (!patch.patchable()) throw std::runtime_error("not patchable: " + patch.unpatchable());
  jumpsim::Model m = base;
  std::vector<double> values{0.0, 1.0, base.epj.joint_x, base.epj.joint_y};
  std::size_t i = 0;
  for (auto _ : state) {
    values[0] = 500.0 + 12.5 * static_cast<double>(i % 201);
    values[2] = base.epj.joint_x + 1e-4 * static_cast<double>(i % 2);
    if (!patch.apply(m, values.data())) throw std::runtime_error("a patch refused");
    benchmark::DoNotOptimize(m.initial_q.data());
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}

enum class WorkspaceUse { fresh, rebound, reused };

void BM_Simulate(benchmark::State& state, WorkspaceUse use) {
  const Fixture& f = fixture();
  std::vector<jumpsim::Model> models;
  for (const json& d : f.documents) models.push_back(jumpsim::load_model(d, "prototype.json"));
  std::vector<std::unique_ptr<jumpsim::Workspace>> workspaces;
  for (const jumpsim::Model& m : models) workspaces.push_back(std::make_unique<jumpsim::Workspace>(m));
  std::size_t i = 0;
  for (auto _ : state) {
    switch (use) {
      case WorkspaceUse::fresh: {
        jumpsim::Workspace ws(models[i]);
        benchmark::DoNotOptimize(jumpsim::simulate(models[i], ws).omega_final);
        break;
      }
      case WorkspaceUse::rebound: benchmark::DoNotOptimize(sw::simulate_point(models[i]).omega_final); break;
      case WorkspaceUse::reused: benchmark::DoNotOptimize(jumpsim::simulate(models[i], *workspaces[i]).omega_final); break;
    }
    i = (i + 1) % models.size();
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_Throughput)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_EngineOverhead)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadModel)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PatchModel, spring, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PatchModel, epj_pin, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Simulate, fresh, WorkspaceUse::fresh)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Simulate, rebound, WorkspaceUse::rebound)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Simulate, reused, WorkspaceUse::reused)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK_MAIN();
