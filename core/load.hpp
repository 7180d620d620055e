// Reading a model: JSON file -> validated, immutable Model. Every user error is an
// InputError naming the file, the JSON pointer and what is wrong.
#pragma once

#include "model.hpp"

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace jumpsim {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string pointer, std::string what);
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string file_, pointer_, detail_;
};

// Parses a JSON file, comments (// and /* */) allowed; a missing file or a syntax error is an
// InputError.
nlohmann::json read_json_file(const std::string& path);

// One "--set /pointer=VALUE": the pointer must name an existing value, VALUE is JSON.
struct Override {
  std::string pointer;
  nlohmann::json value;
};
Override parse_override(const std::string& assignment, const std::string& file);
void apply_override(nlohmann::json& document, const Override& o, const std::string& file);

Model load_model(const nlohmann::json& document, const std::string& file);
Model load_model_file(const std::string& path, const std::vector<Override>& overrides = {});

}  // namespace jumpsim
