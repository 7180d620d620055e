// Zero crossings of one output against one parameter: a scan brackets every sign change,
// NLopt refines each bracket without leaving it, and every bracket is classified as a
// crossing, a touch or a discontinuity (a hybrid model's output can change sign by a jump
// where its sequence of events changes: located, but never reported as a root).
//
// The functions take the output as plain functions of x, so closed-form functions can
// stand in for the simulator (tests); optim/zero_crossing.cpp binds them to a study.
#pragma once

#include <nlopt.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace jumpsim::optim {

// The output at one parameter value. A point whose simulation failed (or whose output did
// not happen, NaN) carries its status and message and takes no part in the bracketing.
struct Sample {
  double x = 0;
  double f = NAN;
  std::string status = "ok";
  std::string message;
  const char* epj_end = "";  // how the EPJ ended the jump (core's epj_end_name); "" if not simulated or no EPJ
  bool ok() const { return std::isfinite(f); }
};

using PointFn = std::function<Sample(double x)>;                            // must be thread-safe
using BatchFn = std::function<std::vector<Sample>(const std::vector<double>& xs)>;  // in order

enum class RootKind { crossing, touch, discontinuity };
const char* root_kind_name(RootKind k);

struct Root {
  RootKind kind = RootKind::crossing;
  double value = NAN;                   // the root; for a discontinuity, the middle of the jump's bracket
  double bracket_lo = NAN, bracket_hi = NAN;    // from the scan (a touch: the scan points around it)
  double refined_lo = NAN, refined_hi = NAN;    // the tightest bracket the refinement reached
  double output = NAN;                  // f(value) (a discontinuity: the smaller side's value)
  double output_lo = NAN, output_hi = NAN;      // f at the refined bracket's ends
  int simulations = 0;                  // spent on this root after the scan
  int failed_simulations = 0;           // of those, how many failed
  int failed_scan_points = 0;           // scanned points inside the bracket that failed
  std::string nlopt_result;             // the last NLopt run's return code, in words
  std::string message;                  // anything the user should know (budget, failures)
};

struct RootSettings {
  double lo = 0, hi = 1;
  int scan = 64;                        // scan points, lo and hi included
  double xtol_abs = 0;                  // 0: 1e-9 (hi - lo)
  nlopt_algorithm algorithm = NLOPT_LN_BOBYQA;
  int max_evaluations = 100;            // per root, after the scan
  double touch_tol = 1e-9;              // |f| at a local minimum of |f| that counts as touching zero
  int max_consecutive_failures = 5;     // a refinement stops after this many failed simulations in a row
  int threads = 0;                      // brackets refined in parallel (0: OpenMP's default)
  // A sign change whose jump exceeds jump_factor x (local slope x bracket width) is a discontinuity.
  double jump_factor = 10;

  double xtol() const { return xtol_abs > 0 ? xtol_abs : 1e-9 * (hi - lo); }
};

struct RootReport {
  std::vector<Sample> scan;
  std::vector<Root> roots;              // increasing value
  long simulations = 0;                 // scan + refinements
  int failed_scan_points = 0;
  std::string message;                  // e.g. "no crossing in [lo, hi]"
};

std::vector<double> scan_points(double lo, double hi, int n);  // n values, lo and hi included

// Scan, bracket, refine, classify. An exception thrown by batch or point is rethrown as an
// EvaluationError naming the parameter value.
RootReport find_roots(const RootSettings& settings, const BatchFn& batch, const PointFn& point);

struct Refinement {
  std::vector<Root> roots;
  int simulations = 0;  // every simulation spent, also on candidates that held no root
};

// The refinement of one sign change [a, b] (a.f b.f < 0), also used on its own by tests.
// Returns several roots when the refinement finds more sign changes inside [a, b].
Refinement refine_bracket(const RootSettings& settings, const Sample& a, const Sample& b, const PointFn& point);

// A local minimum of |f| at scan point m between l and r, all of one sign: NLopt looks for
// the minimum of |f| in [l, r]; a touch if it comes within touch_tol of zero, crossings
// (refined as above) if f changes sign there, nothing otherwise.
Refinement refine_touch(const RootSettings& settings, const Sample& l, const Sample& m, const Sample& r, const PointFn& point);

// Is the scan's |f| at m a local minimum that may reach zero between l and r? (The parabola
// through the three points dips to zero, or nearly: a flat, noisy curve far from zero does not.)
bool touch_candidate(const Sample& l, const Sample& m, const Sample& r, double touch_tol);

}  // namespace jumpsim::optim
