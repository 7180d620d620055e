// libFuzzer harness: the model loader on arbitrary bytes, and a short simulation of every model
// it accepts. A refused model must be an InputError; any other exception, a crash, a leak,
// undefined behaviour or a hang (libFuzzer's -timeout) is a finding.
//   scripts/fuzz.sh builds it with clang (-DJUMPSIM_FUZZ=ON) and runs it on configs/.
#include "core/load.hpp"
#include "core/simulate.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>

namespace {

// The input as a model file: read_json_file and load_model_file are what a user's file meets.
const std::string& scratch_path() {
  static const std::string path = "/tmp/jumpsim-fuzz-model-" + std::to_string(getpid()) + ".json";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(scratch_path(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  jumpsim::Model model;
  try {
    model = jumpsim::load_model_file(scratch_path());
  } catch (const jumpsim::InputError&) {
    return 0;  // refused, as it should be
  }
  // A short jump: the first 50 ms (stance and take-off) within a small step budget, so that
  // every accepted model is simulated and none can stall the fuzzer.
  model.solver.t_max = std::min(model.solver.t_max, 0.05);
  model.solver.max_steps = std::min(model.solver.max_steps, 20000L);
  model.solver.max_total_steps = std::min(model.solver.max_total_steps, 40000L);
  (void)jumpsim::simulate(model);  // a physically failed run is a result, never an exception
  return 0;
}
