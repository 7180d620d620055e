// libFuzzer harness: the sweep and optimisation study readers on arbitrary bytes, beside a copy
// of the prototype that "model": "prototype.json" finds. A refused study must be an
// InputError; any other exception, a crash, a leak, undefined behaviour or a hang is a finding.
// Reading a study creates the folders of its outputs, so the input's "output" block is pointed
// into the scratch folder before it is read (a fuzzed absolute path would make folders
// anywhere).
//   scripts/fuzz.sh builds it with clang (-DJUMPSIM_FUZZ=ON) and runs it on configs/.
#include "core/load.hpp"
#include "optim/study.hpp"
#include "sweep/study.hpp"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#ifndef JUMPSIM_PROTOTYPE
#error "JUMPSIM_PROTOTYPE: the path of configs/prototype.json"
#endif

namespace {

const std::string& scratch_dir() {
  static const std::string dir = [] {
    const std::string d = "/tmp/jumpsim-fuzz-study-" + std::to_string(getpid());
    std::filesystem::create_directories(d);
    std::filesystem::copy_file(JUMPSIM_PROTOTYPE, d + "/prototype.json", std::filesystem::copy_options::overwrite_existing);
    return d;
  }();
  return dir;
}

std::string contained(const std::string& bytes) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::exception&) {
    return bytes;  // not JSON: the readers refuse it themselves
  }
  if (!doc.is_object() || !doc.contains("output")) return bytes;
  doc["output"] = {{"csv", scratch_dir() + "/out/o.csv"}};
  if (doc.value("optimize", nlohmann::json()).is_object() && doc["optimize"].value("mode", "") == "calibrate")
    doc["output"]["model"] = scratch_dir() + "/out/m.json";
  return doc.dump();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch_dir() + "/study.json";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << contained(std::string(reinterpret_cast<const char*>(data), size));
  }
  try {
    (void)jumpsim::sweep::load_study(path);
  } catch (const jumpsim::InputError&) {
  }
  try {
    (void)jumpsim::optim::load_optimize_study(path);
  } catch (const jumpsim::InputError&) {
  }
  return 0;
}
