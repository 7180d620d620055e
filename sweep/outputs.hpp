// What a sweep row can report: the named fields of core's Result, one derived value
// (no_flip), and the row statuses (the simulator's plus the sweep's own two).
#pragma once

#include "core/outputs.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace jumpsim::sweep {

// Statuses a row can have besides the simulator's own (core/outputs.hpp, status_name()).
inline constexpr const char* kInvalidModel = "invalid_model";    // the point's model failed validation
inline constexpr const char* kInternalError = "internal_error";  // the simulator threw (a bug); the study goes on

// Display order of statuses in summaries; statuses not listed here follow alphabetically.
const std::vector<std::string>& status_order();

enum class OutputKind { number, boolean, category };

struct OutputField {
  const char* name;
  OutputKind kind;
  // NaN when the quantity did not happen; booleans are 0 or 1, a category the index of its
  // name in `categories`.
  double (*get)(const Result&);
  const std::vector<std::string>* categories = nullptr;
};

// An output's value as the CSV writes it: core's format_number, true/false, or the category's
// name ("nan" for NaN in every kind).
std::string output_text(const OutputField& f, double value);
// The value a CSV cell stands for (the inverse of output_text; NaN if it is none of them).
double output_value(const OutputField& f, std::string_view cell);

// Every output a study may ask for, in documentation order. "no_flip" is derived:
// |landing_pitch| < pi/2 (true/false), NaN when the robot did not land. "epj_end" is how the
// EPJ ended (shut, relocked, on_stop, open; NaN without an EPJ), "relocked" whether it
// relocked in flight.
const std::vector<OutputField>& output_fields();
const OutputField* find_output(std::string_view name);  // nullptr if unknown
std::string known_output_names();                       // "a, b, c" for messages

inline constexpr const char* kNoFlip = "no_flip";
inline constexpr const char* kEpjEnd = "epj_end";

}  // namespace jumpsim::sweep
