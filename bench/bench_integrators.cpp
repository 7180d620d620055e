// The two explicit Dormand-Prince 5(4) integrators issue 22 weighed, on the same right-hand
// side: the prototype's stance (EPJ shut, foot pinned) from rest over its first 10 ms, no
// events, at the model's tolerances. jumpsim's (core/explicit_rk.hpp: Boost.Odeint's stepper,
// compiled with the project's flags) against SUNDIALS ARKODE's ERKStep with the same tableau,
// as Debian builds it (without optimisation).
//   ./build/bench/bench_integrators --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "core/dynamics.hpp"
#include "core/explicit_rk.hpp"
#include "core/load.hpp"
#include "core/workspace.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <benchmark/benchmark.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace {

constexpr double kSpan = 0.010;  // s

struct Stance {
  jumpsim::Model model = jumpsim::load_model_file(std::string(JUMPSIM_SOURCE_DIR) + "/configs/prototype.json");
  jumpsim::Workspace ws{model};
  std::vector<double> y0, atol;

  Stance() {
    const int n = ws.n;
    y0.assign(2 * n, 0.0);
    for (int i = 0; i < n; ++i) y0[i] = model.initial_q[i];
    atol.assign(2 * n, model.solver.atol_position);
    for (int i = n; i < 2 * n; ++i) atol[i] = model.solver.atol_velocity;
  }

  int rhs(const double* y, double* ydot) {
    const int n = ws.n;
    ws.q = Eigen::Map<const Eigen::VectorXd>(y, n);
    ws.v = Eigen::Map<const Eigen::VectorXd>(y + n, n);
    if (!jumpsim::solve_dynamics(ws, ws.q, ws.v)) return 1;
    for (int i = 0; i < n; ++i) {
      ydot[i] = ws.v[i];
      ydot[n + i] = ws.a[i];
    }
    return 0;
  }
};

void check(int flag, const char* function) {
  if (flag < 0) throw std::runtime_error(std::string(function) + " failed with flag " + std::to_string(flag));
}

void BM_StanceBoostDopri5(benchmark::State& state) {
  Stance s;
  jumpsim::DormandPrince rk;
  rk.resize(static_cast<int>(s.y0.size()), 0);
  rk.set_functions([](double, const double* y, double* ydot, void* user) { return static_cast<Stance*>(user)->rhs(y, ydot); },
                   nullptr, &s);
  rk.set_tolerances(s.model.solver.rtol, s.atol.data(), 0.0);
  std::vector<double> y(s.y0.size());
  for (auto _ : state) {
    rk.reinit(0.0, s.y0.data());
    double t = 0;
    while (rk.advance(kSpan, t, y.data()) == jumpsim::RkFlag::step) {
    }
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["steps"] = static_cast<double>(rk.steps());
  state.counters["rhs_evals"] = static_cast<double>(rk.rhs_evaluations());
}

int arkode_rhs(realtype, N_Vector y, N_Vector ydot, void* user) {
  return static_cast<Stance*>(user)->rhs(N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

void BM_StanceArkodeErkStep(benchmark::State& state) {
  Stance s;
  SUNContext ctx = nullptr;
  check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
  const auto size = static_cast<sunindextype>(s.y0.size());
  N_Vector y = N_VNew_Serial(size, ctx), atol = N_VNew_Serial(size, ctx);
  std::copy(s.atol.begin(), s.atol.end(), N_VGetArrayPointer(atol));
  std::copy(s.y0.begin(), s.y0.end(), N_VGetArrayPointer(y));
  void* mem = ERKStepCreate(arkode_rhs, 0.0, y, ctx);
  if (!mem) throw std::runtime_error("ERKStepCreate failed");
  check(ERKStepSetUserData(mem, &s), "ERKStepSetUserData");
  check(ERKStepSetTableNum(mem, ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
  check(ERKStepSVtolerances(mem, s.model.solver.rtol, atol), "ERKStepSVtolerances");
  check(ERKStepSetMaxNumSteps(mem, 100000), "ERKStepSetMaxNumSteps");
  long steps = 0, rhs = 0;
  for (auto _ : state) {
    std::copy(s.y0.begin(), s.y0.end(), N_VGetArrayPointer(y));
    check(ERKStepReInit(mem, arkode_rhs, 0.0, y), "ERKStepReInit");
    check(ERKStepSetStopTime(mem, kSpan), "ERKStepSetStopTime");
    double t = 0;
    check(ERKStepEvolve(mem, kSpan, y, &t, ARK_NORMAL), "ERKStepEvolve");
    benchmark::DoNotOptimize(N_VGetArrayPointer(y));
  }
  check(ERKStepGetNumSteps(mem, &steps), "ERKStepGetNumSteps");
  check(ERKStepGetNumRhsEvals(mem, &rhs), "ERKStepGetNumRhsEvals");
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["rhs_evals"] = static_cast<double>(rhs);
  ERKStepFree(&mem);
  N_VDestroy(y);
  N_VDestroy(atol);
  SUNContext_Free(&ctx);
}

}  // namespace

BENCHMARK(BM_StanceBoostDopri5)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StanceArkodeErkStep)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
