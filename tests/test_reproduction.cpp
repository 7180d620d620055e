// Regression test of the committed reproduction report (issue 5): docs/reproduction.json, written by
// scripts/report.py from scripts/reproduce.sh's runs, is re-simulated in-process on the committed
// configs/prototype.json.
//
// - Every row of the target table: a row the report marks within tolerance must stay within
//   |value - paper| <= tolerance, and every row's value must match the committed report's value
//   (one jump: 1e-6 relative, 1e-9 absolute floor; zero crossings: 1e-4 relative or twice the
//   study's xtol_abs, each refined to that xtol_abs inside a window of two scan spacings around
//   the committed root).
// - Every trend the report claims holds is re-checked with the report's own criterion on its
//   check points (a few points of each sweep, ends and extremes included: the criteria are such
//   that they hold on any subset that keeps those), and those points' values must match too.
//
// When the prototype or the simulator changes on purpose, re-run scripts/reproduce.sh and commit
// docs/ with the change.
#include "support.hpp"

#include "core/forces.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"
#include "optim/roots.hpp"
#include "optim/study.hpp"
#include "sweep/evaluate.hpp"
#include "sweep/outputs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace jumpsim {
namespace {

using nlohmann::json;

constexpr double kOneJumpRel = 1e-6;   // outputs of one jump, relative ...
constexpr double kOneJumpAbs = 1e-9;   // ... with this absolute floor (values near zero)
constexpr double kZeroRel = 1e-4;      // zero crossings, relative
constexpr int kWindowScan = 5;         // scan points in the window around a committed root
constexpr double kCOnOutline = 1e-4;   // m: how far outside its module's outline C may lie (report.py's C_ON_OUTLINE_TOL)
const char* const kRerun = " (if the change is intended, re-run scripts/reproduce.sh and commit docs/)";

const json& report() {
  static const json doc = test::read_document("docs/reproduction.json");
  return doc;
}

bool close(double value, double committed, double rel, double abs_floor) {
  return std::abs(value - committed) <= rel * std::max(std::abs(value), std::abs(committed)) + abs_floor;
}

double output_of(const Result& r, const std::string& name) {
  const sweep::OutputField* f = sweep::find_output(name);
  if (!f) throw std::runtime_error("unknown output " + name);
  return f->get(r);
}

sweep::PointValues overrides_of(const json& set) {
  sweep::PointValues v;
  for (const auto& [pointer, value] : set.items()) v.push_back({pointer, value});
  return v;
}

TEST(Reproduction, ReportIsOfTheCommittedPrototype) {
  const json& r = report();
  ASSERT_EQ(r.at("format"), "jumpsim-reproduction-1");
  EXPECT_EQ(r.at("model_file"), "configs/prototype.json");
  EXPECT_TRUE(r.at("model") == test::prototype_document())
      << "docs/reproduction.json was generated from another configs/prototype.json" << kRerun;
  EXPECT_EQ(r.at("rows").size(), 11u);
  EXPECT_TRUE(r.at("missing_inputs").empty()) << r.at("missing_inputs").dump();
}

// Issue 5: each inertia must be realisable by its body's mass and size. A mass m within r_max
// of its CoM has at most m r_max^2 about it (all of it on the rim); r_max is the farthest named
// point or outline vertex. The report prints the same check (scripts/report.py, inertia_rows).
TEST(Reproduction, PrototypeInertiasAreRealisable) {
  const Model m = load_model(test::prototype_document(), "prototype.json");
  for (const Body& b : m.bodies) {
    double r_max = 0;
    for (const NamedPoint& p : b.points) r_max = std::max(r_max, (p.local - b.com).norm());
    for (const Vec2& p : b.outline) r_max = std::max(r_max, (p - b.com).norm());
    EXPECT_LE(b.inertia, b.mass * r_max * r_max) << b.name << ": more inertia than its mass can have within " << r_max << " m";
  }
  const json& reported = report().at("inertias");
  ASSERT_EQ(reported.size(), m.bodies.size());
  for (std::size_t i = 0; i < m.bodies.size(); ++i) EXPECT_EQ(reported[i].at("realisable"), true) << m.bodies[i].name;
}

// Issue 19: the baseline jump's EPJ against the paper's mechanism. The report's verdicts (from the
// jump's trajectory) must be what a fresh simulation gives (from its result and the model): the
// spring is in tension whenever the EPJ is open iff it is in tension shut and phi stays in (0, pi),
// where its length grows with phi; the switch relocks only when phi returns to phi0 from above.
std::map<std::string, bool> mechanism_verdicts(const Model& m, const Result& r) {
  const Epj& e = m.epj;
  std::map<std::string, bool> v;
  const double widest = r.epj_max_opening;
  v["tension"] = std::isfinite(widest) && r.epj_preload > 0 && e.phi0 > 0 && e.phi0 + widest < M_PI;
  v["widest opening"] = std::isfinite(widest) && widest * 180 / M_PI >= 5;
  v["open in the air"] = std::isfinite(r.t_relock) && r.t_relock - r.t_takeoff >= 0.010;
  v["widest in the air"] = r.t_epj_max_opening > r.t_takeoff;
  bool relocked = false, stop_hit = false;
  for (const EventRecord& ev : r.events) {
    relocked |= ev.name == "epj_relock";
    for (const JointStop& st : m.stops)
      if (st.joint == m.epj_joint && ev.name == "stop:" + st.name) stop_hit = true;
  }
  v["relocks while closing"] = relocked;
  v["no EPJ stop"] = !stop_hit;
  v["release"] = std::isfinite(r.t_release) && r.t_release <= 0.2 * r.t_takeoff;
  v["spring end C on its body"] = m.bodies[e.module].outline.size() >= 3 && r.epj_arm <= kCOnOutline;
  return v;
}

TEST(Reproduction, TheMechanismChecksAreWhatTheJumpGives) {
  const Model m = load_model(test::prototype_document(), "prototype.json");
  const Result r = simulate(m);
  ASSERT_EQ(r.status, Status::ok) << r.message;
  const std::map<std::string, bool> fresh = mechanism_verdicts(m, r);
  const json& reported = report().at("mechanism");
  ASSERT_EQ(reported.size(), fresh.size());
  for (const json& c : reported) {
    const std::string name = c.at("name");
    ASSERT_TRUE(fresh.count(name)) << name;
    EXPECT_EQ(c.at("holds").get<bool>(), fresh.at(name)) << name << ": the report has " << c.at("value").get<std::string>() << kRerun;
  }
}

// Issue 19: the prototype's EPJ works as the paper describes it (Sec. II-A): released at the start
// of the jump, opened while its spring is stretched, pulled shut by the spring in the air, where the
// switch relocks, with the spring's end C on the rear frame. Each of those checks of the report's
// mechanism section (issue 19's checks 1-3 and 5) must hold on a fresh jump.
TEST(Reproduction, ThePrototypesEpjWorksAsThePapersDoes) {
  const Model m = load_model(test::prototype_document(), "prototype.json");
  const Result r = simulate(m);
  ASSERT_EQ(r.status, Status::ok) << r.message;
  const std::map<std::string, bool> verdict = mechanism_verdicts(m, r);
  for (const char* name : {"tension", "widest opening", "open in the air", "widest in the air", "relocks while closing",
                           "no EPJ stop", "release", "spring end C on its body"})
    EXPECT_TRUE(verdict.at(name)) << name;
  EXPECT_GT(r.epj_preload, 0) << "the spring is in tension while shut";
  EXPECT_GE(r.t_relock - r.t_takeoff, 0.010);
}

// Issue 19's check 5: the rear frame carries the spring's end C, on the lever arm of its outline.
// The check fails when C is moved off the arm (a longer OC) or the arm is taken away (the rear
// frame's 20 x 18 mm box alone, the outline before the arm).
TEST(Reproduction, TheRearFrameCarriesTheSpringsEndCOnItsOutline) {
  const json doc = test::prototype_document();
  ASSERT_EQ(doc.at("bodies").at(1).at("name"), "rear_frame");
  const auto verdict = [](const json& d) {
    const Model m = load_model(d, "prototype.json");
    const Result r = simulate(m);
    EXPECT_EQ(r.epj_arm, epj_c_outside_module(m));
    return mechanism_verdicts(m, r).at("spring end C on its body");
  };
  const Model m = load_model(doc, "prototype.json");
  EXPECT_LE(epj_c_outside_module(m), kCOnOutline);
  EXPECT_TRUE(verdict(doc));

  const double l_oc = doc.at("epj").at("l_oc");
  EXPECT_GT(epj_c_outside_module(load_model(test::with(doc, "/epj/l_oc", l_oc + 0.005), "prototype.json")), 0.002);
  EXPECT_FALSE(verdict(test::with(doc, "/epj/l_oc", l_oc + 0.005)));

  const json box = json::array({json::array({-0.004, -0.004}), json::array({0.016, -0.004}), json::array({0.016, 0.014}),
                                json::array({-0.004, 0.014})});
  const json without_arm = test::with(doc, "/bodies/1/outline", box);
  EXPECT_GT(epj_c_outside_module(load_model(without_arm, "prototype.json")), 0.02);
  EXPECT_FALSE(verdict(without_arm));
}

// At each of the paper's three zero crossings (one value moved from the baseline) the EPJ reaches
// no stop and relocks in the air, as in the report's table beside the mechanism checks.
TEST(Reproduction, AtThePapersZeroCrossingsTheEpjRelocksInTheAirOnNoStop) {
  const json doc = test::prototype_document();
  const json& reported = report().at("crossing_jumps");
  ASSERT_EQ(reported.size(), 3u);
  for (const json& c : reported) {
    sweep::PointValues v{{c.at("param").get<std::string>(), c.at("value")}};
    const Model m = sweep::point_model(doc, v, "prototype.json");
    const Result r = simulate(m);
    const std::string name = c.at("case");
    ASSERT_EQ(r.status, Status::ok) << name << ": " << r.message;
    const std::map<std::string, bool> verdict = mechanism_verdicts(m, r);
    EXPECT_TRUE(verdict.at("no EPJ stop")) << name;
    EXPECT_TRUE(std::isfinite(r.t_relock) && r.t_relock >= r.t_takeoff) << name << ": relocks in the air";
    EXPECT_EQ(c.at("relocks_in_air").get<bool>(), std::isfinite(r.t_relock) && r.t_relock >= r.t_takeoff) << name << kRerun;
    EXPECT_TRUE(c.at("stops").empty()) << name << kRerun;
  }
}

// Rows 1-8: one jump with and one without the EPJ.
TEST(Reproduction, OneJumpRowsStayWhereTheReportSays) {
  std::map<std::string, Result> by_case;
  for (const json& row : report().at("rows")) {
    if (row.at("kind") != "run") continue;
    const std::string c = row.at("case");
    SCOPED_TRACE(row.at("quantity").get<std::string>());
    if (!by_case.count(c)) {
      const std::string model = row.at("model");
      json doc = test::read_document(model);
      for (const auto& [pointer, value] : row.at("set").items()) doc = test::with(doc, pointer, value);
      by_case[c] = simulate(test::model_from(doc, model));
    }
    const Result& res = by_case[c];
    if (row.at("value").is_null()) {
      EXPECT_TRUE(res.status != Status::ok || std::isnan(output_of(res, row.at("output"))))
          << "the report has no value, the jump now gives one" << kRerun;
      continue;
    }
    ASSERT_EQ(res.status, Status::ok) << res.message;
    const double v = output_of(res, row.at("output"));
    const double committed = row.at("value"), paper = row.at("paper"), tol = row.at("tolerance");
    EXPECT_TRUE(close(v, committed, kOneJumpRel, kOneJumpAbs))
        << row.at("output").get<std::string>() << " = " << format_number(v) << ", the report has "
        << format_number(committed) << kRerun;
    if (row.at("within").get<bool>()) {
      EXPECT_LE(std::abs(v - paper), tol) << "the report claims this row within tolerance";
    }
  }
}

// Rows 9-11: the zero crossings of omega_final, with the committed zero_*.json study's settings,
// refined inside a window of two scan spacings around the committed root.
TEST(Reproduction, ZeroCrossingRowsStayWhereTheReportSays) {
  for (const json& row : report().at("rows")) {
    if (row.at("kind") != "zero_crossing") continue;
    SCOPED_TRACE(row.at("quantity").get<std::string>());
    const optim::OptimizeStudy study = optim::load_optimize_study(test::source_path(row.at("study")));
    ASSERT_EQ(study.goal, optim::Goal::zero_crossing);
    const optim::ZeroCrossingSpec& z = study.zero;
    EXPECT_EQ(z.param.param, row.at("param").get<std::string>()) << kRerun;
    EXPECT_EQ(std::string(z.output->name), row.at("output").get<std::string>()) << kRerun;
    const sweep::PointEvaluator evaluator(study.model_document, study.model_file);
    auto sample = [&](double x, const sweep::PointResult& r) {
      optim::Sample s;
      s.x = x;
      s.status = r.status;
      if (r.simulated && r.result.status == Status::ok) s.f = z.output->get(r.result);
      return s;
    };
    const optim::PointFn point = [&](double x) { return sample(x, evaluator.evaluate({{z.param.param, x}})); };
    const optim::BatchFn batch = [&](const std::vector<double>& xs) {
      std::vector<sweep::PointValues> pts;
      for (double x : xs) pts.push_back({{z.param.param, x}});
      const std::vector<sweep::PointResult> rs = evaluator.evaluate(pts, 0);
      std::vector<optim::Sample> out;
      for (std::size_t i = 0; i < xs.size(); ++i) out.push_back(sample(xs[i], rs[i]));
      return out;
    };
    optim::RootSettings settings = z.roots;
    if (row.at("value").is_null()) {  // the report found none: the whole range must still have none
      const optim::RootReport rep = optim::find_roots(settings, batch, point);
      for (const optim::Root& root : rep.roots) {
        EXPECT_NE(root.kind, optim::RootKind::crossing) << "a crossing at " << format_number(root.value) << kRerun;
      }
      continue;
    }
    const double committed = row.at("value"), paper = row.at("paper"), tol = row.at("tolerance");
    const double spacing = (settings.hi - settings.lo) / std::max(1, settings.scan - 1);
    settings.xtol_abs = settings.xtol();
    settings.lo = std::max(settings.lo, committed - 2 * spacing);
    settings.hi = std::min(settings.hi, committed + 2 * spacing);
    settings.scan = kWindowScan;
    const optim::RootReport rep = optim::find_roots(settings, batch, point);
    const optim::Root* best = nullptr;
    for (const optim::Root& root : rep.roots)
      if (root.kind == optim::RootKind::crossing && (!best || std::abs(root.value - committed) < std::abs(best->value - committed)))
        best = &root;
    ASSERT_NE(best, nullptr) << "no crossing in [" << format_number(settings.lo) << ", " << format_number(settings.hi)
                             << "] around the report's " << format_number(committed) << kRerun;
    EXPECT_TRUE(close(best->value, committed, kZeroRel, 2 * settings.xtol()))
        << "crossing at " << format_number(best->value) << ", the report has " << format_number(committed) << kRerun;
    if (row.at("within").get<bool>()) {
      EXPECT_LE(std::abs(best->value - paper), tol) << "the report claims this row within tolerance";
    }
  }
}

// The report's trend criteria (scripts/report.py, evaluate_check), on freshly simulated values.
double drawdown(const std::vector<double>& v, bool rising) {
  double worst = 0, best = v.front();
  for (std::size_t i = 1; i < v.size(); ++i) {
    worst = std::max(worst, rising ? best - v[i] : v[i] - best);
    best = rising ? std::max(best, v[i]) : std::min(best, v[i]);
  }
  return worst;
}

double spread(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end()); }

bool criterion_holds(const json& check, const std::vector<std::vector<double>>& vals, std::string& why) {
  const std::string kind = check.at("kind");
  for (const auto& v : vals)
    if (v.empty()) return why = "empty series", false;
  if (kind == "rises" || kind == "falls") {
    const bool rising = kind == "rises";
    const std::vector<double>& v = vals.at(0);
    const double tol = check.at("tolerance"), dd = drawdown(v, rising);
    const double change = rising ? v.back() - v.front() : v.front() - v.back();
    why = "drawdown " + format_number(dd) + ", change " + format_number(change) + ", tolerance " + format_number(tol);
    bool ok = v.size() >= 2 && dd <= tol && change > tol;
    if (check.value("sign_change", false)) ok = ok && (rising ? v.front() < 0 && v.back() > 0 : v.front() > 0 && v.back() < 0);
    return ok;
  }
  if (kind == "band") {
    const double lo = check.at("lo"), hi = check.at("hi");
    const auto [mn, mx] = std::minmax_element(vals.at(0).begin(), vals.at(0).end());
    why = "range " + format_number(*mn) + " .. " + format_number(*mx);
    return *mn >= lo && *mx <= hi;
  }
  if (kind == "below") {
    if (vals.at(0).size() != vals.at(1).size()) return why = "series of different lengths", false;
    for (std::size_t i = 0; i < vals[0].size(); ++i)
      if (!(vals[0][i] < vals[1][i])) return why = "point " + std::to_string(i) + " not below", false;
    return true;
  }
  if (kind == "little") {
    const double ratio = check.at("ratio");
    why = "spreads " + format_number(spread(vals.at(0))) + " (EPJ), " + format_number(spread(vals.at(1))) + " (no EPJ)";
    return spread(vals.at(1)) <= ratio * spread(vals.at(0));
  }
  if (kind == "negative") {
    for (const auto& v : vals)
      for (double x : v)
        if (!(x < 0)) return why = "value " + format_number(x), false;
    return true;
  }
  why = "unknown criterion " + kind;
  return false;
}

TEST(Reproduction, TrendsTheReportClaimsStillHold) {
  std::map<std::string, sweep::PointResult> cache;  // key: model, set, param, x
  int claimed = 0;
  for (const json& t : report().at("trends")) {
    const json& check = t.at("check");
    SCOPED_TRACE(t.at("name").get<std::string>());
    std::vector<std::vector<double>> values;
    for (const json& s : check.at("series")) {
      SCOPED_TRACE(s.at("label").get<std::string>());
      const std::string model = s.at("model");
      const sweep::PointEvaluator evaluator(test::read_document(model), model);
      const std::string prefix = model + s.at("set").dump() + s.at("param").get<std::string>() + "=";
      std::vector<sweep::PointValues> todo;
      std::vector<std::string> keys;
      for (const json& x : s.at("x")) {
        const std::string key = prefix + x.dump();
        keys.push_back(key);
        if (cache.count(key)) continue;
        sweep::PointValues v = overrides_of(s.at("set"));
        v.push_back({s.at("param").get<std::string>(), x});
        todo.push_back(v);
        cache[key];  // reserved; filled below in order
      }
      const std::vector<sweep::PointResult> results = evaluator.evaluate(todo, 0);
      std::size_t next = 0;
      for (const std::string& key : keys)
        if (!cache[key].simulated && cache[key].status.empty()) cache[key] = results.at(next++);
      std::vector<double> fresh;
      for (std::size_t i = 0; i < keys.size(); ++i) {
        const sweep::PointResult& r = cache[keys[i]];
        const double committed = s.at("values").at(i);
        ASSERT_TRUE(r.simulated && r.result.status == Status::ok)
            << s.at("param").get<std::string>() << " = " << s.at("x").at(i).dump() << ": " << r.status << " " << r.message << kRerun;
        const double v = output_of(r.result, s.at("output"));
        EXPECT_TRUE(close(v, committed, kOneJumpRel, kOneJumpAbs))
            << s.at("param").get<std::string>() << " = " << s.at("x").at(i).dump() << ": " << s.at("output").get<std::string>()
            << " = " << format_number(v) << ", the report has " << format_number(committed) << kRerun;
        fresh.push_back(v);
      }
      values.push_back(fresh);
    }
    if (!t.at("holds").get<bool>()) continue;
    ++claimed;
    std::string why;
    EXPECT_TRUE(criterion_holds(check, values, why)) << "the report claims: " << t.at("claim").get<std::string>()
                                                     << "; now " << why << kRerun;
  }
  RecordProperty("trends_claimed", claimed);
}

}  // namespace
}  // namespace jumpsim
