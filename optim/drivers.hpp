// The study's modes bound to the simulator: each turns an OptimizeStudy into plain functions
// for optim/roots and optim/minimize, evaluates points through sweep::PointEvaluator, and
// returns the result JSON (writing the study's CSV and fitted model files).
#pragma once

#include "study.hpp"
#include "sweep/evaluate.hpp"

#include <nlohmann/json.hpp>

#include <atomic>

namespace jumpsim::optim {

struct RunSettings {
  int threads = 0;  // 0: OpenMP's default
  sweep::SimulateFn simulate = sweep::simulate_point;
  const std::atomic<bool>* stop = nullptr;  // minimize / maximize / calibrate: stop, keep the best so far
};

nlohmann::json run_zero_crossing(const OptimizeStudy& study, const RunSettings& settings);
nlohmann::json run_design(const OptimizeStudy& study, const RunSettings& settings);     // minimize / maximize
nlohmann::json run_calibrate(const OptimizeStudy& study, const RunSettings& settings);

// Dispatches on the study's goal; the result JSON starts with "mode", "study" and "model".
nlohmann::json run_optimize_study(const OptimizeStudy& study, const RunSettings& settings);

}  // namespace jumpsim::optim
