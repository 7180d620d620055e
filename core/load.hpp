// Reading a model: JSON file -> validated, immutable Model. Every user error is an
// InputError naming the file, the JSON pointer and what is wrong.
#pragma once

#include "model.hpp"

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <string_view>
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

// Whether `typed` is probably a misspelling of `known` (for "did you mean"): at most 2 edits
// (insert, delete, change, or swap two neighbours), and fewer than the shorter one's length.
bool near_miss(std::string_view typed, std::string_view known);
// The nearest of `known` that `typed` is a near miss of; "" if none.
std::string nearest_key(std::string_view typed, const std::vector<std::string>& known);

// One "--set /pointer=VALUE": the pointer must name an existing value, VALUE is JSON.
struct Override {
  std::string pointer;
  nlohmann::json value;
};
Override parse_override(const std::string& assignment, const std::string& file);
// The reference tokens of a JSON pointer, unescaped ("/a~1b/0" -> {"a/b", "0"}); false if it
// is not one.
bool pointer_tokens(const std::string& pointer, std::vector<std::string>& tokens);
// The pointer with every named element of an array spelt as its index: /bodies/body/mass is
// /bodies/0/mass when bodies[0] has "name": "body" (bodies, joints, springs, stops, couplings;
// a body's points are an object, named already). A number is always an index.
std::string resolve_names(const nlohmann::json& document, const std::string& pointer);
// The other way: every element of an array that has a name of its own spelt by that name
// (/bodies/0/mass -> /bodies/body/mass), as manifests write a pointer.
std::string name_pointer(const nlohmann::json& document, const std::string& pointer);
void apply_override(nlohmann::json& document, const Override& o, const std::string& file);  // by name or index

Model load_model(const nlohmann::json& document, const std::string& file);

// The reader's rules for a number: finite, and positive or not negative where the format
// says so. One definition for load_model and for a patch of a loaded model (patch.hpp).
enum class NumberRule { finite, positive, non_negative };
bool obeys(NumberRule rule, double value);

// What the EPJ's settings (m.epj) derive: its joint's points on the body and the module and
// its spring CD. load_model calls it, and so does a patch of those settings (patch.hpp).
void place_epj(Model& m);
Model load_model_file(const std::string& path, const std::vector<Override>& overrides = {});

// load_model of `base` with the overrides applied, where a failure says what to change: one
// the overrides cause names the override that does (labels[i], e.g. "--set /x=1", or the
// pointer), and an initial pose that does not assemble names a joint angle of /joints that
// makes it assemble (by the joint's name), with its value. Costs extra loads only when
// loading fails.
Model load_model_explained(const nlohmann::json& base, const std::vector<Override>& overrides, const std::vector<std::string>& labels,
                           const std::string& file);

}  // namespace jumpsim
