// Shared helpers for the test executables.
#pragma once

#include "core/load.hpp"
#include "core/model.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace jumpsim::test {

std::string source_path(const std::string& relative);  // path inside the repository
nlohmann::json read_document(const std::string& relative);
nlohmann::json prototype_document();
Model model_from(const nlohmann::json& document, const std::string& name = "test.json");

// Writes text to a fresh temporary file and returns its path.
std::string write_temp(const std::string& text, const std::string& suffix = ".json");

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};
// Runs the jumpsim executable with these arguments (no shell), capturing stdout and stderr.
CliResult run_cli(const std::vector<std::string>& args);

}  // namespace jumpsim::test
