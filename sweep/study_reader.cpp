#include "study_reader.hpp"

#include "core/outputs.hpp"

#include <cmath>
#include <filesystem>

namespace jumpsim::sweep {

using nlohmann::json;

std::string join(const std::string& pointer, const std::string& key) { return (json::json_pointer(pointer) / key).to_string(); }
std::string join(const std::string& pointer, std::size_t i) { return (json::json_pointer(pointer) / i).to_string(); }

std::string category(const json& j) { return j.is_number() ? "number" : j.type_name(); }

double finite_number(const json& v, const std::string& file, const std::string& pointer) {
  if (!v.is_number()) throw InputError(file, pointer, "expected a number, got " + std::string(v.type_name()));
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(file, pointer, "must be finite");
  return d;
}

std::uint64_t whole_number(const json& v, const std::string& file, const std::string& pointer, std::uint64_t min,
                           std::uint64_t max) {
  const std::string range = "a whole number from " + std::to_string(min) + " to " + std::to_string(max);
  if (v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0)) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u < min || u > max) throw InputError(file, pointer, "must be " + range + ", got " + v.dump());
    return u;
  }
  if (v.is_number()) {
    const double d = v.get<double>();
    if (d == std::floor(d) && d >= static_cast<double>(min) && d <= static_cast<double>(max) && d < 0x1p53)
      return static_cast<std::uint64_t>(d);
  }
  throw InputError(file, pointer, "must be " + range + ", got " + v.dump());
}

StudyReader::StudyReader(const json& j, std::string pointer, const std::string& file)
    : j_(j), pointer_(std::move(pointer)), file_(file) {
  if (!j.is_object()) fail("", "expected an object, got " + std::string(j.type_name()));
}

void StudyReader::fail(const std::string& key, const std::string& what) const {
  throw InputError(file_, key.empty() ? pointer_ : at(key), what);
}

const json* StudyReader::optional(const std::string& key) {
  used_.insert(key);
  const auto it = j_.find(key);
  return it == j_.end() ? nullptr : &*it;
}

const json& StudyReader::required(const std::string& key) {
  const json* v = optional(key);
  if (!v) {
    // A misspelt key explains the missing one: the typo is the error to fix.
    for (const auto& [typed, value] : j_.items())
      if (!used_.count(typed) && near_miss(typed, key)) fail(typed, "unknown key; did you mean \"" + key + "\"?");
    fail(key, "missing required value");
  }
  return *v;
}

std::string StudyReader::string(const std::string& key, bool required_key) {
  const json* v = required_key ? &required(key) : optional(key);
  if (!v) return "";
  if (!v->is_string()) fail(key, "expected a string, got " + std::string(v->type_name()));
  if (v->get<std::string>().empty()) fail(key, "must not be empty");
  return v->get<std::string>();
}

const json& StudyReader::array(const std::string& key) {
  const json& v = required(key);
  if (!v.is_array()) fail(key, "expected an array, got " + std::string(v.type_name()));
  if (v.empty()) fail(key, "must not be empty");
  return v;
}

double StudyReader::number(const std::string& key) { return finite(required(key), at(key)); }

double StudyReader::number(const std::string& key, double fallback) {
  const json* v = optional(key);
  return v ? finite(*v, at(key)) : fallback;
}

double StudyReader::positive(const std::string& key, double fallback) {
  const double d = number(key, fallback);
  if (!(d > 0)) fail(key, "must be > 0, got " + format_number(d));
  return d;
}

std::uint64_t StudyReader::whole(const std::string& key, std::uint64_t fallback, std::uint64_t min, std::uint64_t max) {
  const json* v = optional(key);
  return v ? whole_number(*v, file_, at(key), min, max) : fallback;
}

void StudyReader::finish() const {
  for (const auto& [key, value] : j_.items()) {
    if (used_.count(key)) continue;
    std::vector<std::string> absent;
    for (const std::string& known : used_)
      if (!j_.contains(known)) absent.push_back(known);
    if (const std::string known = nearest_key(key, absent); !known.empty()) fail(key, "unknown key; did you mean \"" + known + "\"?");
    fail(key, "unknown key");
  }
}

StudyModel read_study_model(StudyReader& root) {
  StudyModel m;
  const std::string& file = root.file();
  m.model_file = root.string("model");
  const std::filesystem::path model(m.model_file);
  m.model_path = model.is_absolute() ? model.string() : (std::filesystem::path(file).parent_path() / model).string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(m.model_path, ec))
    root.fail("model", "cannot open the model file " + m.model_path + " (a path relative to the study's folder)");
  m.model_document = read_json_file(m.model_path);  // a broken model names its own file
  if (!m.model_document.is_object()) root.fail("model", "the model file does not hold a JSON object");
  if (const json* set = root.optional("set"))
    for (const Override& o : read_assignments(m, *set, "/set", file, m.model_document)) m.set_pointers.push_back(o.pointer);
  check_loads(m, m.model_document, m.set_pointers, "/set", file);
  return m;
}

const json& model_value(const StudyModel& m, const json& document, const std::string& pointer, const std::string& study_file,
                        const std::string& where) {
  json::json_pointer parsed;
  try {
    parsed = json::json_pointer(pointer);
  } catch (const json::exception&) {
    throw InputError(study_file, where, "'" + pointer + "' is not a JSON pointer (like /epj/stiffness)");
  }
  bool found = false;
  try {
    found = !pointer.empty() && document.contains(parsed);
  } catch (const json::exception&) {
  }
  if (!found) throw InputError(study_file, where, "the model (" + m.model_file + ") has no value at " + pointer);
  return document.at(parsed);
}

std::vector<Override> read_assignments(const StudyModel& m, const json& set, const std::string& where, const std::string& study_file,
                                       json& document) {
  StudyReader r(set, where, study_file);
  std::vector<Override> out;
  for (const auto& [written, value] : set.items()) {
    r.optional(written);
    const std::string pointer = resolve_names(document, written);  // by name or index
    const json& target = model_value(m, document, pointer, study_file, r.at(written));
    if (category(target) != category(value))
      r.fail(written, "expected a " + category(target) + " like the model's value, got " + std::string(value.type_name()));
    out.push_back({pointer, value});
    document[json::json_pointer(pointer)] = value;
  }
  return out;
}

void check_loads(const StudyModel& m, const json& document, const std::vector<std::string>& pointers, const std::string& set_at,
                 const std::string& study_file) {
  try {
    (void)load_model(document, m.model_path);
  } catch (const InputError& e) {
    const std::string at = resolve_names(document, e.pointer());  // the message's is by name, the set's by index
    for (const std::string& p : pointers)
      if (at == p || at.rfind(p + "/", 0) == 0)
        throw InputError(study_file, join(set_at, p), "the model does not accept this value: " + e.detail());
    if (pointers.empty()) throw;
    throw InputError(e.file(), e.pointer(), e.detail() + " (with the \"set\" of " + study_file + ")");
  }
}

}  // namespace jumpsim::sweep
