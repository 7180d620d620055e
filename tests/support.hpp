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
// configs/alternatives/prototype_compression.json: a committed model that the engine tests written
// on it keep using (a spring preloaded in compression: stiff springs throw the module onto its
// opening stop, no_relock, failed scan points), while configs/prototype.json changes with each
// calibration.
nlohmann::json compression_prototype_document();
Model model_from(const nlohmann::json& document, const std::string& name = "test.json");
// A 2 kg, 20 cm x 10 cm box standing on its foot, a point of its bottom edge 2 cm right of
// its centre; its outline corners are its contacts.
nlohmann::json box_document();

// A whole file's text ("" if it cannot be read).
std::string slurp(const std::string& path);

// Writes text to a fresh temporary file and returns its path.
std::string write_temp(const std::string& text, const std::string& suffix = ".json");

// The document with the value at `pointer` (by name or index, as --set) set (created if its
// parent exists) or removed (it must exist).
nlohmann::json with(nlohmann::json doc, const std::string& pointer, const nlohmann::json& value);
nlohmann::json without(nlohmann::json doc, const std::string& pointer);
// The same model with its EPJ module's frame origin at O (no epj.module_origin): the module's
// com, points and outline re-expressed from O, so the robot itself does not change.
nlohmann::json without_module_origin(nlohmann::json doc);
// The same model without its stops on the EPJ's opening (joint "epj").
nlohmann::json without_opening_stops(nlohmann::json doc);

// The prototype as text, with the value at `pointer` replaced by a raw literal (JSON that
// nlohmann cannot produce, like 1e999 or NaN).
std::string prototype_text_with_literal(const std::string& pointer, const std::string& literal);

// A temporary file removed at the end of the test.
struct TempFile {
  explicit TempFile(const std::string& text, const std::string& suffix = ".json") : path(write_temp(text, suffix)) {}
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::string path;
};

// A fresh temporary folder, removed with everything in it at the end of the test.
struct TempDir {
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const;
  // Writes text to name (creating its folders) and returns its path.
  std::string write(const std::string& name, const std::string& text) const;
  std::string path;
};

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};
// Runs the jumpsim executable with these arguments (no shell), capturing stdout and stderr.
CliResult run_cli(const std::vector<std::string>& args);

}  // namespace jumpsim::test
