// Reading optimisation studies (optim/study): what is accepted, and every bad block is an
// InputError naming the study file and the JSON pointer.
#include "optim/study.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace jumpsim::optim {
namespace {

using nlohmann::json;
using test::TempDir;

json zero_block() {
  return {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}, {"output", "omega_final"}, {"scan", 8}};
}
json minimize_block() {
  return {{"mode", "maximize"},
          {"objective", "jump_distance"},
          {"parameters", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}}})},
          {"constraints", json::array({{{"output", "omega_final"}, {"abs_max", 0.05}}})}};
}
json calibrate_block() {
  return {{"mode", "calibrate"},
          {"parameters", json::array({{{"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}}})},
          {"cases", json::array({{{"name", "on"}}, {{"name", "off"}, {"set", {{"/epj/enabled", false}}}}})},
          {"targets", json::array({{{"case", "on"}, {"output", "omega_final"}, {"value", 0}}})}};
}

struct StudyFiles {
  TempDir dir;
  std::string write(const json& study) {
    dir.write("prototype.json", test::compression_prototype_document().dump());
    json s = study;
    if (!s.contains("model")) s["model"] = "prototype.json";
    const std::string mode = s.contains("optimize") && s["optimize"].is_object() ? s["optimize"].value("mode", "") : "";
    if (!s.contains("output") && mode != "zero_crossing") {  // the outputs in the temporary folder, not in results/
      s["output"] = {{"csv", dir.file("out/history.csv")}};
      if (mode == "calibrate") s["output"]["model"] = dir.file("out/fitted.json");
    }
    return dir.write("study.json", s.dump(2));
  }
};

// The study loads with `value` at `pointer` of the block, or fails at `where` with `what`.
void expect_error(json study, const std::string& where, const std::string& what) {
  StudyFiles f;
  const std::string path = f.write(study);
  try {
    load_optimize_study(path);
    FAIL() << "accepted; expected an error at " << where;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.pointer(), where) << e.what();
    EXPECT_NE(e.detail().find(what), std::string::npos) << e.what();
  }
}
json with_block(const json& block, const std::string& pointer, const json& value) {
  return {{"optimize", test::with(block, pointer, value)}};
}
json without_key(const json& block, const std::string& pointer) { return {{"optimize", test::without(block, pointer)}}; }

TEST(OptimStudy, ZeroCrossingDefaults) {
  StudyFiles f;
  const OptimizeStudy s = load_optimize_study(f.write({{"optimize", zero_block()}}));
  EXPECT_EQ(s.goal, Goal::zero_crossing);
  EXPECT_EQ(s.zero.param.name, "stiffness");
  EXPECT_EQ(s.zero.output->name, std::string("omega_final"));
  EXPECT_EQ(s.zero.roots.scan, 8);
  EXPECT_EQ(s.zero.roots.lo, 1000);
  EXPECT_EQ(s.zero.roots.hi, 2000);
  EXPECT_DOUBLE_EQ(s.zero.roots.xtol_abs, 1e-6);
  EXPECT_EQ(s.zero.roots.algorithm, NLOPT_LN_BOBYQA);
  EXPECT_TRUE(s.csv.empty());
}

TEST(OptimStudy, SearchDefaultsAndStart) {
  StudyFiles f;
  const OptimizeStudy s = load_optimize_study(f.write({{"optimize", minimize_block()}}));
  EXPECT_EQ(s.goal, Goal::maximize);
  EXPECT_EQ(s.search.algorithm, NLOPT_LN_COBYLA);  // constraints: COBYLA by default
  ASSERT_EQ(s.minimize.constraints.size(), 2u);    // abs_max: two one-sided constraints
  EXPECT_EQ(s.minimize.constraints[0].text, "omega_final <= 0.05");
  EXPECT_EQ(s.minimize.constraints[1].text, "omega_final >= -0.05");
  EXPECT_EQ(s.search.parameters[0].start, test::compression_prototype_document()["epj"]["stiffness"].get<double>());  // the model's value (inside the bounds)
  EXPECT_EQ(s.search.starts, 1u);
  EXPECT_EQ(s.search.stop.maxeval, 200);
}

TEST(OptimStudy, OneSidedTargetsCostOnlyTheirViolation) {
  StudyFiles f;
  const json block = test::without(test::with(calibrate_block(), "/targets/0/min", 0.1), "/targets/0/value");
  const OptimizeStudy s = load_optimize_study(f.write({{"optimize", block}}));
  const Target& t = s.calibrate.targets.at(0);
  EXPECT_EQ(t.side, TargetSide::at_least);
  EXPECT_EQ(t.value, 0.1);
  EXPECT_EQ(target_residual(t, 0.3), 0.0);
  EXPECT_DOUBLE_EQ(target_residual(t, -0.2), -0.3);
  Target at_most = t;
  at_most.side = TargetSide::at_most;
  EXPECT_DOUBLE_EQ(target_residual(at_most, 0.3), 0.2);
  EXPECT_EQ(target_residual(at_most, -0.2), 0.0);
  Target equal = t;
  equal.side = TargetSide::equal;
  EXPECT_DOUBLE_EQ(target_residual(equal, 0.3), 0.2);
  EXPECT_DOUBLE_EQ(target_residual(equal, -0.2), -0.3);
}

TEST(OptimStudy, CalibrateCasesAndTargets) {
  StudyFiles f;
  const OptimizeStudy s = load_optimize_study(f.write({{"optimize", calibrate_block()}}));
  ASSERT_EQ(s.calibrate.cases.size(), 2u);
  EXPECT_EQ(s.calibrate.cases[1].set.at(0).pointer, "/epj/enabled");
  EXPECT_EQ(s.search.algorithm, NLOPT_LN_BOBYQA);
  EXPECT_EQ(s.search.parameters[0].name, "stiffness");
  EXPECT_NE(s.fitted_model.find("fitted.json"), std::string::npos);
  // A case may hold a fitted parameter at a value of its own.
  const OptimizeStudy held = load_optimize_study(f.write(with_block(calibrate_block(), "/cases/1/set", {{"/epj/stiffness", 900.0}})));
  EXPECT_EQ(held.calibrate.cases[1].set.at(0).pointer, "/epj/stiffness");
}

TEST(OptimStudy, BadBlocksNameTheirPointer) {
  const json z = zero_block(), m = minimize_block(), c = calibrate_block();
  expect_error({{"model", "prototype.json"}}, "/optimize", "missing required value");
  expect_error(with_block(z, "/mode", "bisect"), "/optimize/mode", "unknown mode 'bisect'");
  expect_error(with_block(z, "/bounds", {2000, 2000}), "/optimize/bounds", "empty bounds");
  expect_error(with_block(z, "/bounds", {2000, 1000}), "/optimize/bounds", "inverted bounds");
  expect_error(with_block(z, "/bounds", {1000}), "/optimize/bounds", "expected [lo, hi]");
  expect_error(with_block(z, "/bounds/1", "x"), "/optimize/bounds/1", "expected a number");
  expect_error(with_block(z, "/output", "omega"), "/optimize/output", "unknown output 'omega'");
  expect_error(with_block(z, "/algorithm", "LN_FASTEST"), "/optimize/algorithm", "unknown NLopt algorithm 'LN_FASTEST'");
  expect_error(with_block(z, "/algorithm", "LD_LBFGS"), "/optimize/algorithm", "needs gradients");
  expect_error(with_block(z, "/algorithm", "LN_NEWUOA_BOUND"), "/optimize/algorithm", "cannot refine a bracket");
  expect_error(with_block(z, "/algorithm", "AUGLAG"), "/optimize/algorithm", "wraps a local optimiser");
  expect_error(with_block(z, "/scan", 1), "/optimize/scan", "a whole number from 2");
  expect_error(with_block(z, "/scan", 2.5), "/optimize/scan", "a whole number from 2");
  expect_error(with_block(z, "/xtol_abs", -1), "/optimize/xtol_abs", "must be > 0");
  expect_error(with_block(z, "/max_evaluations", 0), "/optimize/max_evaluations", "a whole number from 1");
  expect_error(with_block(z, "/speed", 1), "/optimize/speed", "unknown key");
  expect_error(with_block(z, "/param", "/epj/stiff"), "/optimize/param", "has no value at /epj/stiff");
  expect_error(with_block(z, "/param", "/epj/enabled"), "/optimize/param", "only numbers can be varied");
  expect_error(with_block(z, "/param", "epj"), "/optimize/param", "not a JSON pointer");
  expect_error(with_block(z, "/trace", {{"param", "/epj/stiffness"}, {"values", {1}}}), "/optimize/trace/param", "trace another one");
  expect_error(with_block(z, "/trace", {{"param", "/epj/joint_x"}}), "/optimize/trace", "\"values\"");
  expect_error(with_block(z, "/trace", {{"param", "/epj/joint_x"}, {"values", json::array()}}), "/optimize/trace/values", "must not be empty");

  expect_error(with_block(m, "/objective", "height"), "/optimize/objective", "unknown output 'height'");
  expect_error(with_block(m, "/algorithm", "LN_BOBYQA"), "/optimize/algorithm", "does not take this problem");
  const json auglag = test::with(m, "/algorithm", "AUGLAG");
  expect_error(with_block(auglag, "/local_algorithm", "LD_MMA"), "/optimize/local_algorithm", "needs gradients");
  expect_error(with_block(m, "/local_algorithm", "LN_BOBYQA"), "/optimize/local_algorithm", "does not use a local algorithm");
  expect_error(with_block(m, "/constraints/0", {{"output", "omega_final"}}), "/optimize/constraints/0", "\"min\", \"max\" or \"abs_max\"");
  expect_error(with_block(m, "/constraints/0/abs_max", -1), "/optimize/constraints/0/abs_max", "must not be negative");
  expect_error(with_block(m, "/parameters", json::array()), "/optimize/parameters", "must not be empty");
  expect_error(with_block(m, "/parameters/0/start", 500), "/optimize/parameters/0/start", "within the bounds");
  expect_error(with_block(m, "/parameters/0/bounds", {3, 1}), "/optimize/parameters/0/bounds", "inverted");
  expect_error(with_block(m, "/parameters/1", {{"param", "/epj/stiffness"}, {"bounds", {1, 2}}}), "/optimize/parameters/1/param",
               "already a parameter");
  expect_error(with_block(m, "/starts", 0), "/optimize/starts", "a whole number from 1");
  expect_error(with_block(m, "/start_spread", 0), "/optimize/start_spread", "must be in (0, 1]");
  expect_error(with_block(m, "/start_spread", 1.5), "/optimize/start_spread", "must be in (0, 1]");
  expect_error(with_block(m, "/start_spread", "wide"), "/optimize/start_spread", "expected a number");
  expect_error(with_block(m, "/restarts", -1), "/optimize/restarts", "a whole number from 0");
  expect_error(with_block(m, "/restarts", 2.5), "/optimize/restarts", "a whole number from 0");
  expect_error(with_block(m, "/stop", {{"maxevals", 3}}), "/optimize/stop/maxevals", "unknown key");
  expect_error(with_block(m, "/stop", {{"xtol_abs", {1, 2}}}), "/optimize/stop/xtol_abs", "one number per parameter");
  expect_error(with_block(m, "/failures", {{"max_consecutive", 0}}), "/optimize/failures/max_consecutive", "a whole number from 1");

  expect_error(with_block(c, "/targets/0/case", "of"), "/optimize/targets/0/case", "no case is named 'of'");
  expect_error(without_key(c, "/targets/0/case"), "/optimize/targets/0", "say which one");
  expect_error(with_block(c, "/targets/0/weight", 0), "/optimize/targets/0/weight", "must be > 0");
  expect_error(with_block(c, "/targets/0/min", 1), "/optimize/targets/0", "exactly one of \"value\", \"min\" and \"max\"");
  expect_error(without_key(c, "/targets/0/value"), "/optimize/targets/0", "exactly one of");
  expect_error(with_block(c, "/targets/0/vlaue", 1), "/optimize/targets/0/vlaue", "unknown key");
  expect_error({{"optimize", test::without(test::with(c, "/targets/0/max", "big"), "/targets/0/value")}}, "/optimize/targets/0/max",
               "expected a number");
  expect_error(with_block(c, "/cases/1/set", {{"/epj/stiffness", -1.0}}), "/optimize/cases/1/set/~1epj~1stiffness", "must be positive");
  expect_error(with_block(c, "/cases/1/set", {{"/epj/enabled", 1}}), "/optimize/cases/1/set/~1epj~1enabled", "expected a boolean");
  expect_error(with_block(c, "/cases/1/set", {{"/epj/damping", -1.0}}), "/optimize/cases/1/set/~1epj~1damping", "does not accept");
  expect_error(with_block(c, "/cases/1/name", "on"), "/optimize/cases/1/name", "two cases are named 'on'");
}

TEST(OptimStudy, ALeastSquaresCalibrationReadsItsCeresKeys) {
  StudyFiles f;
  const json block = test::with(test::with(test::with(calibrate_block(), "/algorithm", "subspace_dogleg"), "/jacobian",
                                           {{"differences", "central"}, {"relative_step", 1e-5}}),
                                "/stop", {{"max_iterations", 7}, {"function_tolerance", 1e-9}, {"initial_trust_region_radius", 10}});
  const OptimizeStudy s = load_optimize_study(f.write({{"optimize", test::with(block, "/rank_tol", 1e-4)}}));
  ASSERT_TRUE(s.calibrate.least_squares);
  const LeastSquaresSpec& ls = *s.calibrate.least_squares;
  EXPECT_EQ(ls.method, TrustRegion::subspace_dogleg);
  EXPECT_EQ(ls.differences, Differences::central);
  EXPECT_EQ(ls.relative_step, 1e-5);
  EXPECT_EQ(ls.max_iterations, 7);
  EXPECT_EQ(ls.function_tolerance, 1e-9);
  EXPECT_EQ(ls.initial_trust_region_radius, 10);
  EXPECT_EQ(ls.rank_tol, 1e-4);
  // An NLopt algorithm leaves the least-squares spec unset.
  EXPECT_FALSE(load_optimize_study(f.write({{"optimize", calibrate_block()}})).calibrate.least_squares);
}

TEST(OptimStudy, BadLeastSquaresBlocksNameTheirPointer) {
  const json c = test::with(calibrate_block(), "/algorithm", "levenberg_marquardt");
  expect_error(with_block(c, "/algorithm", "levenberg_marquart"), "/optimize/algorithm", "Ceres trust regions: levenberg_marquardt");
  expect_error(with_block(c, "/jacobian", {{"relative_step", 0}}), "/optimize/jacobian/relative_step", "must be > 0");
  expect_error(with_block(c, "/jacobian", {{"relative_step", 0.5}}), "/optimize/jacobian/relative_step", "at most 0.1");
  expect_error(with_block(c, "/jacobian", {{"differences", "backward"}}), "/optimize/jacobian/differences", "unknown differences 'backward'");
  expect_error(with_block(c, "/jacobian", {{"step", 1e-6}}), "/optimize/jacobian/step", "unknown key");
  expect_error(with_block(c, "/stop", {{"maxeval", 10}}), "/optimize/stop/maxeval", "is an NLopt stop");
  expect_error(with_block(c, "/stop", {{"max_iterations", 0}}), "/optimize/stop/max_iterations", "a whole number from 1");
  expect_error(with_block(c, "/stop", {{"gradient_tolerance", -1}}), "/optimize/stop/gradient_tolerance", "must not be negative");
  expect_error(with_block(c, "/restarts", 2), "/optimize/restarts", "is for the NLopt algorithms");
  expect_error(with_block(c, "/failures", {{"max_consecutive", 3}}), "/optimize/failures", "is for the NLopt algorithms");
  expect_error(with_block(c, "/rank_tol", 1), "/optimize/rank_tol", "must be in [0, 1)");
  // The model's value (the prototype's stiffness) outside the bounds, with no "start".
  expect_error(with_block(c, "/parameters/0/bounds", {10, 20}), "/optimize/parameters/0/bounds", "lies outside the bounds [10, 20]");
  expect_error(with_block(c, "/parameters/0/start", 5000), "/optimize/parameters/0/start", "within the bounds");
}

TEST(OptimStudy, BadTopLevelNamesItsPointer) {
  expect_error({{"optimize", zero_block()}, {"sweep", json::object()}}, "/sweep", "not \"sweep\"");
  expect_error({{"optimize", zero_block()}, {"set", {{"/epj/stiffnes", 1}}}}, "/set/~1epj~1stiffnes", "has no value");
  expect_error({{"optimize", zero_block()}, {"set", {{"/epj/stiffness", 1}}}}, "/optimize/param", "also fixed by \"set\"");
  expect_error({{"optimize", zero_block()}, {"output", {{"csv", "x.csv"}}}}, "/output/csv", "without a trace writes no CSV");
  const std::string unused_csv = (std::filesystem::temp_directory_path() / "jumpsim_optim_unused.csv").string();  // never written
  expect_error({{"optimize", minimize_block()}, {"output", {{"csv", unused_csv}, {"model", "m.json"}}}}, "/output/model", "only a calibrate study");
  expect_error({{"optimize", minimize_block()}, {"output", {{"csv", "/proc/no/such/dir/h.csv"}}}}, "/output/csv", "/proc/no/such/dir/h.csv");
  expect_error({{"optimize", zero_block()}, {"model", "missing.json"}}, "/model", "cannot open the model file");
}

}  // namespace
}  // namespace jumpsim::optim
