#include "explicit_rk.hpp"

#include "illinois.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

namespace jumpsim {

namespace {

// Hairer's DOPRI5 step-size control (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.4,
// and their dopri5.f): a PI controller on the error of the last two steps, the new step
// between 1/5 and 10 times the last, the safety factor 0.9.
constexpr double kSafety = 0.9, kMinFactor = 0.2, kMaxFactor = 10.0, kBeta = 0.04;
constexpr double kExponent = 0.2 - 0.75 * kBeta;
// A step whose right-hand side cannot be evaluated is retried at a quarter of its size, up
// to this many times in a row before the run fails.
constexpr int kMaxRejections = 60;

}  // namespace

void DormandPrince::resize(int size, int max_roots) {
  for (State* s : {&atol_, &y_old_, &dydt_old_, &y_, &dydt_, &y_trial_, &dydt_trial_, &error_, &probe_, &dense_})
    s->assign(size, 0.0);
  stepper_.adjust_size(y_);
  g_search_.assign(max_roots, 0.0);
  g_end_.assign(max_roots, 0.0);
  g_trial_.assign(max_roots, 0.0);
  g_best_.assign(max_roots, 0.0);
  roots_.assign(max_roots, 0);
}

void DormandPrince::set_tolerances(double rtol, const double* atol, double max_step) {
  rtol_ = rtol;
  std::copy(atol, atol + atol_.size(), atol_.begin());
  max_step_ = max_step;
}

bool DormandPrince::evaluate(double t, const State& y, State& ydot) {
  ++rhs_evaluations_;
  if (rhs_(t, y.data(), ydot.data(), user_) == 0) return true;
  rhs_failed_ = true;
  std::fill(ydot.begin(), ydot.end(), std::numeric_limits<double>::quiet_NaN());
  return false;
}

void DormandPrince::evaluate_roots(double t, const State& y, std::vector<double>& g) {
  if (root_count_ > 0) roots_fn_(t, y.data(), g.data(), user_);
}

double DormandPrince::error_norm(const State& y_old, const State& y_new) const {
  if (error_norm_) return error_norm_(error_.data(), y_new.data(), user_);
  double sum = 0;
  for (std::size_t i = 0; i < error_.size(); ++i) {
    const double scale = atol_[i] + rtol_ * std::max(std::abs(y_old[i]), std::abs(y_new[i]));
    const double e = error_[i] / scale;
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(error_.size()));
}

void DormandPrince::reinit(double t, const double* y) {
  std::copy(y, y + y_.size(), y_.begin());
  t_old_ = t_ = t;
  h_ = 0;
  previous_error_beta_ = std::pow(1e-4, kBeta);
  started_ = pending_end_ = false;
  steps_ = rhs_evaluations_ = 0;
  message_.clear();
}

bool DormandPrince::start(double t_stop) {
  started_ = true;
  rhs_failed_ = false;
  if (!evaluate(t_, y_, dydt_)) {
    char text[100];
    std::snprintf(text, sizeof text, "the right-hand side cannot be evaluated at the start, t = %.9g s", t_);
    message_ = text;
    return false;
  }
  evaluate_roots(t_, y_, g_search_);
  t_search_ = t_;
  h_ = initial_step(t_stop);
  return true;
}

// Hairer's estimate of the first step (dopri5.f, hinit): the step at which an explicit Euler
// step's error would be 1 % of the tolerance, from f and its change over a trial step.
double DormandPrince::initial_step(double t_stop) {
  const std::size_t n = y_.size();
  double dnf = 0, dny = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double scale = atol_[i] + rtol_ * std::abs(y_[i]);
    dnf += (dydt_[i] / scale) * (dydt_[i] / scale);
    dny += (y_[i] / scale) * (y_[i] / scale);
  }
  const double span = t_stop - t_;
  double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * std::sqrt(dny / dnf);
  h = std::min(h, span);
  if (max_step_ > 0) h = std::min(h, max_step_);
  for (std::size_t i = 0; i < n; ++i) y_trial_[i] = y_[i] + h * dydt_[i];
  if (!evaluate(t_ + h, y_trial_, dydt_trial_)) {
    rhs_failed_ = false;
    return std::min(1e-6, h);
  }
  double der2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double scale = atol_[i] + rtol_ * std::abs(y_[i]);
    const double d = (dydt_trial_[i] - dydt_[i]) / scale;
    der2 += d * d;
  }
  der2 = std::sqrt(der2) / h;
  const double der12 = std::max(der2, std::sqrt(dnf));
  const double h1 = der12 <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der12, 0.2);
  h = std::min({100 * h, h1, span});
  if (max_step_ > 0) h = std::min(h, max_step_);
  return h;
}

bool DormandPrince::take_step(double t_stop) {
  auto system = [this](const State& y, State& ydot, double t) { evaluate(t, y, ydot); };
  for (int rejections = 0;; ++rejections) {
    double h = std::min(h_, t_stop - t_);
    if (max_step_ > 0) h = std::min(h, max_step_);
    // A step that would end a hair short of t_stop ends there instead.
    if (t_stop - (t_ + h) < 1e-3 * h) h = t_stop - t_;
    if (!(h > 16 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t_))) || rejections > kMaxRejections) {
      char text[160];
      std::snprintf(text, sizeof text, "no step size meets the tolerances at t = %.9g s (last tried %.3g s%s)", t_, h,
                    rhs_failed_ ? ", the right-hand side failing" : "");
      message_ = text;
      return false;
    }
    rhs_failed_ = false;
    stepper_.do_step(system, y_, dydt_, t_, y_trial_, dydt_trial_, h, error_);
    const double err = rhs_failed_ ? std::numeric_limits<double>::infinity() : error_norm(y_, y_trial_);
    if (!std::isfinite(err)) {
      h_ = 0.25 * h;
      continue;
    }
    const double fac11 = std::pow(err, kExponent);
    if (err > 1.0) {
      h_ = h / std::min(1.0 / kMinFactor, fac11 / kSafety);
      continue;
    }
    double factor = fac11 / previous_error_beta_;
    factor = std::clamp(factor / kSafety, 1.0 / kMaxFactor, 1.0 / kMinFactor);
    h_ = h / factor;
    if (rejections > 0) h_ = std::min(h_, h);  // no growth straight after a rejection
    previous_error_beta_ = std::pow(std::max(err, 1e-4), kBeta);
    std::swap(y_old_, y_);
    std::swap(dydt_old_, dydt_);
    std::swap(y_, y_trial_);
    std::swap(dydt_, dydt_trial_);
    t_old_ = t_;
    t_ = t_old_ + h;  // the time Boost evaluated the last stage at
    ++steps_;
    return true;
  }
}

void DormandPrince::dense_state(double t, State& out) const {
  if (t == t_ || t_ == t_old_) out = y_;
  else stepper_.calc_state(t, out, y_old_, dydt_old_, t_old_, y_, dydt_, t_);
}

void DormandPrince::interpolate(double t, double* y) const {
  dense_state(t, dense_);
  std::copy(dense_.begin(), dense_.end(), y);
}

// The earliest root in (t_search_, t_]: the earliest zero of the root functions that are
// positive at t_search_ and at or below zero at the step's end, each located by Illinois on
// the interpolant to CVODE's root tolerance, 100 ulps of max(|t|, |h|). Every root function
// at or below zero there (and positive at t_search_) is reported with it.
bool DormandPrince::locate_root(double& t_root) {
  bool any = false;
  for (int s = 0; s < root_count_; ++s) any |= g_search_[s] > 0 && g_end_[s] <= 0;
  if (!any) return false;
  const double tolerance =
      100 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t_), std::abs(last_step()));
  double t_best = t_;
  std::copy(g_end_.begin(), g_end_.begin() + root_count_, g_best_.begin());
  for (int s = 0; s < root_count_; ++s) {
    if (!(g_search_[s] > 0 && g_best_[s] <= 0)) continue;
    // g_best_ follows the upper end of the bracket: every root function's values there.
    const auto g = [&](double t) {
      dense_state(t, probe_);
      evaluate_roots(t, probe_, g_trial_);
      if (g_trial_[s] <= 0) std::copy(g_trial_.begin(), g_trial_.begin() + root_count_, g_best_.begin());
      return g_trial_[s];
    };
    t_best = illinois(g, t_search_, g_search_[s], t_best, g_best_[s], tolerance);
  }
  for (int s = 0; s < root_count_; ++s) roots_[s] = g_search_[s] > 0 && g_best_[s] <= 0 ? -1 : 0;
  t_root = t_best;
  t_search_ = t_best;
  std::copy(g_best_.begin(), g_best_.begin() + root_count_, g_search_.begin());
  return true;
}

RkFlag DormandPrince::advance(double t_stop, double& t_reached, double* y) {
  if (!started_ && !start(t_stop)) return RkFlag::failure;
  if (!pending_end_) {
    if (t_ >= t_stop) {
      t_reached = t_;
      std::copy(y_.begin(), y_.end(), y);
      return RkFlag::stop;
    }
    if (!take_step(t_stop)) return RkFlag::failure;
    evaluate_roots(t_, y_, g_end_);
    pending_end_ = true;
  }
  double t_root = 0;
  if (locate_root(t_root)) {
    interpolate(t_root, y);
    t_reached = t_root;
    return RkFlag::root;
  }
  pending_end_ = false;
  std::swap(g_search_, g_end_);
  t_search_ = t_;
  t_reached = t_;
  std::copy(y_.begin(), y_.end(), y);
  return t_ >= t_stop ? RkFlag::stop : RkFlag::step;
}

}  // namespace jumpsim
