#include "roots.hpp"

#include "core/outputs.hpp"
#include "nlopt_checked.hpp"

#include <omp.h>

#include <algorithm>
#include <deque>
#include <exception>
#include <optional>

namespace jumpsim::optim {

const char* root_kind_name(RootKind k) {
  switch (k) {
    case RootKind::crossing: return "crossing";
    case RootKind::touch: return "touch";
    case RootKind::discontinuity: return "discontinuity";
  }
  return "?";
}

std::vector<double> scan_points(double lo, double hi, int n) {
  std::vector<double> xs(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) xs[static_cast<std::size_t>(i)] = i == n - 1 ? hi : lo + (hi - lo) * i / (n - 1);
  return xs;
}

namespace {

// Evaluations of one safeguard round (see refine_bracket).
constexpr int kSafeguardEvaluations = 2;

int sign(double f) { return f > 0 ? 1 : f < 0 ? -1 : 0; }

// The point, or an EvaluationError that names it.
Sample evaluate(const PointFn& point, double x) {
  try {
    Sample s = point(x);
    s.x = x;
    return s;
  } catch (const std::exception& e) {
    throw EvaluationError("evaluating the point " + format_number(x) + ": " + e.what());
  }
}

// Every valid point seen while refining one scan bracket, in x order.
class Evidence {
 public:
  void add(const Sample& s) {
    if (!s.ok()) return;
    const auto at = std::lower_bound(points_.begin(), points_.end(), s.x, [](const Sample& p, double x) { return p.x < x; });
    if (at != points_.end() && at->x == s.x) return;
    points_.insert(at, s);
  }
  // The nearest points strictly left of x and strictly right of x (nullptr if none).
  const Sample* left_of(double x) const {
    const Sample* out = nullptr;
    for (const Sample& p : points_)
      if (p.x < x) out = &p;
    return out;
  }
  const Sample* right_of(double x) const {
    for (const Sample& p : points_)
      if (p.x > x) return &p;
    return nullptr;
  }
  // Points in [lo, hi], in order.
  std::vector<Sample> within(double lo, double hi) const {
    std::vector<Sample> out;
    for (const Sample& p : points_)
      if (p.x >= lo && p.x <= hi) out.push_back(p);
    return out;
  }

 private:
  std::vector<Sample> points_;
};

// One sign change still to refine, or a point where f is exactly zero.
struct Piece {
  Sample lo, hi;
  bool exact = false;  // lo is a zero of f (hi unused)
};

// The sign changes and exact zeros among points in order.
std::vector<Piece> pieces_of(const std::vector<Sample>& points) {
  std::vector<Piece> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].f == 0) out.push_back({points[i], points[i], true});
    if (i + 1 < points.size() && sign(points[i].f) * sign(points[i + 1].f) < 0) out.push_back({points[i], points[i + 1], false});
  }
  return out;
}

double distance(const Piece& p, double x) {
  if (x < p.lo.x) return p.lo.x - x;
  if (x > p.hi.x) return x - p.hi.x;
  return 0;
}

// |f| changes by about slope x width across a continuous crossing; a much larger change is
// a jump. The slope comes from the nearest points outside the bracket on each side.
bool is_jump(const RootSettings& s, const Evidence& ev, const Sample& lo, const Sample& hi, const Sample& a, const Sample& b) {
  double slope = 0;
  if (const Sample* l = ev.left_of(lo.x)) slope = std::max(slope, std::abs((lo.f - l->f) / (lo.x - l->x)));
  if (const Sample* r = ev.right_of(hi.x)) slope = std::max(slope, std::abs((r->f - hi.f) / (r->x - hi.x)));
  if (slope == 0) slope = std::abs((b.f - a.f) / (b.x - a.x));
  const double jump = std::abs(hi.f - lo.f);
  return jump > s.jump_factor * slope * (hi.x - lo.x) && jump > 10 * s.touch_tol;
}

Root exact_root(const Sample& z, const Evidence& ev, const Sample& a, const Sample& b) {
  Root r;
  const Sample* l = ev.left_of(z.x);
  const Sample* rr = ev.right_of(z.x);
  r.kind = l && rr && sign(l->f) == sign(rr->f) ? RootKind::touch : RootKind::crossing;
  r.value = r.refined_lo = r.refined_hi = z.x;
  r.output = r.output_lo = r.output_hi = z.f;
  r.bracket_lo = a.x;
  r.bracket_hi = b.x;
  return r;
}

}  // namespace

namespace {

// One NLopt run on f^2 inside [lo, hi] (its bounds).
struct Round {
  std::vector<Sample> seen;  // the good points it evaluated
  int simulations = 0, failed = 0;
  bool stopped_by_failures = false;
  nlopt_result code = NLOPT_FAILURE;
};

Round nlopt_round(const RootSettings& s, const Sample& lo, const Sample& hi, bool from_middle, int budget, const PointFn& point) {
  Round round;
  const double w = hi.x - lo.x, xtol = s.xtol();
  // Start where the secant through the bracket's ends crosses zero (regula falsi), inside
  // the bracket; a safeguard round starts from the middle.
  double x0 = from_middle ? lo.x + 0.5 * w : lo.x + w * std::abs(lo.f) / (std::abs(lo.f) + std::abs(hi.f));
  x0 = std::clamp(x0, lo.x + 0.01 * w, hi.x - 0.01 * w);
  const double penalty = 4 * std::max(lo.f * lo.f, hi.f * hi.f);  // a failed point: worse than either end
  Optimizer opt(s.algorithm, 1);
  opt.set_bounds({lo.x}, {hi.x});
  StopCriteria stop;
  stop.xtol_abs = {xtol / 4};
  // A safeguard round is short, so that the bracket at least halves every few simulations; a
  // round from the secant estimate may use the whole budget.
  stop.maxeval = std::min(budget, from_middle ? kSafeguardEvaluations : budget);
  opt.set_stop(stop);
  // BOBYQA needs the first trust region inside the bounds (radius <= width / 2).
  opt.set_initial_step({std::clamp(std::min(w / 4, 4 * std::abs(x0 - (lo.x + 0.5 * w)) + w / 16), xtol / 4, 0.45 * w)});
  int consecutive_failures = 0;
  opt.set_problem(
      [&](const std::vector<double>& x, std::vector<double>&) {
        const Sample p = evaluate(point, x[0]);
        ++round.simulations;
        if (!p.ok()) {
          ++round.failed;
          if (++consecutive_failures >= s.max_consecutive_failures) {
            round.stopped_by_failures = true;
            opt.stop_now();
          }
          return penalty;
        }
        consecutive_failures = 0;
        round.seen.push_back(p);
        if (p.f == 0) opt.stop_now();  // exactly on the root: nothing left to refine
        return p.f * p.f;
      },
      0, 0);
  round.code = opt.optimize({x0}).code;
  return round;
}

// The verdict on a refined sign change [lo, hi].
Root classify(const RootSettings& s, const Evidence& ev, const Sample& lo, const Sample& hi, const Sample& a, const Sample& b) {
  Root root;
  root.bracket_lo = a.x;
  root.bracket_hi = b.x;
  root.refined_lo = lo.x;
  root.refined_hi = hi.x;
  root.output_lo = lo.f;
  root.output_hi = hi.f;
  if (is_jump(s, ev, lo, hi, a, b)) {
    root.kind = RootKind::discontinuity;
    root.value = 0.5 * (lo.x + hi.x);
    root.output = NAN;
    root.message = "f jumps from " + format_number(lo.f) + " to " + format_number(hi.f) + " between " + format_number(lo.x) + " and " +
                   format_number(hi.x) + ": a change of sign without a root";
  } else {
    root.kind = RootKind::crossing;
    const Sample& best = std::abs(lo.f) <= std::abs(hi.f) ? lo : hi;
    root.value = best.x;
    root.output = best.f;
  }
  return root;
}

void add_message(Root& r, const std::string& text) { r.message += (r.message.empty() ? "" : "; ") + text; }

}  // namespace

Refinement refine_bracket(const RootSettings& s, const Sample& a, const Sample& b, const PointFn& point) {
  Refinement out;
  const double xtol = s.xtol();
  Evidence ev;
  ev.add(a);
  ev.add(b);
  std::deque<Piece> todo{{a, b, false}};
  while (!todo.empty()) {
    const Piece piece = todo.front();
    todo.pop_front();
    if (piece.exact) {
      out.roots.push_back(exact_root(piece.lo, ev, a, b));
      continue;
    }
    Sample lo = piece.lo, hi = piece.hi;
    int simulations = 0, failed = 0;
    bool stopped_by_failures = false, from_middle = false;
    std::string code;
    std::optional<Sample> zero;
    while (hi.x - lo.x > xtol && simulations < s.max_evaluations && !stopped_by_failures) {
      const double width = hi.x - lo.x;
      const Round round = nlopt_round(s, lo, hi, from_middle, s.max_evaluations - simulations, point);
      simulations += round.simulations;
      failed += round.failed;
      stopped_by_failures = round.stopped_by_failures;
      code = result_words(round.code);
      if (round.seen.empty()) break;
      for (const Sample& p : round.seen) ev.add(p);
      // NLopt's best point picks the piece to go on with; other sign changes it uncovered in
      // the bracket are refined afterwards, as roots of their own.
      const Sample best = *std::min_element(round.seen.begin(), round.seen.end(),
                                            [](const Sample& p, const Sample& q) { return std::abs(p.f) < std::abs(q.f); });
      std::vector<Piece> pieces = pieces_of(ev.within(lo.x, hi.x));
      if (pieces.empty()) break;  // cannot happen: lo and hi keep their signs
      const auto next = std::min_element(pieces.begin(), pieces.end(),
                                         [&](const Piece& p, const Piece& q) { return distance(p, best.x) < distance(q, best.x); });
      for (auto it = pieces.begin(); it != pieces.end(); ++it)
        if (it != next) todo.push_back(*it);
      if (next->exact) {
        zero = next->lo;
        break;
      }
      lo = next->lo;
      hi = next->hi;
      if (hi.x - lo.x >= width) break;  // no progress: NLopt found nothing closer inside
      // Safeguard: after a round that did not halve the bracket, or at a jump (where NLopt
      // creeps up on the edge from one side), start the next round from the middle.
      from_middle = hi.x - lo.x > 0.5 * width || is_jump(s, ev, lo, hi, a, b);
    }
    Root root = zero ? exact_root(*zero, ev, a, b) : classify(s, ev, lo, hi, a, b);
    root.simulations = simulations;
    root.failed_simulations = failed;
    root.nlopt_result = code;
    if (!zero && hi.x - lo.x > xtol) {
      const std::string why = stopped_by_failures ? std::to_string(s.max_consecutive_failures) + " simulations in a row failed"
                              : simulations >= s.max_evaluations ? "max_evaluations (" + std::to_string(s.max_evaluations) + ") were spent"
                                                                 : "NLopt found no point closer to the root";
      add_message(root, "not refined to xtol_abs: " + why + "; the sign change lies in [" + format_number(lo.x) + ", " + format_number(hi.x) + "]");
    }
    out.simulations += simulations;
    out.roots.push_back(root);
  }
  return out;
}

bool touch_candidate(const Sample& l, const Sample& m, const Sample& r, double touch_tol) {
  const int sg = sign(m.f);
  if (sg == 0 || sign(l.f) != sg || sign(r.f) != sg) return false;
  const double fl = sg * l.f, fm = sg * m.f, fr = sg * r.f;
  if (fm > fl || fm > fr) return false;
  // Vertex of the parabola through the three points, in Newton form
  // p(x) = fl + d1 (x - l) + c2 (x - l)(x - m).
  const double d1 = (fm - fl) / (m.x - l.x), d2 = (fr - fm) / (r.x - m.x);
  const double c2 = (d2 - d1) / (r.x - l.x);
  if (c2 <= 0) return fm <= touch_tol;
  const double xv = 0.5 * (l.x + m.x) - d1 / (2 * c2);
  const double vertex = fl + d1 * (xv - l.x) + c2 * (xv - l.x) * (xv - m.x);
  return vertex <= std::max(touch_tol, 0.5 * fm);
}

Refinement refine_touch(const RootSettings& s, const Sample& l, const Sample& m, const Sample& r, const PointFn& point) {
  Refinement out;
  const int sg = sign(m.f);
  const double xtol = s.xtol();
  Evidence ev;
  ev.add(l);
  ev.add(m);
  ev.add(r);
  int simulations = 0, failed = 0, consecutive_failures = 0;
  Optimizer opt(s.algorithm, 1);
  opt.set_bounds({l.x}, {r.x});
  StopCriteria stop;
  stop.xtol_abs = {xtol / 4};
  stop.maxeval = s.max_evaluations;
  opt.set_stop(stop);
  opt.set_initial_step({std::clamp((r.x - l.x) / 4, xtol / 4, 0.45 * (r.x - l.x))});
  const double penalty = 4 * std::max(std::abs(l.f), std::abs(r.f));
  bool crossed = false;
  opt.set_problem(
      [&](const std::vector<double>& x, std::vector<double>&) {
        const Sample p = evaluate(point, x[0]);
        ++simulations;
        if (!p.ok()) {
          ++failed;
          if (++consecutive_failures >= s.max_consecutive_failures) opt.stop_now();
          return penalty;
        }
        consecutive_failures = 0;
        ev.add(p);
        if (sign(p.f) != sg) {  // f reached zero or beyond: crossings, refined as brackets
          crossed = true;
          opt.stop_now();
        }
        return sg * p.f;
      },
      0, 0);
  const Outcome o = opt.optimize({m.x});
  out.simulations = simulations;
  if (crossed) {
    for (const Piece& p : pieces_of(ev.within(l.x, r.x))) {
      if (p.exact) {
        Root root = exact_root(p.lo, ev, l, r);
        out.roots.push_back(root);
        continue;
      }
      Refinement sub = refine_bracket(s, p.lo, p.hi, point);
      for (Root& root : sub.roots) {
        root.bracket_lo = l.x;
        root.bracket_hi = r.x;
        out.roots.push_back(root);
      }
      out.simulations += sub.simulations;
    }
    if (!out.roots.empty()) {
      out.roots.front().simulations += simulations;
      out.roots.front().failed_simulations += failed;
    }
    return out;
  }
  const std::vector<Sample> inside = ev.within(l.x, r.x);
  const Sample best = *std::min_element(inside.begin(), inside.end(), [](const Sample& p, const Sample& q) { return std::abs(p.f) < std::abs(q.f); });
  if (std::abs(best.f) > s.touch_tol) return out;  // a near miss: |f| stays away from zero
  Root root;
  root.kind = RootKind::touch;
  root.value = best.x;
  root.output = best.f;
  root.bracket_lo = l.x;
  root.bracket_hi = r.x;
  const Sample* left = ev.left_of(best.x);
  const Sample* right = ev.right_of(best.x);
  root.refined_lo = left ? left->x : best.x;
  root.refined_hi = right ? right->x : best.x;
  root.output_lo = left ? left->f : best.f;
  root.output_hi = right ? right->f : best.f;
  root.simulations = simulations;
  root.failed_simulations = failed;
  root.nlopt_result = result_words(o.code);
  out.roots.push_back(root);
  return out;
}

namespace {

struct Task {
  enum { bracket, touch } kind;
  std::size_t i, j, k;  // scan indices: a bracket (i, j), or a touch candidate (i, j, k)
};

}  // namespace

RootReport find_roots(const RootSettings& s, const BatchFn& batch, const PointFn& point) {
  RootReport report;
  const std::vector<double> xs = scan_points(s.lo, s.hi, s.scan);
  try {
    report.scan = batch(xs);
  } catch (const std::exception& e) {
    throw EvaluationError(std::string("scanning: ") + e.what());
  }
  for (std::size_t i = 0; i < xs.size(); ++i) report.scan[i].x = xs[i];
  report.simulations = static_cast<long>(xs.size());

  std::vector<std::size_t> valid;
  for (std::size_t i = 0; i < report.scan.size(); ++i) {
    if (report.scan[i].ok()) valid.push_back(i);
    else ++report.failed_scan_points;
  }
  std::vector<Task> tasks;
  std::vector<Root> exact;
  for (std::size_t v = 0; v < valid.size(); ++v) {
    const Sample& p = report.scan[valid[v]];
    if (p.f == 0) {
      Root r;
      const bool l = v > 0, rr = v + 1 < valid.size();
      r.kind = l && rr && sign(report.scan[valid[v - 1]].f) == sign(report.scan[valid[v + 1]].f) ? RootKind::touch : RootKind::crossing;
      r.value = r.refined_lo = r.refined_hi = p.x;
      r.bracket_lo = l ? report.scan[valid[v - 1]].x : p.x;
      r.bracket_hi = rr ? report.scan[valid[v + 1]].x : p.x;
      r.output = r.output_lo = r.output_hi = 0;
      exact.push_back(r);
      continue;
    }
    if (v + 1 < valid.size() && sign(p.f) * sign(report.scan[valid[v + 1]].f) < 0) tasks.push_back({Task::bracket, valid[v], valid[v + 1], 0});
    if (v > 0 && v + 1 < valid.size() &&
        touch_candidate(report.scan[valid[v - 1]], p, report.scan[valid[v + 1]], s.touch_tol))
      tasks.push_back({Task::touch, valid[v - 1], valid[v], valid[v + 1]});
  }

  std::vector<Refinement> done(tasks.size());
  std::vector<std::exception_ptr> errors(tasks.size());
  const auto count = static_cast<std::int64_t>(tasks.size());
  const int team = s.threads > 0 ? s.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(team) if (count > 1 && team > 1)
  for (std::int64_t t = 0; t < count; ++t) {
    const Task& task = tasks[static_cast<std::size_t>(t)];
    try {
      done[static_cast<std::size_t>(t)] =
          task.kind == Task::bracket
              ? refine_bracket(s, report.scan[task.i], report.scan[task.j], point)
              : refine_touch(s, report.scan[task.i], report.scan[task.j], report.scan[task.k], point);
    } catch (...) {
      errors[static_cast<std::size_t>(t)] = std::current_exception();
    }
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);

  report.roots = exact;
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    report.simulations += done[t].simulations;
    for (Root& r : done[t].roots) {
      for (std::size_t i = tasks[t].i + 1; i < (tasks[t].kind == Task::bracket ? tasks[t].j : tasks[t].k); ++i)
        if (!report.scan[i].ok()) ++r.failed_scan_points;
      if (r.failed_scan_points > 0)
        add_message(r, std::to_string(r.failed_scan_points) +
                           " scanned points inside the bracket failed: the sign change may be across a region the model cannot simulate");
      report.roots.push_back(r);
    }
  }
  std::sort(report.roots.begin(), report.roots.end(), [](const Root& a, const Root& b) { return a.value < b.value; });
  // A touch found from two neighbouring candidates, or a crossing found again from a touch
  // candidate next to its bracket, is one root.
  std::vector<Root> unique;
  for (const Root& r : report.roots) {
    if (!unique.empty() && std::abs(unique.back().value - r.value) <= 2 * s.xtol() && unique.back().kind == r.kind) {
      unique.back().simulations += r.simulations;
      continue;
    }
    unique.push_back(r);
  }
  report.roots = std::move(unique);
  bool any_root = false;
  for (const Root& r : report.roots) any_root = any_root || r.kind != RootKind::discontinuity;
  if (!any_root)
    report.message = "no zero crossing in [" + format_number(s.lo) + ", " + format_number(s.hi) + "]" +
                     (report.roots.empty() ? "" : " (only discontinuities: sign changes by a jump)");
  if (report.failed_scan_points > 0)
    report.message += std::string(report.message.empty() ? "" : "; ") + std::to_string(report.failed_scan_points) + " of " +
                      std::to_string(report.scan.size()) + " scanned points failed (see scan)";
  return report;
}

}  // namespace jumpsim::optim
