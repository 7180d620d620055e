#include "drivers.hpp"
#include "jumpsim_commit.hpp"

namespace jumpsim::optim {

nlohmann::json run_optimize_study(const OptimizeStudy& study, const RunSettings& settings) {
  nlohmann::json out = {{"mode", goal_name(study.goal)}, {"study", study.file}, {"model", study.model_file},
                        {"jumpsim", {{"version", JUMPSIM_VERSION}, {"commit", JUMPSIM_GIT_COMMIT}}}};
  nlohmann::json result;
  switch (study.goal) {
    case Goal::zero_crossing: result = run_zero_crossing(study, settings); break;
    case Goal::minimize:
    case Goal::maximize: result = run_design(study, settings); break;
    case Goal::calibrate: result = run_calibrate(study, settings); break;
  }
  out.update(result);
  out["optimize"] = study.optimize;
  return out;
}

}  // namespace jumpsim::optim
