#include "evaluate.hpp"

#include "outputs.hpp"

#include "core/patch.hpp"

#include <omp.h>

#include <cstdint>
#include <exception>
#include <optional>

namespace jumpsim::sweep {

Model point_model(const nlohmann::json& base_document, const PointValues& values, const std::string& model_file) {
  nlohmann::json document = base_document;
  for (const Override& v : values) apply_override(document, v, model_file);
  return load_model(document, model_file);
}

PointEvaluator::PointEvaluator(nlohmann::json model_document, std::string model_file, SimulateFn simulate)
    : document_(std::move(model_document)), model_file_(std::move(model_file)), simulate_(std::move(simulate)) {
  try {
    base_.emplace(load_model(document_, model_file_));
  } catch (const std::exception&) {
    // Every point loads the document then, and reports why it does not load.
  }
}

std::optional<Model> PointEvaluator::patched_model(const PointValues& values) const {
  if (!base_) return std::nullopt;
  std::vector<PatchTarget> targets;
  std::vector<double> numbers;
  for (const Override& v : values) {
    if (!v.value.is_number() && !v.value.is_boolean()) return std::nullopt;
    targets.push_back({resolve_names(document_, v.pointer), v.value.is_boolean()});
    numbers.push_back(v.value.is_boolean() ? double(v.value.get<bool>()) : v.value.get<double>());
  }
  const ModelPatch patch(*base_, targets);
  if (!patch.patchable()) return std::nullopt;
  std::optional<Model> model(*base_);
  if (!patch.apply(*model, numbers.data())) return std::nullopt;
  return model;
}

PointResult PointEvaluator::evaluate(const PointValues& values) const {
  PointResult out;
  std::optional<Model> model;
  try {
    model = patched_model(values);
    if (!model) model.emplace(point_model(document_, values, model_file_));
  } catch (const InputError& e) {
    out.status = kInvalidModel;
    out.message = e.what();
    return out;
  } catch (const std::exception& e) {
    out.status = kInternalError;
    out.message = std::string("loading the model: ") + e.what();
    return out;
  }
  try {
    out.result = simulate_(*model);
    out.simulated = true;
    out.status = status_name(out.result.status);
    out.message = out.result.message;
  } catch (const std::exception& e) {
    out.result = Result{};
    out.status = kInternalError;
    out.message = e.what();
  }
  return out;
}

std::vector<PointResult> PointEvaluator::evaluate(const std::vector<PointValues>& points, int threads) const {
  std::vector<PointResult> results(points.size());
  const auto count = static_cast<std::int64_t>(points.size());
  const int team = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(team) if (count > 1 && team > 1)
  for (std::int64_t i = 0; i < count; ++i) results[static_cast<std::size_t>(i)] = evaluate(points[static_cast<std::size_t>(i)]);
  return results;
}

}  // namespace jumpsim::sweep
