#include "study.hpp"

#include "sweep/engine.hpp"
#include "sweep/study_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

namespace jumpsim::optim {

using nlohmann::json;

const char* goal_name(Goal g) {
  switch (g) {
    case Goal::zero_crossing: return "zero_crossing";
    case Goal::minimize: return "minimize";
    case Goal::maximize: return "maximize";
    case Goal::calibrate: return "calibrate";
  }
  return "?";
}

const char* target_side_key(TargetSide side) {
  switch (side) {
    case TargetSide::equal: return "value";
    case TargetSide::at_least: return "min";
    case TargetSide::at_most: return "max";
  }
  return "?";
}

const char* trust_region_name(TrustRegion t) {
  switch (t) {
    case TrustRegion::levenberg_marquardt: return "levenberg_marquardt";
    case TrustRegion::dogleg: return "dogleg";
    case TrustRegion::subspace_dogleg: return "subspace_dogleg";
  }
  return "?";
}

std::optional<TrustRegion> trust_region_from_name(const std::string& name) {
  for (TrustRegion t : {TrustRegion::levenberg_marquardt, TrustRegion::dogleg, TrustRegion::subspace_dogleg})
    if (name == trust_region_name(t)) return t;
  return std::nullopt;
}

std::string trust_region_names() { return "levenberg_marquardt, dogleg, subspace_dogleg"; }

const char* differences_name(Differences d) { return d == Differences::forward ? "forward" : "central"; }

double target_residual(const Target& t, double output) {
  const double r = output - t.value;
  switch (t.side) {
    case TargetSide::equal: return r;
    case TargetSide::at_least: return std::min(r, 0.0);
    case TargetSide::at_most: return std::max(r, 0.0);
  }
  return r;
}

namespace {

using Reader = sweep::StudyReader;
using sweep::join;

std::string last_token(const std::string& pointer) {
  const auto slash = pointer.rfind('/');
  return slash == std::string::npos ? pointer : pointer.substr(slash + 1);
}

// The dry run that tells whether NLopt takes this problem (dimension, bounds, constraints,
// local optimiser) before any simulation: a few evaluations of a cheap quadratic.
std::optional<std::string> algorithm_refuses(nlopt_algorithm a, std::optional<nlopt_algorithm> local, const std::vector<double>& lo,
                                             const std::vector<double>& hi, unsigned constraints) {
  try {
    Optimizer opt(a, static_cast<unsigned>(lo.size()));
    opt.set_bounds(lo, hi);
    StopCriteria stop;
    stop.maxeval = 4;
    opt.set_stop(stop);
    if (local) opt.set_local(*local, stop);
    opt.set_problem(
        [&](const std::vector<double>& x, std::vector<double>& g) {
          double f = 0;
          for (std::size_t i = 0; i < x.size(); ++i) f += std::pow((x[i] - 0.5 * (lo[i] + hi[i])) / (hi[i] - lo[i]), 2);
          for (double& gi : g) gi = -1;
          return f;
        },
        constraints, 1e-8);
    std::vector<double> x0(lo.size());
    for (std::size_t i = 0; i < lo.size(); ++i) x0[i] = 0.5 * (lo[i] + hi[i]);
    (void)opt.optimize(x0);
  } catch (const NloptError& e) {
    return std::string(e.what());
  }
  return std::nullopt;
}

class StudyBuilder {
 public:
  explicit StudyBuilder(const std::string& path) : file_(path) { s_.file = path; }

  OptimizeStudy build() {
    const json doc = read_json_file(file_);
    Reader root(doc, "", file_);
    root.string("description", false);
    read_model_and_set(root);
    if (root.has("sweep")) root.fail("sweep", "an optimisation study has an \"optimize\" block, not \"sweep\" (that is for jumpsim sweep)");
    read_optimize(root);
    read_output(root);
    root.finish();
    return std::move(s_);
  }

 private:
  void read_model_and_set(Reader& root) {
    model_ = sweep::read_study_model(root);
    s_.model_file = model_.model_file;
    s_.model_path = model_.model_path;
    s_.model_document = model_.model_document;
  }
  const json& model_value(const json& document, const std::string& pointer, const std::string& where) const {
    return sweep::model_value(model_, document, pointer, file_, where);
  }
  std::vector<Override> read_assignments(const json& set, const std::string& where, json& document) const {
    return sweep::read_assignments(model_, set, where, file_, document);
  }
  void check_loads(const json& document, const std::vector<std::string>& pointers, const std::string& set_at) const {
    sweep::check_loads(model_, document, pointers, set_at, file_);
  }

  // A model value that an optimisation varies: a number, not fixed by "set".
  void check_varied(Reader& r, const std::string& key, const std::string& pointer) const {
    const json& v = model_value(s_.model_document, pointer, r.at(key));
    if (!v.is_number()) r.fail(key, name_pointer(s_.model_document, pointer) + " is a " + std::string(v.type_name()) + " in the model; only numbers can be varied");
    for (const std::string& p : model_.set_pointers)
      if (p == pointer) r.fail(key, name_pointer(s_.model_document, pointer) + " is also fixed by \"set\"");
  }

  std::pair<double, double> read_bounds(Reader& r) {
    const json& b = r.required("bounds");
    if (!b.is_array() || b.size() != 2) r.fail("bounds", "expected [lo, hi]");
    const double lo = r.finite(b[0], join(r.at("bounds"), 0)), hi = r.finite(b[1], join(r.at("bounds"), 1));
    if (!(lo < hi)) r.fail("bounds", lo == hi ? "empty bounds: lo == hi" : "inverted bounds: lo > hi");
    return {lo, hi};
  }

  const sweep::OutputField* read_output_name(Reader& r, const std::string& key) {
    const std::string name = r.string(key);
    const sweep::OutputField* f = sweep::find_output(name);
    if (!f) r.fail(key, "unknown output '" + name + "' (known: " + sweep::known_output_names() + ")");
    if (f->kind == sweep::OutputKind::category)
      r.fail(key, "'" + name + "' is a category, not a number; ask for it with \"require\": {\"" + name + "\": ...}");
    return f;
  }

  nlopt_algorithm read_algorithm(Reader& r, const std::string& key, nlopt_algorithm fallback) {
    if (!r.has(key)) {
      r.optional(key);
      return fallback;
    }
    const std::string name = r.string(key);
    const auto a = algorithm_from_name(name);
    if (!a && s_.goal == Goal::calibrate && key == "algorithm")
      r.fail(key, "unknown algorithm '" + name + "' (Ceres trust regions: " + trust_region_names() + "; derivative-free NLopt ones: " +
                      algorithm_names(true) + ")");
    if (!a) r.fail(key, "unknown NLopt algorithm '" + name + "' (derivative-free ones: " + algorithm_names(true) + ")");
    if (!is_derivative_free(*a))
      r.fail(key, name + " needs gradients, which jumpsim does not compute; use a derivative-free algorithm (LN_* or GN_*)");
    return *a;
  }

  void read_optimize(Reader& root) {
    const json& block = root.required("optimize");
    s_.optimize = block;
    Reader r(block, "/optimize", file_);
    const std::string mode = r.string("mode");
    if (mode == "zero_crossing") s_.goal = Goal::zero_crossing;
    else if (mode == "minimize") s_.goal = Goal::minimize;
    else if (mode == "maximize") s_.goal = Goal::maximize;
    else if (mode == "calibrate") s_.goal = Goal::calibrate;
    else r.fail("mode", "unknown mode '" + mode + "' (known: zero_crossing, minimize, maximize, calibrate)");
    if (s_.goal == Goal::zero_crossing) read_zero_crossing(r);
    else read_search(r);
    read_require(r);
    r.finish();
  }

  void read_require(Reader& r) { s_.require = read_requirements(r); }

  // A "require" block ({"relocked": true, ...}), of the study or of one calibration case.
  std::vector<Requirement> read_requirements(Reader& r) {
    std::vector<Requirement> out;
    const json* block = r.optional("require");
    if (!block) return out;
    if (!block->is_object()) r.fail("require", "expected an object of outcomes, like {\"relocked\": true}");
    for (const auto& [name, value] : block->items()) {
      const std::string where = join(r.at("require"), name);
      const sweep::OutputField* f = sweep::find_output(name);
      if (!f || f->kind == sweep::OutputKind::number)
        throw InputError(file_, where, "'" + name + "' is not an outcome a point can be required to have (outcomes: relocked, no_flip, epj_end)");
      Requirement q;
      q.output = f;
      if (f->kind == sweep::OutputKind::boolean) {
        if (!value.is_boolean()) throw InputError(file_, where, "expected true or false, got " + sweep::category(value));
        q.value = value.get<bool>() ? 1 : 0;
      } else {
        const auto& names = *f->categories;
        const auto it = value.is_string() ? std::find(names.begin(), names.end(), value.get<std::string>()) : names.end();
        if (it == names.end()) {
          std::string known;
          for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
          throw InputError(file_, where, "expected one of " + known + ", got " + value.dump());
        }
        q.value = static_cast<double>(it - names.begin());
      }
      q.text = name + " = " + sweep::output_text(*f, q.value);
      out.push_back(q);
    }
    return out;
  }

  void read_zero_crossing(Reader& r) {
    ZeroCrossingSpec& z = s_.zero;
    z.param.param = resolve_names(s_.model_document, r.string("param"));
    check_varied(r, "param", z.param.param);
    z.param.name = r.has("name") ? r.string("name") : last_token(z.param.param);
    if (!r.has("name")) r.optional("name");
    std::tie(z.param.lo, z.param.hi) = read_bounds(r);
    z.output = read_output_name(r, "output");
    RootSettings& s = z.roots;
    s.lo = z.param.lo;
    s.hi = z.param.hi;
    s.scan = static_cast<int>(r.whole("scan", 64, 2, 1000000));
    s.xtol_abs = r.positive("xtol_abs", 1e-9 * (s.hi - s.lo));
    s.algorithm = read_algorithm(r, "algorithm", NLOPT_LN_BOBYQA);
    if (needs_local_algorithm(s.algorithm))
      r.fail("algorithm", algorithm_name(s.algorithm) + " wraps a local optimiser for constrained problems; a bracket needs a bound-constrained one such as LN_BOBYQA");
    if (const auto why = algorithm_refuses(s.algorithm, std::nullopt, {s.lo}, {s.hi}, 0))
      r.fail("algorithm", algorithm_name(s.algorithm) + " cannot refine a bracket (a one-dimensional bounded problem): " + *why);
    s.max_evaluations = static_cast<int>(r.whole("max_evaluations", 100, 1, 1000000));
    s.touch_tol = r.number("touch_tol", 1e-9);
    if (s.touch_tol < 0) r.fail("touch_tol", "must not be negative");
    s.jump_factor = r.number("jump_factor", 10);
    if (!(s.jump_factor > 1)) r.fail("jump_factor", "must be > 1");
    s.max_consecutive_failures = static_cast<int>(r.whole("max_consecutive_failures", 5, 1, 1000000));
    if (const json* t = r.optional("trace")) read_trace(*t, r.at("trace"));
  }

  void read_trace(const json& j, const std::string& where) {
    Reader r(j, where, file_);
    Trace t;
    t.param = resolve_names(s_.model_document, r.string("param"));
    check_varied(r, "param", t.param);
    if (t.param == s_.zero.param.param) r.fail("param", name_pointer(s_.model_document, t.param) + " is the parameter whose roots are traced; trace another one");
    t.name = r.has("name") ? r.string("name") : last_token(t.param);
    if (!r.has("name")) r.optional("name");
    const bool values = r.has("values"), linspace = r.has("linspace");
    if (values == linspace) r.fail("", "give the trace \"values\": [...] or \"linspace\": [first, last, n] (one of them)");
    if (values) {
      const json& v = r.array("values");
      for (std::size_t i = 0; i < v.size(); ++i) t.values.push_back(r.finite(v[i], join(r.at("values"), i)));
    } else {
      const json& l = r.required("linspace");
      if (!l.is_array() || l.size() != 3) r.fail("linspace", "expected [first, last, n]");
      const double a = r.finite(l[0], join(r.at("linspace"), 0)), b = r.finite(l[1], join(r.at("linspace"), 1));
      const double n = r.finite(l[2], join(r.at("linspace"), 2));
      if (n < 1 || n != std::floor(n) || n > 100000) throw InputError(file_, join(r.at("linspace"), 2), "must be a whole number from 1 to 100000");
      t.values = n == 1 ? std::vector<double>{a} : scan_points(a, b, static_cast<int>(n));
    }
    r.finish();
    s_.zero.trace = t;
  }

  Parameter read_parameter(const json& j, const std::string& where, const std::set<std::string>& taken) {
    Reader r(j, where, file_);
    Parameter p;
    p.param = resolve_names(s_.model_document, r.string("param"));
    check_varied(r, "param", p.param);
    p.name = r.has("name") ? r.string("name") : last_token(p.param);
    if (!r.has("name")) r.optional("name");
    if (taken.count(p.param)) r.fail("param", name_pointer(s_.model_document, p.param) + " is already a parameter");
    if (taken.count("name:" + p.name)) r.fail("name", "two parameters are named '" + p.name + "'");
    std::tie(p.lo, p.hi) = read_bounds(r);
    const double model = s_.model_document.at(json::json_pointer(p.param)).get<double>();
    if (r.has("start")) {
      p.start = r.number("start");
      if (p.start < p.lo || p.start > p.hi) r.fail("start", "must lie within the bounds");
    } else {
      r.optional("start");
      p.start = model >= p.lo && model <= p.hi ? model : 0.5 * (p.lo + p.hi);
    }
    r.finish();
    return p;
  }

  void read_search(Reader& r) {
    SearchSpec& s = s_.search;
    const json& params = r.array("parameters");
    std::set<std::string> taken;
    for (std::size_t i = 0; i < params.size(); ++i) {
      s.parameters.push_back(read_parameter(params[i], join(r.at("parameters"), i), taken));
      taken.insert(s.parameters.back().param);
      taken.insert("name:" + s.parameters.back().name);
    }
    unsigned constraints = 0;
    if (s_.goal == Goal::calibrate) {
      read_cases(r);
      read_targets(r);
      if (names_trust_region(r)) return read_least_squares(r);
    } else {
      s_.minimize.objective = read_output_name(r, "objective");
      if (const json* c = r.optional("constraints")) {
        if (!c->is_array()) r.fail("constraints", "expected an array");
        for (std::size_t i = 0; i < c->size(); ++i) read_constraint((*c)[i], join(r.at("constraints"), i));
      }
      constraints = static_cast<unsigned>(s_.minimize.constraints.size());
    }
    s.algorithm = read_algorithm(r, "algorithm", constraints > 0 ? NLOPT_LN_COBYLA : NLOPT_LN_BOBYQA);
    if (needs_local_algorithm(s.algorithm)) s.local_algorithm = read_algorithm(r, "local_algorithm", NLOPT_LN_BOBYQA);
    else if (r.has("local_algorithm")) r.fail("local_algorithm", algorithm_name(s.algorithm) + " does not use a local algorithm (AUGLAG and G_MLSL do)");
    read_starts(r);
    s.restarts = static_cast<int>(r.whole("restarts", 0, 0, 1000));
    read_stop(r);
    s.constraint_tol = r.number("constraint_tol", 1e-8);
    if (s.constraint_tol < 0) r.fail("constraint_tol", "must not be negative");
    if (const json* f = r.optional("failures")) {
      Reader fr(*f, r.at("failures"), file_);
      if (fr.has("penalty")) s.failures.penalty = fr.number("penalty");
      else fr.optional("penalty");
      s.failures.max_consecutive = static_cast<int>(fr.whole("max_consecutive", 10, 1, 1000000));
      fr.finish();
    }
    std::vector<double> lo, hi;
    for (const Parameter& p : s.parameters) lo.push_back(p.lo), hi.push_back(p.hi);
    if (const auto why = algorithm_refuses(s.algorithm, s.local_algorithm, lo, hi, constraints)) {
      std::string hint;
      if (constraints > 0) hint = " (with constraints use LN_COBYLA, GN_ISRES, GN_ORIG_DIRECT or AUGLAG with a local_algorithm)";
      r.fail(r.has("algorithm") ? "algorithm" : "", algorithm_name(s.algorithm) + " does not take this problem (" + std::to_string(lo.size()) +
                                                        " parameters, " + std::to_string(constraints) + " constraints): " + *why + hint);
    }
  }

  void read_starts(Reader& r) {
    SearchSpec& s = s_.search;
    s.starts = r.whole("starts", 1, 1, 100000);
    s.seed = r.whole("seed", 0, 0, ~std::uint64_t{0});
    if (r.has("start_spread")) {
      s.start_spread = r.number("start_spread");
      if (!(s.start_spread > 0 && s.start_spread <= 1)) r.fail("start_spread", "must be in (0, 1], got " + json(s.start_spread).dump());
    }
  }

  // A calibration whose "algorithm" names a Ceres trust region (any other name is NLopt's).
  bool names_trust_region(Reader& r) const {
    if (!r.has("algorithm")) return false;
    const json& a = r.required("algorithm");
    return a.is_string() && trust_region_from_name(a.get<std::string>());
  }

  void read_least_squares(Reader& r) {
    SearchSpec& s = s_.search;
    LeastSquaresSpec ls;
    const std::string name = r.string("algorithm");
    ls.method = *trust_region_from_name(name);
    for (const char* key : {"local_algorithm", "restarts", "constraint_tol", "failures"})
      if (r.has(key))
        r.fail(key, std::string("\"") + key + "\" is for the NLopt algorithms; " + name +
                        " (Ceres) does not take it (a failed simulation is a rejected step that shrinks the trust region)");
    read_starts(r);
    const json& params = r.required("parameters");
    for (std::size_t i = 0; i < s.parameters.size(); ++i) {
      const Parameter& p = s.parameters[i];
      const double model = s_.model_document.at(json::json_pointer(p.param)).get<double>();
      if (!params[i].contains("start") && (model < p.lo || model > p.hi))
        throw InputError(file_, join(join(r.at("parameters"), i), "bounds"),
                         "the start (the model's " + p.param + " = " + format_number(model) + ") lies outside the bounds [" +
                             format_number(p.lo) + ", " + format_number(p.hi) + "]; widen the bounds or give a \"start\"");
    }
    if (const json* j = r.optional("jacobian")) {
      Reader jr(*j, r.at("jacobian"), file_);
      if (jr.has("differences")) {
        const std::string d = jr.string("differences");
        if (d == "forward") ls.differences = Differences::forward;
        else if (d == "central") ls.differences = Differences::central;
        else jr.fail("differences", "unknown differences '" + d + "' (known: forward, central)");
      } else {
        jr.optional("differences");
      }
      ls.relative_step = jr.number("relative_step", ls.relative_step);
      if (!(ls.relative_step > 0 && ls.relative_step <= 0.1))
        jr.fail("relative_step", "must be > 0 and at most 0.1 (a fraction of each parameter's bound width), got " + json(ls.relative_step).dump());
      jr.finish();
    }
    if (const json* j = r.optional("stop")) {
      Reader sr(*j, r.at("stop"), file_);
      for (const char* key : {"maxeval", "maxtime", "xtol_rel", "xtol_abs", "ftol_rel", "ftol_abs", "stopval"})
        if (sr.has(key))
          sr.fail(key, std::string("\"") + key + "\" is an NLopt stop; " + name +
                           " stops on max_iterations, function_tolerance, gradient_tolerance and parameter_tolerance");
      ls.max_iterations = static_cast<int>(sr.whole("max_iterations", static_cast<std::uint64_t>(ls.max_iterations), 1, 1000000));
      for (auto [key, value] : {std::pair<const char*, double*>{"function_tolerance", &ls.function_tolerance},
                                {"gradient_tolerance", &ls.gradient_tolerance},
                                {"parameter_tolerance", &ls.parameter_tolerance}}) {
        *value = sr.number(key, *value);
        if (!(*value >= 0)) sr.fail(key, "must not be negative");
      }
      ls.initial_trust_region_radius = sr.positive("initial_trust_region_radius", ls.initial_trust_region_radius);
      sr.finish();
    }
    ls.rank_tol = r.number("rank_tol", ls.rank_tol);
    if (!(ls.rank_tol >= 0 && ls.rank_tol < 1)) r.fail("rank_tol", "must be in [0, 1), got " + json(ls.rank_tol).dump());
    s_.calibrate.least_squares = ls;
  }

  void read_stop(Reader& r) {
    StopCriteria& st = s_.search.stop;
    const std::size_t n = s_.search.parameters.size();
    st.xtol_rel = 1e-4;
    st.maxeval = 200;
    const json* j = r.optional("stop");
    if (!j) return;
    Reader s(*j, r.at("stop"), file_);
    st.maxeval = static_cast<int>(s.whole("maxeval", 200, 1, 100000000));
    st.maxtime = s.number("maxtime", 0);
    if (st.maxtime < 0) s.fail("maxtime", "must not be negative");
    st.xtol_rel = s.number("xtol_rel", s.has("xtol_abs") ? 0 : 1e-4);
    st.ftol_rel = s.number("ftol_rel", 0);
    st.ftol_abs = s.number("ftol_abs", 0);
    for (const char* key : {"xtol_rel", "ftol_rel", "ftol_abs"})
      if (s.number(key, 0) < 0) s.fail(key, "must not be negative");
    if (const json* x = s.optional("xtol_abs")) {
      if (x->is_number()) st.xtol_abs.assign(n, s.finite(*x, s.at("xtol_abs")));
      else if (x->is_array() && x->size() == n)
        for (std::size_t i = 0; i < n; ++i) st.xtol_abs.push_back(s.finite((*x)[i], join(s.at("xtol_abs"), i)));
      else s.fail("xtol_abs", "expected a number or one number per parameter (" + std::to_string(n) + ")");
      for (double t : st.xtol_abs)
        if (t < 0) s.fail("xtol_abs", "must not be negative");
    }
    if (s.has("stopval")) st.stopval = s.number("stopval");
    s.finish();
  }

  void read_constraint(const json& j, const std::string& where) {
    Reader r(j, where, file_);
    const sweep::OutputField* out = read_output_name(r, "output");
    bool any = false;
    for (const char* key : {"min", "max", "abs_max"}) {
      if (!r.has(key)) continue;
      any = true;
      const double v = r.number(key);
      const std::string name = out->name;
      if (std::string(key) == "min") s_.minimize.constraints.push_back({out, false, v, name + " >= " + format_number(v)});
      else if (std::string(key) == "max") s_.minimize.constraints.push_back({out, true, v, name + " <= " + format_number(v)});
      else {
        if (v < 0) r.fail(key, "must not be negative");
        s_.minimize.constraints.push_back({out, true, v, name + " <= " + format_number(v)});
        s_.minimize.constraints.push_back({out, false, -v, name + " >= " + format_number(-v)});
      }
    }
    if (!any) r.fail("", "give the constraint \"min\", \"max\" or \"abs_max\"");
    r.finish();
  }

  void read_cases(Reader& r) {
    CalibrateSpec& c = s_.calibrate;
    const json* cases = r.optional("cases");
    if (!cases) {
      c.cases.push_back({"model", {}, {}});
      return;
    }
    if (!cases->is_array() || cases->empty()) r.fail("cases", "expected a non-empty array of cases");
    for (std::size_t i = 0; i < cases->size(); ++i) {
      const std::string where = join(r.at("cases"), i);
      Reader cr((*cases)[i], where, file_);
      Case k;
      k.name = cr.string("name");
      for (const Case& other : c.cases)
        if (other.name == k.name) cr.fail("name", "two cases are named '" + k.name + "'");
      if (const json* set = cr.optional("set")) {
        json document = s_.model_document;
        k.set = read_assignments(*set, cr.at("set"), document);
        std::vector<std::string> pointers;
        for (const Override& o : k.set) pointers.push_back(o.pointer);
        check_loads(document, pointers, cr.at("set"));
      }
      k.require = read_requirements(cr);
      cr.finish();
      c.cases.push_back(std::move(k));
    }
  }

  void read_targets(Reader& r) {
    CalibrateSpec& c = s_.calibrate;
    const json& targets = r.array("targets");
    for (std::size_t i = 0; i < targets.size(); ++i) {
      Reader tr(targets[i], join(r.at("targets"), i), file_);
      Target t;
      if (tr.has("case")) {
        const std::string name = tr.string("case");
        bool found = false;
        for (std::size_t k = 0; k < c.cases.size(); ++k)
          if (c.cases[k].name == name) t.case_index = k, found = true;
        if (!found) tr.fail("case", "no case is named '" + name + "'");
      } else {
        tr.optional("case");
        if (c.cases.size() > 1) tr.fail("", "with several cases, say which one: \"case\"");
      }
      t.output = read_output_name(tr, "output");
      int given = 0;
      for (TargetSide side : {TargetSide::equal, TargetSide::at_least, TargetSide::at_most})
        if (tr.has(target_side_key(side))) t.side = side, ++given;
      if (given != 1) tr.fail("", "give exactly one of \"value\", \"min\" and \"max\"");
      t.value = tr.number(target_side_key(t.side));
      t.weight = tr.number("weight", 1);
      if (!(t.weight > 0)) tr.fail("weight", "must be > 0");
      tr.finish();
      c.targets.push_back(t);
    }
  }

  // An output file: its folder is made and checked before anything runs.
  std::string read_file_path(Reader& r, const std::string& key, const std::string& fallback) {
    const std::string path = r.has(key) ? r.string(key) : fallback;
    if (!r.has(key)) r.optional(key);
    try {
      sweep::prepare_output(path, "");
    } catch (const InputError& e) {
      throw InputError(file_, r.at(key), "'" + path + "': " + e.detail());
    }
    return path;
  }

  void read_output(Reader& root) {
    const std::string stem = "results/" + std::filesystem::path(file_).stem().string();
    const json empty = json::object();
    const json* out = root.optional("output");
    Reader r(out ? *out : empty, "/output", file_);
    const bool trace = s_.goal == Goal::zero_crossing && s_.zero.trace;
    if (trace) s_.csv = read_file_path(r, "csv", stem + ".csv");
    else if (s_.goal != Goal::zero_crossing) s_.csv = read_file_path(r, "csv", stem + ".history.csv");
    else if (r.has("csv")) r.fail("csv", "a zero_crossing study without a trace writes no CSV (its result is the JSON)");
    if (s_.goal == Goal::calibrate) s_.fitted_model = read_file_path(r, "model", stem + ".model.json");
    else if (r.has("model")) r.fail("model", "only a calibrate study writes a fitted model");
    r.finish();
  }

  const std::string& file_;
  OptimizeStudy s_;
  sweep::StudyModel model_;
};

}  // namespace

std::vector<std::string> parameter_extremes_refused(const OptimizeStudy& s) {
  std::vector<std::string> refused;
  std::vector<std::pair<const Parameter*, std::string>> params;  // with its pointer in the study
  if (s.goal == Goal::zero_crossing) params.push_back({&s.zero.param, "/optimize/bounds"});
  else
    for (std::size_t i = 0; i < s.search.parameters.size(); ++i)
      params.push_back({&s.search.parameters[i], "/optimize/parameters/" + std::to_string(i) + "/bounds"});
  for (const auto& [p, where] : params)
    for (const double v : {p->lo, p->hi}) {
      const std::string label = p->name + " = " + format_number(v);
      try {
        (void)load_model_explained(s.model_document, {Override{p->param, v}}, {label}, s.model_file);
      } catch (const InputError& error) {
        refused.push_back(where + ": at " + label + ": " + error.what());
      }
    }
  return refused;
}

std::string unmet_requirement(const std::vector<Requirement>& require, const Result& r) {
  for (const Requirement& q : require) {
    const double v = q.output->get(r);
    if (!(v == q.value))
      return std::string(q.output->name) + " is " + sweep::output_text(*q.output, v) + ", required " + sweep::output_text(*q.output, q.value);
  }
  return "";
}

OptimizeStudy load_optimize_study(const std::string& path) {
  try {
    return StudyBuilder(path).build();
  } catch (const InputError&) {
    throw;
  } catch (const json::exception& e) {
    throw InputError(path, "", std::string("malformed study: ") + e.what());
  }
}

}  // namespace jumpsim::optim
