// Reading study files (sweep and optimisation studies share the format's first half): one
// JSON object at a time, keys read by name and any key left unread an error, plus the
// "model" and "set" blocks every study has. Every problem is an InputError naming the study
// file and the JSON pointer.
#pragma once

#include "core/load.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace jumpsim::sweep {

std::string join(const std::string& pointer, const std::string& key);  // RFC 6901 escaping
std::string join(const std::string& pointer, std::size_t index);

// "number" for every JSON number (integer or not), else nlohmann's type name.
std::string category(const nlohmann::json& j);

double finite_number(const nlohmann::json& v, const std::string& file, const std::string& pointer);
std::uint64_t whole_number(const nlohmann::json& v, const std::string& file, const std::string& pointer, std::uint64_t min,
                           std::uint64_t max);

class StudyReader {
 public:
  StudyReader(const nlohmann::json& j, std::string pointer, const std::string& file);

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string at(const std::string& key) const { return join(pointer_, key); }
  const std::string& pointer() const { return pointer_; }
  const std::string& file() const { return file_; }
  bool has(const std::string& key) const { return j_.contains(key); }

  const nlohmann::json* optional(const std::string& key);
  const nlohmann::json& required(const std::string& key);
  std::string string(const std::string& key, bool required_key = true);  // non-empty; "" when absent and optional
  const nlohmann::json& array(const std::string& key);                   // non-empty
  double number(const std::string& key);
  double number(const std::string& key, double fallback);
  double positive(const std::string& key, double fallback);
  std::uint64_t whole(const std::string& key, std::uint64_t fallback, std::uint64_t min, std::uint64_t max);
  double finite(const nlohmann::json& v, const std::string& where) const { return finite_number(v, file_, where); }
  void finish() const;  // any key not read is an error

 private:
  const nlohmann::json& j_;
  std::string pointer_;
  const std::string& file_;
  std::set<std::string> used_;
};

// The "model" (a path relative to the study's folder) and "set" (JSON pointer -> value of the
// model value's type) of a study, read from its root object.
struct StudyModel {
  std::string model_file;          // as written in the study
  std::string model_path;          // resolved against the study's folder
  nlohmann::json model_document;   // after "set"
  std::vector<std::string> set_pointers;
};
StudyModel read_study_model(StudyReader& root);

// The model value a pointer names, or an InputError at `where` in the study.
const nlohmann::json& model_value(const StudyModel& m, const nlohmann::json& document, const std::string& pointer,
                                  const std::string& study_file, const std::string& where);

// Applies a "set"-like block (at `where` in the study) to `document`, checking each pointer
// exists and each value has the model value's type; returns the assignments in order.
std::vector<Override> read_assignments(const StudyModel& m, const nlohmann::json& set, const std::string& where,
                                       const std::string& study_file, nlohmann::json& document);

// The document (the model with `pointers` assigned by the block at `set_at`) must load; an
// error caused by one of the assignments points at it in the study.
void check_loads(const StudyModel& m, const nlohmann::json& document, const std::vector<std::string>& pointers,
                 const std::string& set_at, const std::string& study_file);

}  // namespace jumpsim::sweep
