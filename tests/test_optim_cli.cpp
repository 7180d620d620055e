// jumpsim optimize end to end with the real simulator (kept short), and the in-memory batch
// evaluation it uses (sweep/evaluate).
#include "core/load.hpp"
#include "core/simulate.hpp"
#include "optim/drivers.hpp"
#include "optim/study.hpp"
#include "support.hpp"
#include "sweep/csv.hpp"
#include "sweep/evaluate.hpp"
#include "sweep/outputs.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::run_cli;
using test::slurp;
using test::TempDir;

// A study next to a copy of the prototype, outputs in the same folder.
std::string write_study(const TempDir& dir, json optimize, json output = nullptr) {
  dir.write("prototype.json", test::compression_prototype_document().dump(2));
  json s = {{"model", "prototype.json"}, {"optimize", std::move(optimize)}};
  if (!output.is_null()) s["output"] = std::move(output);
  return dir.write("study.json", s.dump(2));
}

Result result_at(const std::vector<Override>& set) {
  json doc = test::compression_prototype_document();
  for (const Override& o : set) apply_override(doc, o, "prototype.json");
  return simulate(load_model(doc, "prototype.json"));
}

double omega_final_at(const std::vector<Override>& set) { return result_at(set).omega_final; }

TEST(OptimCli, ZeroCrossingOfTheRealModel) {
  TempDir dir;
  const std::string study = write_study(dir, {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}},
                                              {"output", "omega_final"}, {"scan", 6}, {"xtol_abs", 1e-3}});
  const auto r = run_cli({"optimize", study, "--out", dir.file("r.json"), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const json j = json::parse(slurp(dir.file("r.json")));
  ASSERT_EQ(j.at("roots").size(), 1u);
  const json& root = j["roots"][0];
  EXPECT_EQ(root.at("kind"), "crossing");
  const double k = root.at("value");
  EXPECT_GE(k, root["bracket"][0].get<double>());
  EXPECT_LE(k, root["bracket"][1].get<double>());
  EXPECT_LE(root.at("simulations").get<int>(), 30);
  // omega_final really vanishes there, and has opposite signs 0.01 N/m either side.
  EXPECT_LT(std::abs(omega_final_at({{"/epj/stiffness", k}})), 1e-6);
  EXPECT_LT(omega_final_at({{"/epj/stiffness", k - 0.01}}) * omega_final_at({{"/epj/stiffness", k + 0.01}}), 0);
  EXPECT_EQ(j.at("scan").size(), 6u);
  EXPECT_EQ(j.at("simulations").get<int>(), 6 + root["simulations"].get<int>());
  EXPECT_NE(r.err.find("simulations"), std::string::npos);
}

TEST(OptimCli, ResultsDoNotDependOnThreads) {
  TempDir dir;
  const std::string study = write_study(dir, {{"mode", "zero_crossing"}, {"param", "/epj/joint_y"}, {"bounds", {0.004, 0.007}},
                                              {"output", "omega_final"}, {"scan", 5}, {"xtol_abs", 1e-8}});
  const auto one = run_cli({"optimize", study, "--threads", "1"}), two = run_cli({"optimize", study, "--threads", "2"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  ASSERT_EQ(two.exit_code, 0) << two.err;
  json a = json::parse(one.out), b = json::parse(two.out);
  a.erase("wall_time_s"), b.erase("wall_time_s");
  EXPECT_EQ(a, b);
}

TEST(OptimCli, FailedScanPointsAreReportedNotSkipped) {
  // Stiff springs make the EPJ miss its relock in the current prototype (its module rests on the
  // opening stop): ok jumps, which the study's "require" turns into failed points.
  TempDir dir;
  const std::string study = write_study(dir, {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {2500, 4000}},
                                              {"output", "omega_final"}, {"scan", 4}, {"require", {{"relocked", true}}}});
  const auto r = run_cli({"optimize", study});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  int failed = 0;
  for (const json& s : j.at("scan"))
    if (s.at("status") != "ok") {
      ++failed;
      EXPECT_TRUE(s.at("output").is_null());
      EXPECT_EQ(s.at("status"), optim::kUnmetRequire);
      EXPECT_EQ(s.at("message"), "relocked is false, required true");
    }
  EXPECT_GT(failed, 0);
  EXPECT_EQ(j.at("failed_scan_points").get<int>(), failed);
  EXPECT_NE(j.at("message").get<std::string>().find("scanned points failed"), std::string::npos);
}

// The result names its parameter by the element's name, however the study wrote it; so do the
// trace's and a message about a parameter.
TEST(OptimCli, AZeroCrossingWritesItsParameterByName) {
  TempDir dir;
  const std::string study = write_study(dir, {{"mode", "zero_crossing"},
                                              {"param", "/torsion_springs/0/stiffness"},
                                              {"bounds", {0.28, 0.32}},
                                              {"output", "omega_final"},
                                              {"scan", 2},
                                              {"trace", {{"param", "/bodies/0/mass"}, {"values", {0.12}}}}},
                                        {{"csv", dir.file("trace.csv")}});
  const auto r = run_cli({"optimize", study, "--threads", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("param"), "/torsion_springs/drive/stiffness");
  EXPECT_EQ(j.at("trace").at("param"), "/bodies/body/mass");
  json twice = json::parse(slurp(study));
  twice["optimize"]["trace"]["param"] = "/torsion_springs/drive/stiffness";
  const std::string clash = dir.write("clash.json", twice.dump());
  const auto refused = run_cli({"optimize", clash});
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("/torsion_springs/drive/stiffness is the parameter whose roots are traced"), std::string::npos) << refused.err;
}

// A heavier robot whose crossing lies where the EPJ does not relock but the module rests on its
// opening stop: rigid in the air, so omega_final is defined and the root is found. Requiring a
// relock leaves no root, and every point past the relock limit is a failed scan point.
TEST(OptimCli, ZeroCrossingOfAHeavierBodyThatLandsOnItsStop) {
  const std::string study = test::source_path("tests/models/zero_stiffness_heavy_body.json");
  const auto r = run_cli({"optimize", study, "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j.at("roots").size(), 1u) << r.err;
  const json& root = j["roots"][0];
  EXPECT_EQ(root.at("kind"), "crossing");
  const double k = root.at("value");
  json doc = test::compression_prototype_document();
  doc["bodies"][0]["mass"] = 0.35;
  auto at = [&](double stiffness) {
    doc["epj"]["stiffness"] = stiffness;
    return simulate(load_model(doc, "heavy.json"));
  };
  const Result there = at(k);
  EXPECT_EQ(there.status, Status::ok);
  EXPECT_EQ(there.epj_end, EpjEnd::on_stop);  // the case the old no_relock status hid
  EXPECT_LT(std::abs(there.omega_final), 1e-6);
  EXPECT_LT(at(k - 0.01).omega_final * at(k + 0.01).omega_final, 0);
  EXPECT_EQ(j.at("failed_scan_points"), 0);
  // Each scanned point says how its EPJ ended: relocked below the limit, on its stop above.
  std::set<std::string> ends;
  for (const json& s : j.at("scan")) ends.insert(s.at("epj_end").get<std::string>());
  EXPECT_EQ(ends, (std::set<std::string>{"relocked", "on_stop"}));
  // The answer ends stderr: the root with its kind, in the JSON's units.
  char shown[32];
  std::snprintf(shown, sizeof shown, "%.6g", k);
  EXPECT_NE(r.err.find("jumpsim optimize: root 0: stiffness = " + std::string(shown) + " (crossing), omega_final = "), std::string::npos) << r.err;

  // With "require": {"relocked": true} the same points fail past the relock limit.
  TempDir dir;
  json s = json::parse(slurp(study));
  s["model"] = test::source_path("configs/alternatives/prototype_compression.json");
  s["optimize"]["require"] = {{"relocked", true}};
  const auto required = run_cli({"optimize", dir.write("s.json", s.dump()), "--threads", "2"});
  ASSERT_EQ(required.exit_code, 0) << required.err;
  const json jr = json::parse(required.out);
  EXPECT_TRUE(jr.at("roots").empty()) << required.out.substr(0, 400);
  EXPECT_GT(jr.at("failed_scan_points").get<int>(), 0);
  EXPECT_NE(required.err.find("jumpsim optimize: no root of omega_final in stiffness = 1000 .. 1800"), std::string::npos) << required.err;
}

TEST(OptimCli, RequireNamesAnOutcome) {
  TempDir dir;
  auto error_of = [&](const json& require) {
    const std::string study = write_study(dir, {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}},
                                                {"output", "omega_final"}, {"require", require}});
    return run_cli({"optimize", study});
  };
  auto r = error_of({{"jump_height", 1}});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/optimize/require/jump_height: 'jump_height' is not an outcome"), std::string::npos) << r.err;
  r = error_of({{"relocked", "yes"}});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/optimize/require/relocked: expected true or false"), std::string::npos) << r.err;
  r = error_of({{"epj_end", "closed"}});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/optimize/require/epj_end: expected one of shut, relocked, on_stop, open, got \"closed\""), std::string::npos) << r.err;
  r = error_of(json::array({"relocked"}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/optimize/require: expected an object"), std::string::npos) << r.err;
  // A category is an outcome to require, not a number to find the roots of.
  const std::string study = write_study(dir, {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}, {"output", "epj_end"}});
  r = run_cli({"optimize", study});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/optimize/output: 'epj_end' is a category, not a number"), std::string::npos) << r.err;
}

TEST(OptimCli, TraceWritesACurveOfRoots) {
  // The prototype's joint x, 1 mm forward (both with a crossing in 300..4000 N/m: the calibrated
  // prototype's baseline lies between its crossings) and 8 mm back, where omega_final stays below
  // zero for every stiffness that relocks.
  const double x0 = test::compression_prototype_document()["epj"]["joint_x"], x1 = x0 + 0.001, x_none = x0 - 0.008;
  TempDir dir;
  const std::string study = write_study(dir,
                                        {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {300, 4000}},
                                         {"output", "omega_final"}, {"scan", 12}, {"xtol_abs", 1e-2},
                                         {"require", {{"relocked", true}}},
                                         {"trace", {{"name", "x"}, {"param", "/epj/joint_x"}, {"values", {x0, x1, x_none}}}}},
                                        {{"csv", dir.file("trace.csv")}});
  const auto r = run_cli({"optimize", study});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = slurp(dir.file("trace.csv"));
  std::istringstream lines(csv);
  std::string header, row1, row2, row3;
  std::getline(lines, header), std::getline(lines, row1), std::getline(lines, row2), std::getline(lines, row3);
  EXPECT_EQ(header, "x,root,stiffness,kind,omega_final,bracket_lo,bracket_hi,simulations,failed_scan_points,message");
  EXPECT_EQ(row1.rfind(format_number(x0) + ",0,", 0), 0u) << row1;
  EXPECT_NE(row1.find(",crossing,"), std::string::npos);
  EXPECT_EQ(row2.rfind(format_number(x1) + ",0,", 0), 0u) << row2;
  EXPECT_NE(row3.find(",none,"), std::string::npos) << row3;  // no crossing that relocks in 300..4000 8 mm back
  // Along the curve omega_final stays zero: k* moves against x when omega_final rises with both
  // (or falls with both), with x when they act in opposite senses.
  const double k1 = std::stod(row1.substr(row1.find(",0,") + 3)), k2 = std::stod(row2.substr(row2.find(",0,") + 3));
  const double d_omega_dx = omega_final_at({{"/epj/joint_x", x0 + 1e-4}}) - omega_final_at({{"/epj/joint_x", x0 - 1e-4}});
  const double d_omega_dk = omega_final_at({{"/epj/stiffness", k1 + 10}, {"/epj/joint_x", x0}}) -
                            omega_final_at({{"/epj/stiffness", k1 - 10}, {"/epj/joint_x", x0}});
  EXPECT_LT((k2 - k1) * d_omega_dx * d_omega_dk, 0);
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("curve").size(), 3u);
}

// "require" in a design study: a point without the outcome is a failed evaluation (status
// unmet_require in the history), and the best point has it. The prototype lands on its opening
// stop at the stiff end of 2000..3000 N/m, where omega_final is largest.
TEST(OptimCli, RequireKeepsTheBestPointToOutcomesThatMeetIt) {
  TempDir dir;
  const std::string study = write_study(
      dir,
      {{"mode", "maximize"},
       {"objective", "omega_final"},
       {"parameters", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {2000, 3000}}, {"start", 2200}}})},
       {"require", {{"epj_end", "relocked"}}},
       {"stop", {{"maxeval", 30}, {"xtol_abs", 1}}}},
      {{"csv", dir.file("history.csv")}});
  const auto r = run_cli({"optimize", study});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j.at("best").is_object()) << r.out.substr(0, 300);
  EXPECT_EQ(j["best"]["result"]["epj_end"], "relocked");
  EXPECT_EQ(j["best"]["result"]["relocked"], true);
  // The history says how each point's EPJ ended, as a sweep CSV does: an unmet point's
  // outcome is the one its message names, and a point that met it relocked.
  std::istringstream history(slurp(dir.file("history.csv")));
  std::string line;
  std::getline(history, line);
  ASSERT_EQ(line, "start,evaluation,k,omega_final,epj_end,relocked,nlopt_objective,status,message");
  std::set<std::string> statuses;
  for (std::vector<std::string> f; std::getline(history, line);) {
    ASSERT_TRUE(sweep::split_csv_line(line, f) && f.size() == 9) << line;
    statuses.insert(f[7]);
    if (f[7] == "unmet_require") {
      EXPECT_EQ(f[8], "epj_end is " + f[4] + ", required relocked") << line;
      EXPECT_EQ(f[5], "false") << line;
    } else {
      EXPECT_EQ(f[7], "ok") << line;
      EXPECT_EQ(f[4], "relocked") << line;
      EXPECT_EQ(f[5], "true") << line;
    }
  }
  EXPECT_EQ(statuses, (std::set<std::string>{"ok", "unmet_require"}));
  EXPECT_NE(r.err.find("jumpsim optimize: best: omega_final = "), std::string::npos) << r.err;
}

TEST(OptimCli, MaximiseUnderAConstraint) {
  TempDir dir;
  const std::string study = write_study(
      dir,
      {{"mode", "maximize"},
       {"objective", "jump_distance"},
       {"parameters", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}}})},
       {"constraints", json::array({{{"output", "omega_final"}, {"abs_max", 0.05}}})},
       {"starts", 2},
       {"stop", {{"maxeval", 40}, {"xtol_abs", 1e-3}}}},
      {{"csv", dir.file("history.csv")}});
  const auto r = run_cli({"optimize", study});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  const json& best = j.at("best");
  EXPECT_TRUE(best.at("feasible").get<bool>());
  EXPECT_LE(std::abs(best["result"]["omega_final"].get<double>()), 0.05 + 1e-6);
  EXPECT_EQ(best["result"]["status"], "ok");
  EXPECT_EQ(best.at("jump_distance"), best["result"]["jump_distance"]);
  for (const json& c : best.at("constraints")) EXPECT_TRUE(c.at("satisfied").get<bool>());
  // Across the narrow band where |omega_final| <= 0.05 the distance changes monotonically with k,
  // so the constraint binds at the best point, and a step into the band does not go farther.
  const double k = best["parameters"]["k"], omega = best["result"]["omega_final"];
  EXPECT_GT(std::abs(omega), 0.045);
  const double into_band = omega < 0 ? k + 10 : k - 10;  // omega_final rises with k
  const Result inside = simulate(load_model(test::with(test::compression_prototype_document(), "/epj/stiffness", into_band), "p"));
  ASSERT_EQ(inside.status, Status::ok);
  EXPECT_LT(std::abs(inside.omega_final), std::abs(omega));
  EXPECT_LT(inside.jump_distance, best["result"]["jump_distance"].get<double>());
  EXPECT_EQ(j.at("starts").size(), 2u);
  EXPECT_FALSE(j["starts"][0].at("nlopt_result").get<std::string>().empty());
  // One history row per evaluation.
  const std::string history = slurp(dir.file("history.csv"));
  EXPECT_EQ(history.rfind("start,evaluation,k,jump_distance,omega_final,epj_end,relocked,nlopt_objective,status,message\n", 0), 0u);
  EXPECT_EQ(std::count(history.begin(), history.end(), '\n'), j.at("evaluations").get<long>() + 1);
}

TEST(OptimCli, CalibrationRecoversKnownParametersFromAPerturbedStart) {
  // Targets generated with known values (the prototype's EPJ stiffness and drive spring
  // x 1.08 and x 0.92), with and without the EPJ; the fit starts from x 0.92 and x 1.08.
  json doc = test::compression_prototype_document();
  const double k0 = doc["epj"]["stiffness"], d0 = doc["torsion_springs"][0]["stiffness"];
  const double k_true = 1.08 * k0, d_true = 0.92 * d0;
  const std::vector<Override> truth{{"/epj/stiffness", k_true}, {"/torsion_springs/0/stiffness", d_true}};
  for (const Override& o : truth) apply_override(doc, o, "prototype.json");
  const Result on = simulate(load_model(doc, "p")), off = simulate(load_model(test::with(doc, "/epj/enabled", false), "p"));
  // A third case holds the fitted stiffness at a value of its own (as the paper's zero
  // crossing at 1566 N/m does while the baseline stiffness is fitted): its set must win.
  const double k_held = 0.9 * k0;
  const Result held = simulate(load_model(test::with(doc, "/epj/stiffness", k_held), "p"));
  ASSERT_EQ(on.status, Status::ok);
  ASSERT_EQ(off.status, Status::ok);
  ASSERT_EQ(held.status, Status::ok);
  TempDir dir;
  const std::string study = write_study(
      dir,
      {{"mode", "calibrate"},
       {"parameters", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {0.8 * k0, 1.15 * k0}}, {"start", 0.92 * k0}},
                                   {{"name", "drive"}, {"param", "/torsion_springs/0/stiffness"}, {"bounds", {0.7 * d0, 1.3 * d0}}, {"start", 1.08 * d0}}})},
       {"cases", json::array({{{"name", "on"}},
                              {{"name", "off"}, {"set", {{"/epj/enabled", false}}}},
                              {{"name", "held"}, {"set", {{"/epj/stiffness", k_held}}}}})},
       {"targets", json::array({{{"case", "on"}, {"output", "omega_final"}, {"value", on.omega_final}},
                                {{"case", "on"}, {"output", "jump_height"}, {"value", on.jump_height}, {"weight", 100}},
                                {{"case", "off"}, {"output", "jump_distance"}, {"value", off.jump_distance}, {"weight", 100}},
                                {{"case", "held"}, {"output", "omega_final"}, {"value", held.omega_final}},
                                // met at the truth: costs nothing there
                                {{"case", "off"}, {"output", "jump_height"}, {"max", off.jump_height + 0.01}, {"weight", 100}}})},
       {"stop", {{"maxeval", 150}, {"xtol_rel", 1e-9}}}},
      {{"csv", dir.file("history.csv")}, {"model", dir.file("fitted.json")}});
  const auto r = run_cli({"optimize", study});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["fitted"]["k"].get<double>(), k_true, 0.5);
  EXPECT_NEAR(j["fitted"]["drive"].get<double>(), d_true, 1e-4);
  EXPECT_LT(j.at("objective").get<double>(), 1e-8);
  ASSERT_EQ(j.at("residuals").size(), 5u);
  EXPECT_EQ(j["residuals"][4]["side"], "max");
  EXPECT_EQ(j["residuals"][4]["residual"].get<double>(), 0.0);
  EXPECT_EQ(j["residuals"][0]["side"], "value");
  EXPECT_EQ(j["residuals"][2]["case"], "off");
  EXPECT_LT(std::abs(j["residuals"][0]["residual"].get<double>()), 1e-4);
  EXPECT_EQ(j["residuals"][3]["case"], "held");
  EXPECT_LT(std::abs(j["residuals"][3]["residual"].get<double>()), 1e-4);
  EXPECT_EQ(j["cases"][2]["set"]["/epj/stiffness"].get<double>(), k_held);
  // The fitted model is a model file that jumpsim run accepts, with the fitted values.
  const auto run = run_cli({"run", dir.file("fitted.json"), "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NEAR(json::parse(run.out).at("omega_final").get<double>(), on.omega_final, 1e-3);
  EXPECT_EQ(json::parse(slurp(dir.file("fitted.json")))["epj"]["enabled"], true);
}

TEST(OptimCli, BadStudiesExitTwoWithOneLine) {
  TempDir dir;
  const std::string study = write_study(dir, {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {2000, 1000}},
                                              {"output", "omega_final"}});
  const auto r = run_cli({"optimize", study});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, study + ": /optimize/bounds: inverted bounds: lo > hi\n");
  EXPECT_TRUE(r.out.empty());
  const auto threads = run_cli({"optimize", study, "--threads", "0"});
  EXPECT_EQ(threads.exit_code, 2);
  EXPECT_NE(threads.err.find("--threads: must be at least 1"), std::string::npos);
  const auto many = run_cli({"optimize", study, "--threads", "5000"});
  EXPECT_EQ(many.exit_code, 2);
  EXPECT_NE(many.err.find("--threads: must be at most"), std::string::npos) << many.err;
  const auto missing = run_cli({"optimize", dir.file("nope.json")});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1);
}

TEST(OptimEvaluate, BatchInOrderWithStatusesAndSameForAnyThreads) {
  const json doc = test::compression_prototype_document();
  const sweep::PointEvaluator ev(doc, "prototype.json");
  // Two stiffnesses around the prototype's (both relock), a negative one, and a ground too
  // slippery for the stance.
  const double k0 = doc["epj"]["stiffness"], k_lo = 0.9 * k0, k_hi = 1.1 * k0;
  const std::vector<sweep::PointValues> points{
      {{"/epj/stiffness", k_lo}}, {{"/epj/stiffness", -5.0}}, {{"/epj/stiffness", k_hi}}, {{"/ground/mu", 0.05}}};
  const auto one = ev.evaluate(points, 1), two = ev.evaluate(points, 2);
  ASSERT_EQ(one.size(), 4u);
  EXPECT_EQ(one[0].status, "ok");
  EXPECT_EQ(one[1].status, sweep::kInvalidModel);
  EXPECT_FALSE(one[1].simulated);
  EXPECT_NE(one[1].message.find("/epj/stiffness"), std::string::npos);
  // A physical failure, passed on as the simulation's own status.
  EXPECT_EQ(one[3].status, "slip");
  EXPECT_TRUE(one[3].simulated);
  EXPECT_EQ(one[3].status, status_name(result_at({{"/ground/mu", 0.05}}).status));
  EXPECT_EQ(one[2].status, "ok");
  EXPECT_NE(one[0].result.omega_final, one[2].result.omega_final);  // the stiffness matters
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(one[i].status, two[i].status);
    EXPECT_EQ(format_number(one[i].result.omega_final), format_number(two[i].result.omega_final));
  }
  // The same as loading and simulating that model directly.
  EXPECT_EQ(one[0].result.omega_final, omega_final_at({{"/epj/stiffness", k_lo}}));
  EXPECT_EQ(one[2].result.omega_final, omega_final_at({{"/epj/stiffness", k_hi}}));
}

TEST(OptimEvaluate, AThrowingSimulationIsAnInternalErrorResult) {
  const sweep::PointEvaluator ev(test::compression_prototype_document(), "prototype.json", [](const Model&) -> Result { throw std::runtime_error("bug"); });
  const sweep::PointResult r = ev.evaluate(sweep::PointValues{});
  EXPECT_EQ(r.status, sweep::kInternalError);
  EXPECT_EQ(r.message, "bug");
}

TEST(OptimEvaluate, DriverTurnsSimulatorFailuresIntoPenaltiesNotCrashes) {
  // Every simulation throws (a stubbed simulator): the design search reports failures and a
  // forced stop, with no design, instead of crashing.
  TempDir dir;
  const std::string path = write_study(dir,
                                       {{"mode", "minimize"},
                                        {"objective", "jump_height"},
                                        {"parameters", json::array({{{"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}}})},
                                        {"failures", {{"max_consecutive", 3}}}},
                                       {{"csv", dir.file("h.csv")}});
  const optim::OptimizeStudy study = optim::load_optimize_study(path);
  optim::RunSettings settings;
  settings.simulate = [](const Model&) -> Result { throw std::runtime_error("stub"); };
  const json j = optim::run_optimize_study(study, settings);
  EXPECT_TRUE(j.at("best").is_null());
  EXPECT_EQ(j.at("failed_evaluations"), 3);
  EXPECT_NE(j["starts"][0]["nlopt_result"].get<std::string>().find("3 simulations in a row failed (last: internal_error"), std::string::npos);
  EXPECT_NE(slurp(dir.file("h.csv")).find(",internal_error,stub\n"), std::string::npos);
}

}  // namespace
}  // namespace jumpsim
