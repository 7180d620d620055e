// Evaluating a batch of points in memory (no CSV): each point is a list of values set by
// JSON pointer in the study's model document, built and simulated the way run_study builds a
// row's point, in parallel (OpenMP, dynamic schedule). Results come back in the order of the
// points, and each depends only on its own values, so they are the same for any thread count.
// The optimisation driver (optim/) scans and refines through this.
#pragma once

#include "core/load.hpp"
#include "core/model.hpp"
#include "core/outputs.hpp"
#include "engine.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace jumpsim::sweep {

// The values that make one point: pointers that exist in the model document (checked when
// the study was read), each with a value of the model's type.
using PointValues = std::vector<Override>;

struct PointResult {
  std::string status;   // status_name() of the simulation, or kInvalidModel / kInternalError
  std::string message;  // the simulation's message, or why the model was refused
  Result result;        // outputs are NaN unless the point was simulated
  bool simulated = false;
};

// A point's Model from its document: the base document with the point's values set, loaded
// and validated like a model file (load_model). Throws InputError when the values make the
// model invalid. PointEvaluator patches the values into its loaded base model instead where
// it can (patch.hpp), which gives the same model.
Model point_model(const nlohmann::json& base_document, const PointValues& values, const std::string& model_file);

class PointEvaluator {
 public:
  // model_file names the model in messages (as the study wrote it).
  PointEvaluator(nlohmann::json model_document, std::string model_file, SimulateFn simulate = simulate_point);

  // One point in the calling thread; safe to call from several threads at once.
  PointResult evaluate(const PointValues& values) const;
  // Every point, in parallel on `threads` threads (0: OpenMP's default); results in order.
  std::vector<PointResult> evaluate(const std::vector<PointValues>& points, int threads) const;

  const nlohmann::json& model_document() const { return document_; }
  const std::string& model_file() const { return model_file_; }

 private:
  // The base model with the values patched in; nullopt where the patch cannot set them or
  // refuses them (the point's document is loaded then).
  std::optional<Model> patched_model(const PointValues& values) const;

  nlohmann::json document_;
  std::string model_file_;
  SimulateFn simulate_;
  std::optional<Model> base_;  // the document's model, if it loads
};

}  // namespace jumpsim::sweep
