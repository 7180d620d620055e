// An optimisation study: the sweep's study format ("model", "set") with an "optimize" block
// instead of "sweep". load_optimize_study() checks everything before anything is simulated
// (unknown keys, pointers, bounds, outputs, NLopt algorithm names and whether the algorithm
// takes this problem, output files); every problem is an InputError naming the study file
// and the JSON pointer (exit 2).
//
//   { "model": "prototype.json", "set": { "/epj/enabled": true },
//     "optimize": { "mode": "zero_crossing" | "minimize" | "maximize" | "calibrate", ... },
//     "output": { "csv": "...", "model": "..." } }     optional
//
// zero_crossing: "param", "bounds": [lo, hi], "output", "scan" (points, default 64),
//   "xtol_abs" (default 1e-9 (hi - lo)), "algorithm" (default LN_BOBYQA), "max_evaluations"
//   (per root, default 100), "touch_tol" (default 1e-9), "jump_factor" (default 10),
//   "max_consecutive_failures" (default 5), "name" (default: the pointer's last token);
//   optional "trace": { "name", "param", "values" | "linspace": [first, last, n] } finds the
//   roots for every value of a second parameter, into output.csv (default results/<stem>.csv).
// minimize / maximize: "parameters": [{ "name", "param", "bounds", "start" }], "objective"
//   (an output), "constraints": [{ "output", "min" | "max" | "abs_max" }], and the search keys.
// calibrate: "parameters", "cases": [{ "name", "set": {...} }] (default one case, the model
//   itself), "targets": [{ "case", "output", "value", "weight" (default 1) }], search keys;
//   minimises sum weight (output - value)^2 and writes the fitted model to output.model
//   (default results/<stem>.model.json).
//   "algorithm" may also name a Ceres trust region ("levenberg_marquardt", "dogleg",
//   "subspace_dogleg"): then "jacobian": { "differences": "forward" | "central", "relative_step"
//   (default 1e-6 of each parameter's bound width) }, "stop": { "max_iterations" (per start,
//   default 100), "function_tolerance", "gradient_tolerance", "parameter_tolerance",
//   "initial_trust_region_radius" }, "rank_tol" (default 1e-6), "starts", "seed", "start_spread";
//   every parameter's start must lie within its bounds.
// Search keys: "algorithm" (default LN_COBYLA with constraints, else LN_BOBYQA),
//   "local_algorithm" (for AUGLAG and MLSL, default LN_BOBYQA), "starts" (default 1), "seed"
//   (default 0), "start_spread", "restarts" (default 0), "stop": { "maxeval" (per start, default 200), "maxtime", "xtol_rel"
//   (default 1e-4), "xtol_abs" (a number or one per parameter), "ftol_rel", "ftol_abs",
//   "stopval" }, "constraint_tol" (default 1e-8), "failures": { "penalty",
//   "max_consecutive" (default 10) }; the history of every evaluation goes to output.csv
//   (default results/<stem>.history.csv).
// Every mode: "require": { output: value } (booleans and categories: "relocked", "no_flip",
//   "epj_end"), outcomes a point (every case of a calibration) must have to count.
#pragma once

#include "core/load.hpp"
#include "nlopt_checked.hpp"
#include "roots.hpp"
#include "sweep/outputs.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace jumpsim::optim {

enum class Goal { zero_crossing, minimize, maximize, calibrate };
const char* goal_name(Goal g);

struct Parameter {
  std::string name;   // column of the history and trace CSVs, key of the result JSON
  std::string param;  // JSON pointer into the model (a number)
  double lo = 0, hi = 0;
  double start = 0;   // the model's value, or "start"; the middle of the bounds if the model's value is outside them
};

struct Trace {
  std::string name, param;
  std::vector<double> values;
};

struct ZeroCrossingSpec {
  Parameter param;  // start unused
  const sweep::OutputField* output = nullptr;
  RootSettings roots;  // lo, hi from param; threads set by the command
  std::optional<Trace> trace;
};

// g(x) = y - bound <= 0 (max) or bound - y <= 0 (min); "abs_max": a gives max a and min -a.
struct Constraint {
  const sweep::OutputField* output = nullptr;
  bool is_max = true;
  double bound = 0;
  std::string text;  // "omega_final <= 0.05"
};

// "require": { "relocked": true, "epj_end": "on_stop" }: outcomes a point must have. A point
// without them fails (status "unmet_require") like one whose asked outputs are undefined; by
// default only those and the failure statuses fail a point, whatever the EPJ did.
struct Requirement {
  const sweep::OutputField* output = nullptr;  // a boolean or a category
  double value = 0;                            // as output->get gives it
  std::string text;                            // "relocked = true"
};
inline constexpr const char* kUnmetRequire = "unmet_require";
// "" if r meets every requirement, else why not ("relocked is false, required true").
std::string unmet_requirement(const std::vector<Requirement>& require, const Result& r);

struct FailurePolicy {
  std::optional<double> penalty;  // objective at a failed point (minimisation sense); default: worst seen + its spread
  int max_consecutive = 10;       // forced stop after this many failed simulations in a row
};

struct SearchSpec {
  std::vector<Parameter> parameters;
  nlopt_algorithm algorithm = NLOPT_LN_BOBYQA;
  std::optional<nlopt_algorithm> local_algorithm;
  std::uint64_t starts = 1, seed = 0;
  // Starts 1.. draw each parameter uniformly in its bounds (0), or, with a spread s in (0, 1],
  // in a box of s x the bounds' width centred on start 0's point (clipped to the bounds): a
  // local multi-start around a start that is known to work.
  double start_spread = 0;
  // A local search that has converged is started again from its best point, with a fresh
  // initial step, up to `restarts` times while that improves the objective: Nelder-Mead's
  // simplex collapses early in many dimensions, and a restart is the standard remedy.
  int restarts = 0;
  StopCriteria stop;  // per round (the first and each restart)
  double constraint_tol = 1e-8;
  FailurePolicy failures;
};

struct MinimizeSpec {
  const sweep::OutputField* objective = nullptr;
  std::vector<Constraint> constraints;
};

struct Case {
  std::string name;
  std::vector<Override> set;         // on top of the study's "set"
  std::vector<Requirement> require;  // on top of the study's "require"
};

// "value": the output should equal it; "min" / "max": a one-sided target, free on its side of
// the bound (a sign the paper states without a number, e.g. a backward flip at high stiffness).
enum class TargetSide { equal, at_least, at_most };
// The study's key for each side ("value", "min", "max"), as the result's residual table says it.
const char* target_side_key(TargetSide side);

struct Target {
  std::size_t case_index = 0;
  const sweep::OutputField* output = nullptr;
  TargetSide side = TargetSide::equal;
  double value = 0, weight = 1;  // value: the target value or the bound
};

// The target's residual: output - value, or, one-sided, its violation of the bound (0 when met).
double target_residual(const Target& t, double output);

// The trust-region strategies of Ceres Solver a calibration may use instead of an NLopt
// algorithm ("algorithm": "levenberg_marquardt", "dogleg" or "subspace_dogleg").
enum class TrustRegion { levenberg_marquardt, dogleg, subspace_dogleg };
const char* trust_region_name(TrustRegion t);
std::optional<TrustRegion> trust_region_from_name(const std::string& name);
std::string trust_region_names();  // "levenberg_marquardt, dogleg, subspace_dogleg"

enum class Differences { forward, central };
const char* differences_name(Differences d);

// A least-squares calibration on Ceres (optim/least_squares.hpp). The solver works in each
// parameter's bound-normalised coordinate u = (x - lo) / (hi - lo), so that lengths of 1e-2 m,
// inertias of 1e-6 kg m^2 and angles of 2 rad are steps of one scale; the finite-difference
// step is relative_step in u, i.e. relative_step x (hi - lo) in x.
struct LeastSquaresSpec {
  TrustRegion method = TrustRegion::levenberg_marquardt;
  Differences differences = Differences::forward;
  double relative_step = 1e-6;
  int max_iterations = 100;
  double function_tolerance = 1e-10, gradient_tolerance = 1e-12, parameter_tolerance = 1e-10;
  double initial_trust_region_radius = 1e4;  // Ceres' default; in u
  // A singular value of the final Jacobian (in u) at or below rank_tol x the largest is a
  // direction the targets do not determine.
  double rank_tol = 1e-6;
};

struct CalibrateSpec {
  std::vector<Case> cases;
  std::vector<Target> targets;
  std::optional<LeastSquaresSpec> least_squares;  // set: Ceres; else the search's NLopt algorithm
};

struct OptimizeStudy {
  std::string file;        // as given
  std::string model_file;  // "model" as written (names the model in messages)
  std::string model_path;  // resolved against the study's folder
  nlohmann::json model_document;  // after "set"
  nlohmann::json optimize;        // the "optimize" block as written (echoed in the result)
  Goal goal = Goal::zero_crossing;
  ZeroCrossingSpec zero;
  SearchSpec search;
  MinimizeSpec minimize;
  CalibrateSpec calibrate;
  std::vector<Requirement> require;
  std::string csv;           // trace CSV (zero_crossing with trace) or history CSV; "" if none
  std::string fitted_model;  // calibrate
};

OptimizeStudy load_optimize_study(const std::string& path);

// For `jumpsim validate`: each parameter at each of its bounds (the others at the model's values)
// that the model refuses, as "POINTER: at NAME = VALUE: why". Not an error: the optimiser takes
// such a point as a failed one (a wall), which a calibration of coupled lengths meets by design.
std::vector<std::string> parameter_extremes_refused(const OptimizeStudy& study);

}  // namespace jumpsim::optim
