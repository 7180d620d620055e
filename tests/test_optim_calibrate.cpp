// calibrate studies end to end (optim/calibrate): the residual table, weighted targets, the
// least-squares method on the real simulator (recovery, bounds, identifiability, failures,
// threads), with short fits of one to three parameters.
#include "core/load.hpp"
#include "core/simulate.hpp"
#include "optim/drivers.hpp"
#include "optim/study.hpp"
#include "support.hpp"
#include "sweep/engine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::run_cli;
using test::slurp;
using test::TempDir;

json prototype_with(const std::vector<Override>& set) {
  json doc = test::compression_prototype_document();
  for (const Override& o : set) apply_override(doc, o, "prototype.json");
  return doc;
}

Result result_of(const json& doc) { return simulate(load_model(doc, "prototype.json")); }

// A calibrate study next to a copy of the prototype; history and fitted model in the folder.
std::string write_study(const TempDir& dir, json optimize) {
  dir.write("prototype.json", test::compression_prototype_document().dump(2));
  optimize["mode"] = "calibrate";
  const json s = {{"model", "prototype.json"},
                  {"optimize", std::move(optimize)},
                  {"output", {{"csv", dir.file("history.csv")}, {"model", dir.file("fitted.json")}}}};
  return dir.write("study.json", s.dump(2));
}

json run_study(const std::string& path, optim::RunSettings settings = {}) {
  return optim::run_optimize_study(optim::load_optimize_study(path), settings);
}

double k0() { return test::compression_prototype_document()["epj"]["stiffness"]; }

json stiffness_parameter(double lo, double hi, double start) {
  return {{"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {lo, hi}}, {"start", start}};
}

TEST(Calibrate, TheResidualTableWeighsEachSquareByItsWeight) {
  // Two targets on outputs the one parameter cannot both meet: the table's weighted square is
  // weight x residual^2, and the objective their sum, for NLopt and for Ceres alike.
  for (const std::string algorithm : {"LN_BOBYQA", "levenberg_marquardt"}) {
    TempDir dir;
    const std::string path =
        write_study(dir, {{"algorithm", algorithm},
                          {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.1 * k0(), k0())})},
                          {"targets", json::array({{{"output", "omega_final"}, {"value", 0.5}, {"weight", 7}},
                                                   {{"output", "jump_height"}, {"value", 0.3}, {"weight", 30}}})}});
    const json j = run_study(path);
    double sum = 0;
    for (const json& row : j.at("residuals")) {
      const double r = row.at("residual"), w = row.at("weight");
      EXPECT_NE(r, 0.0);
      EXPECT_DOUBLE_EQ(row.at("weighted_square").get<double>(), w * r * r) << algorithm;
      EXPECT_DOUBLE_EQ(r, row.at("value").get<double>() - row.at("target").get<double>());
      sum += row.at("weighted_square").get<double>();
    }
    EXPECT_DOUBLE_EQ(j.at("objective").get<double>(), sum) << algorithm;
    EXPECT_EQ(j["residuals"][1]["weight"], 30);
  }
}

TEST(Calibrate, ConflictingTargetsLandAtTheirWeightedMean) {
  // One output, two target values a (weight 1) and b (weight 3): the least-squares optimum has
  // the output at (a + 3 b) / 4, for NLopt and for Ceres; weighing a square by weight^2 (or not
  // at all) would land elsewhere.
  const double lo = 0.9 * k0(), hi = 1.1 * k0();
  const double a = result_of(prototype_with({{"/epj/stiffness", 0.95 * k0()}})).omega_final;
  const double b = result_of(prototype_with({{"/epj/stiffness", 1.05 * k0()}})).omega_final;
  ASSERT_GT(std::abs(a - b), 0.05);
  const double mean = (a + 3 * b) / 4;
  for (const std::string algorithm : {"LN_BOBYQA", "levenberg_marquardt"}) {
    TempDir dir;
    json optimize = {{"algorithm", algorithm},
                     {"parameters", json::array({stiffness_parameter(lo, hi, k0())})},
                     {"targets", json::array({{{"output", "omega_final"}, {"value", a}, {"weight", 1}},
                                              {{"output", "omega_final"}, {"value", b}, {"weight", 3}}})}};
    if (algorithm == "LN_BOBYQA") optimize["stop"] = {{"maxeval", 200}, {"xtol_rel", 1e-10}};
    const json j = run_study(write_study(dir, optimize));
    const double fitted = j["residuals"][0]["value"];
    EXPECT_NEAR(fitted, mean, 1e-5 * std::abs(a - b)) << algorithm;
    // (9/16 + 3/16) (a - b)^2 at the mean
    EXPECT_NEAR(j.at("objective").get<double>(), 0.75 * (a - b) * (a - b), 1e-6 * (a - b) * (a - b)) << algorithm;
  }
}

TEST(Calibrate, LeastSquaresRecoversKnownParametersWithABoundActive) {
  // Targets made with known values: the EPJ stiffness x 1.06, the drive spring x 0.95 and the
  // joint's y at the prototype's own value, which is the lower bound of its range. From a
  // perturbed start the fit returns the first two and ends on the bound for the third.
  const json base = test::compression_prototype_document();
  const double d0 = base["torsion_springs"][0]["stiffness"], y0 = base["epj"]["joint_y"];
  const double k_true = 1.06 * k0(), d_true = 0.95 * d0;
  const json truth = prototype_with({{"/epj/stiffness", k_true}, {"/torsion_springs/0/stiffness", d_true}});
  const Result on = result_of(truth), off = result_of(test::with(truth, "/epj/enabled", false));
  ASSERT_EQ(on.status, Status::ok);
  ASSERT_EQ(off.status, Status::ok);
  TempDir dir;
  const std::string path = write_study(
      dir, {{"algorithm", "levenberg_marquardt"},
            {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.15 * k0(), k0()),
                                        {{"name", "drive"}, {"param", "/torsion_springs/0/stiffness"}, {"bounds", {0.8 * d0, 1.2 * d0}}, {"start", 1.04 * d0}},
                                        {{"name", "y"}, {"param", "/epj/joint_y"}, {"bounds", {y0, y0 + 1e-3}}, {"start", y0 + 2e-4}}})},
            {"cases", json::array({{{"name", "on"}}, {{"name", "off"}, {"set", {{"/epj/enabled", false}}}}})},
            {"targets", json::array({{{"case", "on"}, {"output", "omega_final"}, {"value", on.omega_final}},
                                     {{"case", "on"}, {"output", "jump_height"}, {"value", on.jump_height}, {"weight", 1e4}},
                                     {{"case", "off"}, {"output", "jump_distance"}, {"value", off.jump_distance}, {"weight", 1e4}},
                                     {{"case", "on"}, {"output", "omega_takeoff_body"}, {"value", on.omega_takeoff_body}}})},
            {"jacobian", {{"differences", "central"}}}});
  const json j = run_study(path);
  EXPECT_EQ(j.at("solver"), "ceres");
  EXPECT_EQ(j.at("ceres_termination"), "CONVERGENCE") << j.at("ceres_message");
  EXPECT_NEAR(j["fitted"]["k"].get<double>(), k_true, 1e-4 * k_true);
  EXPECT_NEAR(j["fitted"]["drive"].get<double>(), d_true, 1e-5 * d_true);
  EXPECT_NEAR(j["fitted"]["y"].get<double>(), y0, 1e-9);
  EXPECT_LT(j.at("objective").get<double>(), 1e-10);
  const json& y = j["identifiability"]["parameters"][2];
  EXPECT_EQ(y["name"], "y");
  EXPECT_EQ(y["at_bound"], "lo");
  // The fitted model runs to the targets.
  const Result fitted = result_of(json::parse(slurp(dir.file("fitted.json"))));
  EXPECT_NEAR(fitted.omega_final, on.omega_final, 1e-4);
  // The steps are stated: relative_step x each bound width.
  EXPECT_EQ(j["jacobian"]["differences"], "central");
  EXPECT_NEAR(j["jacobian"]["steps"]["k"].get<double>(), 1e-6 * (1.15 * k0() - 0.9 * k0()), 1e-15 * k0());
  // The history names every evaluation's role, and counts them all.
  const std::string history = slurp(dir.file("history.csv"));
  EXPECT_EQ(history.rfind("start,evaluation,role,k,drive,y,", 0), 0u);
  EXPECT_NE(history.find(",jacobian,"), std::string::npos);
  EXPECT_EQ(static_cast<long>(std::count(history.begin(), history.end(), '\n')) - 1, j.at("evaluations").get<long>());
  // After the targets' outputs, how each case's EPJ ended: "on" relocks, "off" never opens.
  const std::string header = history.substr(0, history.find('\n'));
  EXPECT_NE(header.find(",on.epj_end,off.epj_end,objective,status,message"), std::string::npos) << header;
  const std::string first_row = history.substr(header.size() + 1, history.find('\n', header.size() + 1) - header.size() - 1);
  EXPECT_NE(first_row.find(",relocked,shut,"), std::string::npos) << first_row;
  EXPECT_EQ(j.at("simulations").get<long>(), 2 * j.at("evaluations").get<long>() + 2);
}

TEST(Calibrate, AParameterNoTargetSeesIsReportedAsNotDetermined) {
  // outputs.trajectory_step changes nothing the targets read: its Jacobian column is zero, so
  // it is "not determined", while the stiffness is.
  TempDir dir;
  const std::string path = write_study(
      dir, {{"algorithm", "levenberg_marquardt"},
            {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.1 * k0(), k0()),
                                        {{"name", "step"}, {"param", "/outputs/trajectory_step"}, {"bounds", {1e-4, 1e-2}}, {"start", 1e-3}}})},
            {"targets", json::array({{{"output", "omega_final"}, {"value", 0}}})},
            {"stop", {{"max_iterations", 5}}}});
  const json j = run_study(path);
  const json& id = j.at("identifiability");
  EXPECT_EQ(id.at("rank"), 1);
  EXPECT_EQ(id.at("undetermined_directions"), 1);
  EXPECT_EQ(id["parameters"][1]["name"], "step");
  EXPECT_EQ(id["parameters"][1]["verdict"], "not determined");
  EXPECT_EQ(id["parameters"][1]["determined"].get<double>(), 0.0);
  EXPECT_EQ(id["parameters"][0]["verdict"], "determined");
  EXPECT_EQ(id["singular_values"].size(), 1u);  // min(m, n)
  EXPECT_EQ(j["fitted"]["step"].get<double>(), 1e-3);  // carried along from its start
}

TEST(Calibrate, FailedSimulationsInJacobiansAndStepsAreSurvivedAndCounted) {
  // A stubbed simulator that fails (as a robot that does not relock) above 1.02 k0: the fit's
  // target lies beyond, so its Jacobians and trial steps meet the failure; it ends on the
  // good side, with the failures counted, never aborting.
  const double wall = 1.02 * k0();
  optim::RunSettings settings;
  settings.simulate = [wall](const Model& m) {
    if (m.epj.stiffness > wall) {
      Result r;
      r.status = Status::slip;
      r.message = "stub: beyond the wall";
      return r;
    }
    return sweep::simulate_point(m);
  };
  const double target = result_of(prototype_with({{"/epj/stiffness", 1.05 * k0()}})).omega_final;
  TempDir dir;
  const std::string path = write_study(dir, {{"algorithm", "levenberg_marquardt"},
                                             {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.1 * k0(), 1.0199 * k0())})},
                                             {"targets", json::array({{{"output", "omega_final"}, {"value", target}}})}});
  const json j = run_study(path, settings);
  EXPECT_GT(j.at("failed_evaluations").get<long>(), 0);
  const json& start = j["starts"][0];
  EXPECT_GT(start.at("failures").get<long>(), 0);
  EXPECT_GT(start.at("unsuccessful_steps").get<int>(), 0);
  EXPECT_GT(start.at("one_sided_columns").get<int>() + start.at("held_columns").get<int>(), 0);
  EXPECT_LE(j["fitted"]["k"].get<double>(), wall);
  EXPECT_GE(j["fitted"]["k"].get<double>(), 1.0199 * k0());
  EXPECT_EQ(j["case_status"]["model"], "ok");
  EXPECT_NE(slurp(dir.file("history.csv")).find(",slip,case model: stub: beyond the wall\n"), std::string::npos);
}

TEST(Calibrate, LeastSquaresIsTheSameForAnyThreadCountAndRun) {
  const json base = test::compression_prototype_document();
  const double d0 = base["torsion_springs"][0]["stiffness"];
  TempDir dir;
  const std::string path = write_study(
      dir, {{"algorithm", "dogleg"},
            {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.1 * k0(), 0.95 * k0()),
                                        {{"name", "drive"}, {"param", "/torsion_springs/0/stiffness"}, {"bounds", {0.8 * d0, 1.2 * d0}}}})},
            {"targets", json::array({{{"output", "omega_final"}, {"value", -0.2}}, {{"output", "jump_height"}, {"value", 0.45}, {"weight", 100}}})},
            {"starts", 2},
            {"start_spread", 0.2},
            {"stop", {{"max_iterations", 8}}}});
  std::vector<std::string> fitted, results;
  for (const std::string threads : {"1", "2", "2"}) {
    const auto r = run_cli({"optimize", path, "--threads", threads, "--out", dir.file("r.json")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    fitted.push_back(slurp(dir.file("fitted.json")));
    json j = json::parse(slurp(dir.file("r.json")));
    j.erase("wall_time_s");
    results.push_back(j.dump());
  }
  EXPECT_EQ(fitted[0], fitted[1]);
  EXPECT_EQ(fitted[1], fitted[2]);
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[1], results[2]);
}

// A case's own "require" holds for that case only: the robot without its EPJ never relocks, so
// asking it of that case fails the start (status unmet_require, naming the case), while the same
// requirement on the EPJ case alone fits, and the result lists it with its case.
TEST(Calibrate, ACasesRequireHoldsForThatCaseOnly) {
  const auto cases_required_on = [](const std::string& which) {
    json cases = json::array({{{"name", "on"}}, {{"name", "off"}, {"set", {{"/epj/enabled", false}}}}});
    for (json& c : cases)
      if (c["name"] == which) c["require"] = {{"relocked", true}};
    return cases;
  };
  const json targets = json::array({{{"case", "on"}, {"output", "omega_final"}, {"value", -0.3}},
                                    {{"case", "off"}, {"output", "jump_height"}, {"value", 0.5}}});
  for (const std::string which : {"on", "off"}) {
    TempDir dir;
    const std::string path = write_study(dir, {{"algorithm", "levenberg_marquardt"},
                                               {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.1 * k0(), k0())})},
                                               {"cases", cases_required_on(which)},
                                               {"targets", targets},
                                               {"stop", {{"max_iterations", 3}}}});
    const json j = run_study(path);
    if (which == "on") {
      EXPECT_TRUE(j.at("objective").is_number()) << j.dump().substr(0, 400);
      EXPECT_EQ(j["cases"][0]["require"], json({{"relocked", true}}));
      EXPECT_FALSE(j["cases"][1].contains("require"));
    } else {
      EXPECT_FALSE(j.contains("objective") && j["objective"].is_number()) << j.dump().substr(0, 400);
      EXPECT_NE(slurp(dir.file("history.csv")).find(",unmet_require,\"case off: relocked is false, required true\""), std::string::npos)
          << slurp(dir.file("history.csv"));
    }
  }
}

TEST(Calibrate, ACasesRequireNamesAnOutcome) {
  TempDir dir;
  const std::string path = write_study(dir, {{"algorithm", "levenberg_marquardt"},
                                             {"parameters", json::array({stiffness_parameter(0.9 * k0(), 1.1 * k0(), k0())})},
                                             {"cases", json::array({{{"name", "on"}, {"require", {{"omega_final", 0}}}}})},
                                             {"targets", json::array({{{"case", "on"}, {"output", "omega_final"}, {"value", -0.3}}})}});
  try {
    optim::load_optimize_study(path);
    FAIL() << "a number is not an outcome";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/optimize/cases/0/require/omega_final") << e.what();
  }
}

}  // namespace
}  // namespace jumpsim
