// The jumpsim executable: `jumpsim run MODEL.json [--set /pointer=VALUE]... [--json]
// [--trajectory FILE.csv]` and `jumpsim validate MODEL.json`. A user error exits 2 with exactly
// one line on stderr, "FILE: /json/pointer: what is wrong"; it never crashes. The cases rely
// only on the structure of configs/prototype.json, never on its numbers.
#include "support.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace jumpsim {
namespace {

using test::TempFile;
using test::prototype_text_with_literal;
using test::with;
using test::without;
using nlohmann::json;
using test::CliResult;
using test::prototype_document;
using test::run_cli;
using test::slurp;

constexpr int kUserError = 2;

const std::string& prototype_path() {
  static const std::string path = test::source_path("configs/prototype.json");
  return path;
}

int joint_named(const json& doc, const std::string& name) {
  for (std::size_t i = 0; i < doc.at("joints").size(); ++i)
    if (doc["joints"][i].at("name") == name) return static_cast<int>(i);
  ADD_FAILURE() << "the prototype has no joint '" << name << "'";
  return 0;
}

std::string describe(const CliResult& r) {
  return "exit " + std::to_string(r.exit_code) + ", stderr [" + r.err + "], stdout [" + r.out.substr(0, 300) + "]";
}

// Exit code 2 and exactly one line on stderr.
::testing::AssertionResult user_error(const CliResult& r) {
  if (r.exit_code != kUserError) return ::testing::AssertionFailure() << "expected exit 2: " << describe(r);
  if (r.err.empty() || r.err.back() != '\n' || r.err.find('\n') != r.err.size() - 1)
    return ::testing::AssertionFailure() << "stderr is not exactly one line: " << describe(r);
  return ::testing::AssertionSuccess();
}

// A user error reported as "FILE: POINTER: ...words..." (the root pointer prints as "/").
::testing::AssertionResult user_error(const CliResult& r, const std::string& file, const std::string& pointer,
                                      const std::string& words) {
  if (auto one = user_error(r); !one) return one;
  const std::string prefix = file + ": " + (pointer.empty() ? "/" : pointer) + ": ";
  if (r.err.rfind(prefix, 0) != 0) return ::testing::AssertionFailure() << "stderr does not start with '" << prefix << "': " << describe(r);
  if (r.err.find(words, prefix.size()) == std::string::npos)
    return ::testing::AssertionFailure() << "stderr does not say '" << words << "': " << describe(r);
  if (!r.out.empty()) return ::testing::AssertionFailure() << "a failed command printed a result: " << describe(r);
  return ::testing::AssertionSuccess();
}

json run_json(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"run", prototype_path(), "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.err.rfind("jumpsim run: ", 0), 0u) << r.err;  // the verdict, one line
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  try {
    return json::parse(r.out);  // one JSON value and nothing else
  } catch (const json::exception& e) {
    ADD_FAILURE() << "stdout is not one JSON value: " << e.what() << "\n" << r.out;
    return json::object();
  }
}

bool has_event(const json& result, const std::string& name) {
  for (const json& e : result.at("events"))
    if (e.at("name") == name) return true;
  return false;
}

// --- Models that are wrong: validate and run both say where, and exit 2. ---------------

struct BadModel {
  const char* label;
  std::function<json(const json&)> edit;
  const char* pointer;  // reported pointer
  const char* words;
};
std::ostream& operator<<(std::ostream& o, const BadModel& c) { return o << c.label; }

std::string knee_angle(const json& doc) { return "/joints/" + std::to_string(joint_named(doc, "knee")) + "/angle"; }

const BadModel kBadModels[] = {
    {"unknown_top_level_key", [](const json& d) { return with(d, "/colour", "red"); }, "/colour", "unknown key"},
    {"misspelt_epj_key", [](const json& d) { return with(d, "/epj/stiffnes", 1566); }, "/epj/stiffnes", "unknown key"},
    {"unknown_release_key", [](const json& d) { return with(d, "/epj/release/angel", 1); }, "/epj/release/angel", "unknown key"},
    {"unknown_body_key", [](const json& d) { return with(d, "/bodies/rear_frame/mas", 1); }, "/bodies/rear_frame/mas", "unknown key"},
    {"unknown_solver_key", [](const json& d) { return with(d, "/solver/rtoll", 1); }, "/solver/rtoll", "unknown key"},
    {"bad_named_point", [](const json& d) { return with(d, "/bodies/body/points/nose", {{"x", 0.1}}); }, "/bodies/body/points/nose", "expected [x, y]"},
    {"mass_is_a_string", [](const json& d) { return with(d, "/bodies/body/mass", "heavy"); }, "/bodies/body/mass", "expected a number"},
    {"enabled_is_a_string", [](const json& d) { return with(d, "/epj/enabled", "yes"); }, "/epj/enabled", "expected a boolean"},
    {"bodies_is_an_object", [](const json& d) { return with(d, "/bodies", json::object()); }, "/bodies", "expected an array"},
    {"missing_mass", [](const json& d) { return without(d, "/bodies/body/mass"); }, "/bodies/body/mass", "missing required value"},
    {"missing_stiffness", [](const json& d) { return without(d, "/epj/stiffness"); }, "/epj/stiffness", "missing required value"},
    {"missing_ground", [](const json& d) { return without(d, "/ground"); }, "/ground", "missing required value"},
    {"zero_mass", [](const json& d) { return with(d, "/bodies/femur/mass", 0); }, "/bodies/femur/mass", "must be positive"},
    {"negative_mass", [](const json& d) { return with(d, "/bodies/body/mass", -0.1); }, "/bodies/body/mass", "must be positive"},
    {"zero_inertia", [](const json& d) { return with(d, "/bodies/rear_frame/inertia", 0); }, "/bodies/rear_frame/inertia", "must be positive"},
    {"negative_stiffness", [](const json& d) { return with(d, "/epj/stiffness", -1566); }, "/epj/stiffness", "must be positive"},
    {"zero_torsion_stiffness", [](const json& d) { return with(d, "/torsion_springs/drive/stiffness", 0); }, "/torsion_springs/drive/stiffness",
     "must be positive"},
    {"no_knee_angle", [](const json& d) { return without(d, knee_angle(d)); }, "/joints", "cannot be assembled"},
    {"two_initial_contacts", [](const json& d) { return with(d, "/ground/initial_contacts", {"body.nose", "body.tail"}); }, "/joints",
     "cannot be assembled"},
    {"no_initial_contact", [](const json& d) { return with(d, "/ground/initial_contacts", json::array()); }, "/joints",
     "cannot be assembled"},
    {"unknown_parent_body", [](const json& d) { return with(d, "/joints/hip/parent", "thorax"); }, "/joints/hip/parent", "no body named 'thorax'"},
    {"unknown_foot_body", [](const json& d) { return with(d, "/ground/foot", "leg.foot"); }, "/ground/foot", "no body named 'leg'"},
    {"unknown_foot_point", [](const json& d) { return with(d, "/ground/foot", "tibia.toe"); }, "/ground/foot", "no point named 'toe'"},
    {"unknown_driver_joint", [](const json& d) { return with(d, "/couplings/six_bar/driver", "ankle"); }, "/couplings/six_bar/driver",
     "no joint named 'ankle'"},
    {"unknown_release_joint", [](const json& d) { return with(d, "/epj/release/joint", "ankle"); }, "/epj/release/joint",
     "no joint named 'ankle'"},
};

class BadModelCli : public ::testing::TestWithParam<BadModel> {};

TEST_P(BadModelCli, ValidateNamesFilePointerAndReason) {
  const BadModel& c = GetParam();
  const TempFile f(c.edit(prototype_document()).dump(2));
  EXPECT_TRUE(user_error(run_cli({"validate", f.path}), f.path, c.pointer, c.words));
}

TEST_P(BadModelCli, RunNamesFilePointerAndReason) {
  const BadModel& c = GetParam();
  const TempFile f(c.edit(prototype_document()).dump(2));
  EXPECT_TRUE(user_error(run_cli({"run", f.path, "--json"}), f.path, c.pointer, c.words));
}

INSTANTIATE_TEST_SUITE_P(Cli, BadModelCli, ::testing::ValuesIn(kBadModels),
                         [](const ::testing::TestParamInfo<BadModel>& i) { return std::string(i.param.label); });

TEST(Cli, OverflowingLiteralInTheFile) {
  const TempFile f(prototype_text_with_literal("/epj/stiffness", "1e999"));
  EXPECT_TRUE(user_error(run_cli({"validate", f.path}), f.path, "/epj/stiffness", "must be finite"));
  EXPECT_TRUE(user_error(run_cli({"run", f.path}), f.path, "/epj/stiffness", "must be finite"));
  const TempFile g(prototype_text_with_literal("/bodies/1/com/0", "-1e999"));
  // Named, as the model's other messages name its elements.
  EXPECT_TRUE(user_error(run_cli({"validate", g.path}), g.path, "/bodies/rear_frame/com/0", "must be finite"));
}

TEST(Cli, NanLiteralInTheFile) {
  const TempFile f(prototype_text_with_literal("/bodies/0/inertia", "NaN"));
  EXPECT_TRUE(user_error(run_cli({"validate", f.path}), f.path, "/bodies/0/inertia", "invalid JSON"));
}

TEST(Cli, SyntaxError) {
  const TempFile f(R"({ "gravity": 9.81, "bodies": [ )");
  EXPECT_TRUE(user_error(run_cli({"validate", f.path}), f.path, "/bodies/0", "invalid JSON"));
}

TEST(Cli, MissingFile) {
  const std::string path = "/nonexistent/jumpsim/model.json";
  EXPECT_TRUE(user_error(run_cli({"validate", path}), path, "", "cannot open file"));
  EXPECT_TRUE(user_error(run_cli({"run", path, "--json"}), path, "", "cannot open file"));
}

TEST(Cli, DirectoryInsteadOfAFile) {
  const std::string dir = test::source_path("configs");
  EXPECT_TRUE(user_error(run_cli({"validate", dir}), dir, "", "cannot read file"));
}

// --- --set. -----------------------------------------------------------------------------

TEST(Cli, SetOverflowingNumber) {
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/stiffness=1e999"}), prototype_path(), "/epj/stiffness",
                         "must be finite"));
  EXPECT_TRUE(user_error(run_cli({"validate", prototype_path(), "--set", "/bodies/0/mass=-1e999"}), prototype_path(),
                         "/bodies/0/mass", "must be finite"));
}

TEST(Cli, SetPointerThatDoesNotExist) {
  for (const std::string pointer : {"/epj/stiffnes", "/bodies/99/mass", "/bodies/-/mass", "/epj/stiffness/x"})
    EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", pointer + "=1"}), prototype_path(), pointer, "no such value"))
        << pointer;
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/~2=1"}), prototype_path(), "/~2", "not a valid JSON pointer"));
}

TEST(Cli, SetWithoutEquals) {
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/stiffness"}), prototype_path(), "",
                         "--set expects /json/pointer=VALUE"));
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "epj/stiffness=1566"}), prototype_path(), "",
                         "--set expects /json/pointer=VALUE"));
}

TEST(Cli, SetValueThatIsNotJson) {
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/stiffness=stiff"}), prototype_path(), "/epj/stiffness",
                         "not JSON"));
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/stiffness="}), prototype_path(), "/epj/stiffness", "not JSON"));
}

TEST(Cli, SetValueWithALineBreakStillGivesOneLine) {
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/stiffness=1\n2"}), prototype_path(), "/epj/stiffness",
                         "not JSON"));
}

TEST(Cli, SetValueIsValidatedLikeTheFile) {
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/stiffness=0"}), prototype_path(), "/epj/stiffness",
                         "must be positive"));
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/bodies/0/mass=\"1\""}), prototype_path(), "/bodies/body/mass",
                         "expected a number"));
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/epj/enabled=1"}), prototype_path(), "/epj/enabled",
                         "expected a boolean"));
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--set", "/joints/0/parent=\"thorax\""}), prototype_path(),
                         "/joints/hip/parent", "no body named 'thorax'"));
}

// --- Command line. ----------------------------------------------------------------------

TEST(Cli, BadCommandLineExits2WithOneLine) {
  const std::vector<std::vector<std::string>> bad{
      {},                                              // no subcommand
      {"fly", prototype_path()},                       // unknown subcommand
      {"run"},                                         // no model
      {"run", prototype_path(), "--bogus"},            // unknown flag
      {"run", prototype_path(), "--trajectory"},       // flag without its value
      {"run", prototype_path(), "--set"},              // flag without its value
      {"run", prototype_path(), prototype_path()},     // two models
      {"validate", prototype_path(), "--json"},        // run's flag on validate
  };
  for (const auto& args : bad) {
    const CliResult r = run_cli(args);
    std::string line;
    for (const auto& a : args) line += a + " ";
    EXPECT_TRUE(user_error(r)) << line;
    EXPECT_EQ(r.out, "") << line;
  }
}

TEST(Cli, TrajectoryFileThatCannotBeWritten) {
  const std::string path = "/nonexistent/jumpsim/trajectory.csv";
  // Its folder is not created (nothing is made outside what the user named), and the reason is given.
  EXPECT_TRUE(user_error(run_cli({"run", prototype_path(), "--trajectory", path}), path, "", "cannot open for writing: No such file or directory"));
  EXPECT_FALSE(std::filesystem::exists("/nonexistent/jumpsim"));
}

// --- Models that are right. -------------------------------------------------------------

TEST(Cli, ValidatePrototype) {
  const CliResult r = run_cli({"validate", prototype_path()});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("ok"), std::string::npos) << r.out;
}

TEST(Cli, RunPrintsASummary) {
  const CliResult r = run_cli({"run", prototype_path()});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out.rfind("status: ", 0), 0u) << r.out;
  // In the JSON's units: metres and radians.
  EXPECT_NE(r.out.find("  jump_height               "), std::string::npos) << r.out;
  const std::string height = r.out.substr(r.out.find("  jump_height"), r.out.find('\n', r.out.find("  jump_height")) - r.out.find("  jump_height"));
  EXPECT_EQ(height.substr(height.size() - 2), " m") << height;
  EXPECT_NE(r.out.find("  epj_end                   relocked\n"), std::string::npos) << r.out;
}

// run ends with its answer on stderr: whether the robot flips, from the JSON's landing pitch.
TEST(Cli, RunEndsWithItsVerdict) {
  for (const double k : {1000.0, 3000.0}) {
    const CliResult r = run_cli({"run", prototype_path(), "--json", "--set", "/epj/stiffness=" + json(k).dump()});
    ASSERT_EQ(r.exit_code, 0) << describe(r);
    const json j = json::parse(r.out);
    const double pitch = j.at("landing_pitch");
    ASSERT_EQ(j.at("no_flip"), std::abs(pitch) < M_PI / 2);
    char expected[96];
    if (j.at("no_flip").get<bool>())
      std::snprintf(expected, sizeof expected, "jumpsim run: lands upright, pitch %.0f deg; ", pitch * 180 / M_PI);
    else
      std::snprintf(expected, sizeof expected, "jumpsim run: flips %s, %.1f turns; ", pitch < 0 ? "forward" : "backward", std::abs(pitch) / (2 * M_PI));
    EXPECT_EQ(r.err.rfind(expected, 0), 0u) << r.err << " vs " << expected;
  }
}

// --- See what runs: --write-model, validate of a study, the assembly hint. -------------------

TEST(Cli, WriteModelRoundTrips) {
  const test::TempDir dir;
  const std::vector<std::string> sets{"--set", "/epj/stiffness=2222.5", "--set", "/bodies/0/mass=0.13"};
  std::vector<std::string> args{"run", prototype_path(), "--json", "--write-model", dir.file("m.json")};
  args.insert(args.end(), sets.begin(), sets.end());
  const CliResult with_sets = run_cli(args);
  ASSERT_EQ(with_sets.exit_code, 0) << describe(with_sets);
  const json written = json::parse(slurp(dir.file("m.json")));
  EXPECT_EQ(written["epj"]["stiffness"], 2222.5);
  EXPECT_EQ(written["bodies"][0]["mass"], 0.13);
  const CliResult again = run_cli({"run", dir.file("m.json"), "--json"});
  ASSERT_EQ(again.exit_code, 0) << describe(again);
  EXPECT_EQ(again.out, with_sets.out);  // the same bytes
  EXPECT_EQ(again.err, with_sets.err);
  // validate writes the same model.
  std::vector<std::string> vargs{"validate", prototype_path(), "--write-model", dir.file("v.json")};
  vargs.insert(vargs.end(), sets.begin(), sets.end());
  ASSERT_EQ(run_cli(vargs).exit_code, 0);
  EXPECT_EQ(slurp(dir.file("v.json")), slurp(dir.file("m.json")));
  // Never over an input.
  const CliResult over = run_cli({"run", prototype_path(), "--write-model", prototype_path()});
  EXPECT_EQ(over.exit_code, kUserError) << describe(over);
}

TEST(Cli, ValidateAcceptsASweepStudy) {
  const test::TempDir dir;
  const json study = {{"model", prototype_path()},
                      {"set", {{"/epj/enabled", true}}},
                      {"sweep",
                       {{"mode", "grid"},
                        {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"linspace", {500, 3000, 6}}},
                                              {{"name", "m"}, {"param", "/bodies/body/mass"}, {"values", {0.12, 0.1, 0.14}}}})},
                        {"outputs", {"omega_final"}}}},
                      {"output", {{"csv", dir.file("s.csv")}}}};
  const CliResult r = run_cli({"validate", dir.write("s.json", study.dump()), "--write-model", dir.file("model.json")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("ok (sweep study, grid, 18 points;"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("k 500 .. 3000, m 0.1 .. 0.14"), std::string::npos) << r.out;
  EXPECT_EQ(json::parse(slurp(dir.file("model.json")))["epj"]["enabled"], true);
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));  // nothing ran
}

TEST(Cli, ValidateOfAStudyNamesTheAxisValueThatDoesNotLoad) {
  const test::TempDir dir;
  const json study = {{"model", prototype_path()},
                      {"sweep",
                       {{"mode", "grid"},
                        {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"values", {1500, 2000}}},
                                              {{"name", "m"}, {"param", "/bodies/body/mass"}, {"values", {0.12, -0.1}}}})},
                        {"outputs", {"omega_final"}}}},
                      {"output", {{"csv", dir.file("s.csv")}}}};
  const std::string path = dir.write("s.json", study.dump());
  const CliResult r = run_cli({"validate", path});
  EXPECT_TRUE(user_error(r, path, "/sweep/axes/1", "at m = -0.1: ")) << describe(r);
  EXPECT_NE(r.err.find("must be positive, got -0.1 (caused by axis 'm' = -0.1)"), std::string::npos) << r.err;
}

TEST(Cli, ValidateOfAStudyTakesNoSet) {
  const CliResult r = run_cli({"validate", test::source_path("configs/sweep_stiffness.json"), "--set", "/epj/stiffness=1"});
  EXPECT_TRUE(user_error(r)) << describe(r);
  EXPECT_NE(r.err.find("a study sets its model's values in \"set\""), std::string::npos) << r.err;
  const CliResult z = run_cli({"validate", test::source_path("configs/zero_stiffness.json"), "--set", "/epj/stiffness=1"});
  EXPECT_TRUE(user_error(z)) << describe(z);
}

TEST(Cli, ValidateAcceptsAnOptimizeStudy) {
  const CliResult r = run_cli({"validate", test::source_path("configs/zero_stiffness.json")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("ok (optimisation study, zero_crossing, 55 scan points)"), std::string::npos) << r.out;
}

// validate loads the model with each optimisation parameter at each of its bounds, as a sweep's
// axes at their extremes, and notes each bound the model refuses (the parameter's pointer in the
// study and the value) without failing: the optimiser takes such a point as a failed one.
TEST(Cli, ValidateOfAnOptimizeStudyNotesEveryParameterBoundTheModelRefuses) {
  const test::TempDir dir;
  const json zero = {{"model", prototype_path()},
                     {"optimize", {{"mode", "zero_crossing"}, {"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {-100, 3000}},
                                   {"output", "omega_final"}, {"scan", 5}}}};
  const std::string zero_path = dir.write("zero.json", zero.dump());
  const CliResult z = run_cli({"validate", zero_path});
  EXPECT_EQ(z.exit_code, 0) << describe(z);
  EXPECT_NE(z.err.find("jumpsim validate: note: " + zero_path + ": /optimize/bounds: at k = -100: "), std::string::npos) << describe(z);
  EXPECT_EQ(z.err.find("k = 3000"), std::string::npos) << describe(z);
  const json calibrate = {{"model", prototype_path()},
                          {"optimize", {{"mode", "calibrate"}, {"algorithm", "levenberg_marquardt"},
                                        {"parameters", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 3000}}},
                                                                    {{"name", "m"}, {"param", "/bodies/body/mass"}, {"bounds", {-0.1, 0.2}}}})},
                                        {"targets", json::array({{{"output", "omega_final"}, {"value", 0}}})}}},
                          {"output", {{"csv", dir.file("h.csv")}, {"model", dir.file("fit.json")}}}};
  const std::string calibrate_path = dir.write("calibrate.json", calibrate.dump());
  const CliResult c = run_cli({"validate", calibrate_path});
  EXPECT_EQ(c.exit_code, 0) << describe(c);
  EXPECT_NE(c.err.find("/optimize/parameters/1/bounds: at m = -0.1: "), std::string::npos) << describe(c);
  EXPECT_EQ(c.err.find("/optimize/parameters/0/"), std::string::npos) << describe(c);
  json fine = calibrate;
  fine["optimize"]["parameters"][1]["bounds"] = {0.1, 0.2};
  const CliResult ok = run_cli({"validate", dir.write("fine.json", fine.dump())});
  EXPECT_EQ(ok.exit_code, 0) << describe(ok);
  EXPECT_EQ(ok.err.find("note:"), std::string::npos) << describe(ok);
}

// The issue's tibia 0.9 mm shorter: the --set puts the body's tail under the ground. The message
// names the --set and the crouch angle that fixes it, with a value that assembles.
TEST(Cli, AnAssemblyFailureNamesTheSetAndTheAngleThatFixesIt) {
  const std::string set = "/bodies/3/points/foot=[0.027,0]";
  const CliResult r = run_cli({"validate", prototype_path(), "--set", set});
  EXPECT_TRUE(user_error(r, prototype_path(), "/bodies/body/outline", "below the ground (caused by --set " + set + ")")) << describe(r);
  const std::string marker = "; /joints/knee/angle = ";  // by name
  const auto at = r.err.find(marker);
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::string value = r.err.substr(at + marker.size(), r.err.find(' ', at + marker.size()) - at - marker.size());
  const CliResult fixed = run_cli({"validate", prototype_path(), "--set", set, "--set", "/joints/knee/angle=" + value});
  EXPECT_EQ(fixed.exit_code, 0) << describe(fixed);
}

// --- Dry runs: the study as it will run, nothing simulated, nothing written. -----------------

TEST(Cli, SweepDryRunSimulatesNothing) {
  const test::TempDir dir;
  const json study = {{"model", prototype_path()},
                      {"sweep",
                       {{"mode", "grid"},
                        {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"linspace", {500, 3000, 11}}},
                                              {{"name", "epj"}, {"param", "/epj/enabled"}, {"values", {true, false}}}})},
                        {"outputs", {"omega_final"}}}},
                      {"output", {{"csv", dir.file("s.csv")}}}};
  const CliResult r = run_cli({"sweep", dir.write("s.json", study.dump()), "--dry-run"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("points"), 22);
  ASSERT_EQ(j.at("first_points").size(), 5u);
  EXPECT_EQ(j["first_points"][0], json({{"index", 0}, {"k", 500.0}, {"epj", true}}));
  EXPECT_EQ(j["first_points"][1], json({{"index", 1}, {"k", 500.0}, {"epj", false}}));
  EXPECT_EQ(j.at("study").at("axes").size(), 2u);
  EXPECT_NE(r.err.find("nothing simulated"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.csv.json")));
}

TEST(Cli, OptimizeDryRunSimulatesNothing) {
  const test::TempDir dir;
  const json study = {{"model", prototype_path()},
                      {"optimize", {{"mode", "zero_crossing"}, {"param", "/epj/stiffness"}, {"bounds", {1000, 2000}}, {"output", "omega_final"}, {"scan", 11}}}};
  const CliResult r = run_cli({"optimize", dir.write("z.json", study.dump()), "--dry-run"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("scan_points"), 11);
  EXPECT_EQ(j.at("first_points")[1], json({{"stiffness", 1100.0}}));
  EXPECT_FALSE(j.contains("simulations"));
  EXPECT_EQ(r.err, "jumpsim optimize: dry run: 11 scan points; nothing simulated, no file written\n");
}

TEST(Cli, RunJsonPrintsOneResultObject) {
  const json doc = prototype_document();
  const json r = run_json();
  ASSERT_TRUE(r.is_object()) << r.dump();
  ASSERT_TRUE(r.contains("status") && r["status"].is_string()) << r.dump();
  EXPECT_TRUE(std::set<std::string>({"ok", "no_takeoff", "slip", "timeout", "solver_failure"}).count(r["status"]))
      << r["status"];
  ASSERT_TRUE(r.contains("message") && r["message"].is_string());
  for (const char* key : {"omega_final", "omega_takeoff_body", "omega_takeoff_leg", "jump_height", "apex_height", "jump_distance",
                          "landing_pitch", "t_release", "t_takeoff", "t_relock", "t_apex", "t_land", "angular_momentum_takeoff",
                          "energy_stored", "energy_kinetic_takeoff", "energy_dissipated"}) {
    ASSERT_TRUE(r.contains(key)) << "no " << key << " in " << r.dump();
    EXPECT_TRUE(r[key].is_number() || r[key].is_null()) << key << " = " << r[key];
    if (r[key].is_number()) {
      EXPECT_TRUE(std::isfinite(r[key].get<double>())) << key;
    }
  }
  // What is known before anything moves is always there.
  EXPECT_TRUE(r["energy_stored"].is_number());
  EXPECT_TRUE(r["energy_dissipated"].is_number());

  ASSERT_TRUE(r.contains("omega_takeoff_bodies") && r["omega_takeoff_bodies"].is_object()) << r.dump();
  std::set<std::string> names, keys;
  for (const json& b : doc["bodies"]) names.insert(b["name"].get<std::string>());
  for (const auto& [name, value] : r["omega_takeoff_bodies"].items()) {
    keys.insert(name);
    EXPECT_TRUE(value.is_number() || value.is_null()) << name;
  }
  EXPECT_EQ(keys, names);
  // Take-off rates are all there or all missing, like t_takeoff.
  for (const auto& [name, value] : r["omega_takeoff_bodies"].items()) EXPECT_EQ(value.is_null(), r["t_takeoff"].is_null()) << name;

  ASSERT_TRUE(r.contains("events") && r["events"].is_array() && !r["events"].empty()) << r.dump();
  double last = 0;
  for (const json& e : r["events"]) {
    ASSERT_TRUE(e.is_object() && e.contains("name") && e.contains("t")) << e;
    EXPECT_TRUE(e["name"].is_string() && !e["name"].get<std::string>().empty()) << e;
    ASSERT_TRUE(e["t"].is_number()) << e;
    EXPECT_GE(e["t"].get<double>(), last) << "events out of order at " << e;
    last = e["t"].get<double>();
  }
  EXPECT_EQ(r["events"][0]["t"], json(0.0));
  // Each event time in the record is the time of its event, or null without the event.
  for (const auto& [key, event] : std::vector<std::pair<std::string, std::string>>{
           {"t_release", "epj_release"}, {"t_takeoff", "takeoff"}, {"t_relock", "epj_relock"}, {"t_land", "land:"}}) {
    json t = nullptr;
    for (const json& e : r["events"]) {
      const std::string name = e["name"];
      if (t.is_null() && (event.back() == ':' ? name.rfind(event, 0) == 0 : name == event)) t = e["t"];
    }
    EXPECT_EQ(r[key], t) << key << " vs the first '" << event << "' event";
  }
  // What needs a landing is there exactly when the robot landed.
  EXPECT_EQ(r["jump_distance"].is_null(), r["t_land"].is_null());
  EXPECT_EQ(r["landing_pitch"].is_null(), r["t_land"].is_null());
}

TEST(Cli, EpjDisabledChangesTheResult) {
  const json enabled = run_json();
  const json disabled = run_json({"--set", "/epj/enabled=false"});
  EXPECT_TRUE(has_event(enabled, "epj_release")) << enabled["events"];
  EXPECT_FALSE(has_event(disabled, "epj_release")) << disabled["events"];
  EXPECT_TRUE(disabled["t_release"].is_null());
  EXPECT_NE(enabled, disabled);
}

TEST(Cli, SetStiffnessIsAccepted) {
  const json r = run_json({"--set", "/epj/stiffness=1566"});
  EXPECT_TRUE(r.contains("status") && r.contains("events")) << r.dump();
  const CliResult v = run_cli({"validate", prototype_path(), "--set", "/epj/stiffness=1566"});
  EXPECT_EQ(v.exit_code, 0) << describe(v);
}

TEST(Cli, SetChangesTheRun) {  // the override reaches the simulation
  EXPECT_NE(run_json({"--set", "/epj/stiffness=1000"})["energy_stored"], run_json({"--set", "/epj/stiffness=2000"})["energy_stored"]);
}

// --- --trajectory. ----------------------------------------------------------------------

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

struct Trajectory {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<double> times;
  json result;  // --json of the same run
};

Trajectory run_with_trajectory() {
  const TempFile csv("", ".csv");
  Trajectory tr;
  tr.result = run_json({"--trajectory", csv.path});
  std::istringstream in(slurp(csv.path));
  std::string line;
  if (!std::getline(in, line)) return tr;
  tr.header = split(line);
  while (std::getline(in, line)) {
    tr.rows.push_back(split(line));
    tr.times.push_back(std::stod(tr.rows.back().at(0)));
  }
  return tr;
}

TEST(Cli, TrajectoryCsv) {
  const json doc = prototype_document();
  const Trajectory tr = run_with_trajectory();
  ASSERT_GE(tr.header.size(), 2u) << "no header";
  const std::set<std::string> columns(tr.header.begin(), tr.header.end());
  EXPECT_EQ(columns.size(), tr.header.size()) << "duplicate columns";
  EXPECT_EQ(tr.header[0], "t");
  EXPECT_EQ(tr.header[1], "phase");
  std::vector<std::string> expected{"phi", "ground_fx", "ground_fy", "spring_force", "spring_length", "energy", "angular_momentum"};
  for (const json& b : doc["bodies"]) {
    const std::string name = b["name"];
    for (const char* c : {".x", ".y", ".theta"}) expected.push_back(name + c);
    for (const auto& [point, xy] : b["points"].items()) {
      expected.push_back(name + "." + point + ".x");
      expected.push_back(name + "." + point + ".y");
    }
  }
  for (const auto& c : expected) EXPECT_TRUE(columns.count(c)) << "no column " << c;

  ASSERT_GE(tr.rows.size(), 2u);
  for (std::size_t i = 0; i < tr.rows.size(); ++i) {
    ASSERT_EQ(tr.rows[i].size(), tr.header.size()) << "row " << i + 1 << " has the wrong number of fields";
    EXPECT_FALSE(tr.rows[i][1].empty()) << "row " << i + 1 << " has no phase";
    if (i > 0) {
      EXPECT_GE(tr.times[i], tr.times[i - 1]) << "row " << i + 1 << " goes back in time";
    }
  }
  EXPECT_EQ(tr.times.front(), 0.0);
}

// The spring's length CD follows from phi, the angle between OD and OC (law of cosines), in
// every row: spring_length is the EPJ spring's own, not another length. The length is taken from
// the points' positions and phi from the joint's angle, which agree to the closures' drift
// (the integrated flight of an open EPJ keeps them to ~1e-11 m).
TEST(Cli, TrajectorySpringLengthFollowsPhi) {
  const json epj = prototype_document().at("epj");
  const double oc = epj.at("l_oc"), od = epj.at("l_od");
  const Trajectory tr = run_with_trajectory();
  const auto column = [&](const std::string& name) {
    const auto it = std::find(tr.header.begin(), tr.header.end(), name);
    EXPECT_NE(it, tr.header.end()) << name;
    return static_cast<std::size_t>(it - tr.header.begin());
  };
  const std::size_t phi = column("phi"), length = column("spring_length");
  ASSERT_GE(tr.rows.size(), 10u);
  for (const auto& row : tr.rows) {
    const double p = std::stod(row.at(phi));
    EXPECT_NEAR(std::stod(row.at(length)), std::sqrt(oc * oc + od * od - 2 * oc * od * std::cos(p)), 1e-10) << "t = " << row[0];
  }
}

// Every event has a row at its exact time (numbers print round-trip in both outputs).
TEST(Cli, TrajectoryHasARowAtEveryEvent) {
  const Trajectory tr = run_with_trajectory();
  ASSERT_FALSE(tr.times.empty());
  ASSERT_TRUE(tr.result.contains("events"));
  for (const json& e : tr.result["events"]) {
    const double t = e["t"];
    EXPECT_TRUE(std::find(tr.times.begin(), tr.times.end(), t) != tr.times.end())
        << "no trajectory row at event " << e << " (last row at t = " << tr.times.back() << ")";
  }
}

// --- Never a crash. ---------------------------------------------------------------------

TEST(Cli, NoInputEndsInACrashOrAnInternalError) {
  const TempFile garbage("\x01\x02{{{");
  const TempFile not_object("42");
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"validate", garbage.path},
           {"validate", not_object.path},
           {"run", prototype_path(), "--set", "/bodies=[]"},
           {"run", prototype_path(), "--set", "/bodies/0={}"},
           {"run", prototype_path(), "--set", "/epj=null"},
           {"run", prototype_path(), "--set", "/ground/initial_contacts=[\"body.nose\",\"body.nose\"]"},
           {"run", prototype_path(), "--set", "/solver={\"max_steps\": 1e300}"},  // would overflow a long
           {"run", prototype_path(), "--set", "/joints/0/child=\"body\""},
       }) {
    const CliResult r = run_cli(args);
    EXPECT_TRUE(user_error(r)) << args.back();
  }
}

}  // namespace
}  // namespace jumpsim
