// A study file: which model, what is fixed ("set"), what is swept ("sweep") and where the
// rows go ("output"). load_study() checks everything before anything is simulated; every
// problem is an InputError naming the study file (or the model file) and the JSON pointer.
//
//   { "description": "...",                      optional
//     "model": "prototype.json",                  relative to the study file's folder
//     "set": { "/epj/enabled": true },            optional; JSON pointer -> value (same type)
//     "sweep": { "mode": "grid" | "zip" | "random" | "lhs",
//                "axes": [ { "name": "k", "param": "/epj/stiffness", "linspace": [500, 3000, 51] } ],
//                "samples": 1000, "seed": 7,      random and lhs only (seed defaults to 0)
//                "outputs": ["omega_final", "jump_height"] },
//     "output": { "csv": "results/k.csv" } }      optional; relative to the working directory,
//                                                 default results/<study file stem>.csv
//
// An axis has a name (its CSV column), a param (a numeric or boolean value of the model)
// and exactly one of: "values": [...] (numbers or booleans, like the model's value),
// "linspace": [first, last, n], "logspace": [first, last, n] (geometric, first, last > 0),
// "range": [first, last, step] (last included when it falls on the step) for grid and zip;
// "uniform": [lo, hi] or "normal": {"mean": m, "sd": s} for random and lhs ("mean" defaults
// to the model's value, so a study of manufacturing scatter follows the design it perturbs;
// the resolved study records the mean used).
#pragma once

#include "outputs.hpp"
#include "points.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace jumpsim::sweep {

struct Study {
  std::string file;        // the study file, as given
  std::string model_file;  // "model" as written: names the model in row messages (independent of the cwd)
  std::string model_path;  // "model" resolved against the study's folder
  nlohmann::json model_document;  // the model after "set"
  Mode mode = Mode::grid;
  std::vector<Axis> axes;
  std::vector<nlohmann::json::json_pointer> axis_pointers;  // Axis::param, parsed
  std::uint64_t samples = 0, seed = 0;
  std::vector<const OutputField*> outputs;
  std::string csv;              // output path relative to the working directory
  PointSet points;
  nlohmann::json resolved;      // what determines the rows, canonical (hashed; stored in the manifest)
  std::string hash;             // fnv1a64 of resolved.dump(), 16 hex digits
};

Study load_study(const std::string& path);

// The smallest and largest value an axis takes over the study's points.
struct AxisExtremes {
  double lo, hi;
};
AxisExtremes axis_extremes(const Study& study, std::size_t axis);

// The model (after "set") loads and assembles at every axis's extreme values, one axis at a
// time (jumpsim validate); else an InputError at the axis in the study that says which value
// fails, why, and (core's load_model_explained) which joint angle would make it assemble.
void check_axis_extremes(const Study& study);

// The points of a study from its resolved JSON (a manifest's "study", as Study::resolved
// writes it), so that a merge can check each row against its index; an InputError at
// `where` in `file` if it is not one.
PointSet resolved_points(const nlohmann::json& resolved, const std::string& file, const std::string& where);

// FNV-1a, 64 bits, as 16 lower-case hex digits.
std::string fnv1a64_hex(std::string_view bytes);

}  // namespace jumpsim::sweep
