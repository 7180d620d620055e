// Study files (sweep/study): every mistake is found before anything is simulated and
// reported by `jumpsim sweep` as exactly one line "FILE: /json/pointer: what", exit 2, with
// no CSV written. Plus what a valid study resolves to: paths, defaults, the hash.
#include "support.hpp"
#include "sweep/study.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

namespace jumpsim::sweep {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::TempFile;
using test::prototype_text_with_literal;
using test::with;
using test::without;
using nlohmann::json;
using test::CliResult;
using test::run_cli;

const std::string& prototype_path() {
  static const std::string p = test::source_path("configs/prototype.json");
  return p;
}

json grid_study(const TempDir& dir) {
  return {{"model", prototype_path()},
          {"sweep",
           {{"mode", "grid"},
            {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"values", {1000, 2000}}},
                                  {{"name", "epj"}, {"param", "/epj/enabled"}, {"values", {true, false}}}})},
            {"outputs", {"omega_final"}}}},
          {"output", {{"csv", dir.file("out.csv")}}}};
}

json random_study(const TempDir& dir) {
  json s = grid_study(dir);
  s["sweep"] = {{"mode", "random"},
                {"samples", 3},
                {"seed", 1},
                {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"uniform", {1000, 2000}}}})},
                {"outputs", {"omega_final"}}};
  return s;
}

std::string describe(const CliResult& r) { return "exit " + std::to_string(r.exit_code) + ", stderr [" + r.err + "]"; }

::testing::AssertionResult user_error(const CliResult& r, const std::string& file, const std::string& pointer, const std::string& words) {
  if (r.exit_code != 2) return ::testing::AssertionFailure() << "expected exit 2: " << describe(r);
  if (r.err.empty() || r.err.back() != '\n' || r.err.find('\n') != r.err.size() - 1)
    return ::testing::AssertionFailure() << "stderr is not exactly one line: " << describe(r);
  const std::string prefix = file + ": " + (pointer.empty() ? "/" : pointer) + ": ";
  if (r.err.rfind(prefix, 0) != 0) return ::testing::AssertionFailure() << "stderr does not start with '" << prefix << "': " << describe(r);
  if (r.err.find(words, prefix.size()) == std::string::npos)
    return ::testing::AssertionFailure() << "stderr does not say '" << words << "': " << describe(r);
  return ::testing::AssertionSuccess();
}

struct BadStudy {
  const char* label;
  std::function<json(const TempDir&)> study;
  const char* pointer;
  const char* words;
};
std::ostream& operator<<(std::ostream& o, const BadStudy& c) { return o << c.label; }

json axis0(const TempDir& d, const char* key, const json& value) {
  json s = grid_study(d);
  s["sweep"]["axes"][0].erase("values");
  s["sweep"]["axes"][0][key] = value;
  return s;
}

const BadStudy kBadStudies[] = {
    {"unknown_key", [](const TempDir& d) { return with(grid_study(d), "/colour", "red"); }, "/colour", "unknown key"},
    {"no_model", [](const TempDir& d) { return without(grid_study(d), "/model"); }, "/model", "missing required value"},
    {"model_not_a_string", [](const TempDir& d) { return with(grid_study(d), "/model", 3); }, "/model", "expected a string"},
    {"model_missing", [](const TempDir& d) { return with(grid_study(d), "/model", "nope.json"); }, "/model", "cannot open the model file"},
    {"set_not_an_object", [](const TempDir& d) { return with(grid_study(d), "/set", json::array()); }, "/set", "expected an object"},
    {"set_unknown_value", [](const TempDir& d) { return with(grid_study(d), "/set", {{"/epj/stiffnes", 1}}); }, "/set/~1epj~1stiffnes",
     "has no value at /epj/stiffnes"},
    {"set_not_a_pointer", [](const TempDir& d) { return with(grid_study(d), "/set", {{"epj/stiffness", 1}}); }, "/set/epj~1stiffness",
     "not a JSON pointer"},
    {"set_wrong_type", [](const TempDir& d) { return with(grid_study(d), "/set", {{"/epj/damping", "none"}}); }, "/set/~1epj~1damping",
     "expected a number"},
    {"set_boolean_as_number", [](const TempDir& d) { return with(grid_study(d), "/set", {{"/epj/enabled", 1}}); }, "/set/~1epj~1enabled",
     "expected a boolean"},
    {"set_value_the_model_refuses", [](const TempDir& d) { return with(grid_study(d), "/set", {{"/epj/damping", -1}}); },
     "/set/~1epj~1damping", "must not be negative"},
    {"no_sweep", [](const TempDir& d) { return without(grid_study(d), "/sweep"); }, "/sweep", "missing required value"},
    {"unknown_mode", [](const TempDir& d) { return with(grid_study(d), "/sweep/mode", "spiral"); }, "/sweep/mode", "unknown mode"},
    {"unknown_sweep_key", [](const TempDir& d) { return with(grid_study(d), "/sweep/order", 1); }, "/sweep/order", "unknown key"},
    {"no_axes", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes", json::array()); }, "/sweep/axes", "must not be empty"},
    {"axes_not_an_array", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes", json::object()); }, "/sweep/axes",
     "expected an array"},
    {"axis_not_an_object", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0", 5); }, "/sweep/axes/0", "expected an object"},
    {"unknown_axis_key", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/unit", "N/m"); }, "/sweep/axes/0/unit",
     "unknown key"},
    {"axis_without_name", [](const TempDir& d) { return without(grid_study(d), "/sweep/axes/0/name"); }, "/sweep/axes/0/name",
     "missing required value"},
    {"axis_name_with_comma", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/name", "k,1"); }, "/sweep/axes/0/name",
     "CSV column"},
    {"axis_names_twice", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/1/name", "k"); }, "/sweep/axes/1/name", "two axes"},
    {"axis_named_status", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/name", "status"); }, "/sweep/axes/0/name",
     "reserved"},
    {"axis_named_like_an_output", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/name", "jump_height"); },
     "/sweep/axes/0/name", "reserved"},
    {"param_not_in_model", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/param", "/epj/stiffnes"); },
     "/sweep/axes/0/param", "has no value at /epj/stiffnes"},
    {"param_past_an_array", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/param", "/bodies/9/mass"); },
     "/sweep/axes/0/param", "has no value"},
    {"param_not_a_pointer", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/param", "epj/stiffness"); },
     "/sweep/axes/0/param", "not a JSON pointer"},
    {"param_is_a_string", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/param", "/epj/body"); }, "/sweep/axes/0/param",
     "only numbers and booleans"},
    {"param_is_an_object", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/param", "/epj"); }, "/sweep/axes/0/param",
     "only numbers and booleans"},
    {"param_swept_twice", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/1/param", "/epj/stiffness"); },
     "/sweep/axes/1/param", "already swept"},
    {"param_also_set", [](const TempDir& d) { return with(grid_study(d), "/set", {{"/epj/stiffness", 1500}}); }, "/sweep/axes/0/param",
     "also fixed"},
    {"empty_values", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/values", json::array()); }, "/sweep/axes/0/values",
     "non-empty"},
    {"values_not_an_array", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/values", 1000); }, "/sweep/axes/0/values",
     "non-empty array"},
    {"number_axis_with_a_boolean", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/values/1", true); },
     "/sweep/axes/0/values/1", "expected a number"},
    {"boolean_axis_with_a_number", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/1/values/0", 1); },
     "/sweep/axes/1/values/0", "expected a boolean"},
    {"boolean_axis_with_linspace",
     [](const TempDir& d) {
       json s = grid_study(d);
       s["sweep"]["axes"][1].erase("values");
       s["sweep"]["axes"][1]["linspace"] = {0, 1, 2};
       return s;
     },
     "/sweep/axes/1/linspace", "is a boolean"},
    {"linspace_shape", [](const TempDir& d) { return axis0(d, "linspace", {1, 2}); }, "/sweep/axes/0/linspace", "[first, last, n]"},
    {"linspace_no_points", [](const TempDir& d) { return axis0(d, "linspace", {1, 2, 0}); }, "/sweep/axes/0/linspace/2", "whole number"},
    {"linspace_fractional_count", [](const TempDir& d) { return axis0(d, "linspace", {1, 2, 2.5}); }, "/sweep/axes/0/linspace/2",
     "whole number"},
    {"linspace_not_numbers", [](const TempDir& d) { return axis0(d, "linspace", {"a", 2, 3}); }, "/sweep/axes/0/linspace/0",
     "expected a number"},
    {"logspace_through_zero", [](const TempDir& d) { return axis0(d, "logspace", {0, 100, 3}); }, "/sweep/axes/0/logspace", "> 0"},
    {"range_zero_step", [](const TempDir& d) { return axis0(d, "range", {1, 2, 0}); }, "/sweep/axes/0/range/2", "must not be zero"},
    {"range_wrong_way", [](const TempDir& d) { return axis0(d, "range", {1, 2, -1}); }, "/sweep/axes/0/range/2", "goes away"},
    {"two_generators", [](const TempDir& d) { return with(grid_study(d), "/sweep/axes/0/linspace", {1, 2, 3}); }, "/sweep/axes/0/linspace",
     "one of"},
    {"no_generator", [](const TempDir& d) { return without(grid_study(d), "/sweep/axes/0/values"); }, "/sweep/axes/0", "give the axis"},
    {"distribution_in_grid", [](const TempDir& d) { return axis0(d, "uniform", {1, 2}); }, "/sweep/axes/0/uniform",
     "random and lhs modes"},
    {"values_in_random",
     [](const TempDir& d) {
       json s = random_study(d);
       s["sweep"]["axes"][0].erase("uniform");
       s["sweep"]["axes"][0]["values"] = {1, 2};
       return s;
     },
     "/sweep/axes/0/values", "from a distribution"},
    {"random_without_samples", [](const TempDir& d) { return without(random_study(d), "/sweep/samples"); }, "/sweep/samples",
     "missing required value"},
    {"random_zero_samples", [](const TempDir& d) { return with(random_study(d), "/sweep/samples", 0); }, "/sweep/samples", "whole number"},
    {"negative_seed", [](const TempDir& d) { return with(random_study(d), "/sweep/seed", -1); }, "/sweep/seed", "whole number"},
    {"samples_in_grid", [](const TempDir& d) { return with(grid_study(d), "/sweep/samples", 10); }, "/sweep/samples",
     "only the random and lhs"},
    {"seed_in_grid", [](const TempDir& d) { return with(grid_study(d), "/sweep/seed", 10); }, "/sweep/seed", "only the random and lhs"},
    {"uniform_upside_down", [](const TempDir& d) { return with(random_study(d), "/sweep/axes/0/uniform", {2, 1}); },
     "/sweep/axes/0/uniform", "lo <= hi"},
    {"normal_negative_sd",
     [](const TempDir& d) {
       json s = random_study(d);
       s["sweep"]["axes"][0].erase("uniform");
       s["sweep"]["axes"][0]["normal"] = {{"mean", 1500}, {"sd", -1}};
       return s;
     },
     "/sweep/axes/0/normal/sd", "must not be negative"},
    {"normal_unknown_key",
     [](const TempDir& d) {
       json s = random_study(d);
       s["sweep"]["axes"][0].erase("uniform");
       s["sweep"]["axes"][0]["normal"] = {{"mean", 1500}, {"sd", 1}, {"mu", 1}};
       return s;
     },
     "/sweep/axes/0/normal/mu", "unknown key"},
    {"zip_of_unequal_axes",
     [](const TempDir& d) { return with(with(grid_study(d), "/sweep/mode", "zip"), "/sweep/axes/1/values", {true, false, true}); },
     "/sweep/axes/1", "zip needs axes of one length"},
    {"grid_too_big",
     [](const TempDir& d) {
       json s = grid_study(d);
       s["sweep"]["axes"][0] = {{"name", "a"}, {"param", "/epj/stiffness"}, {"linspace", {1, 2, 1 << 30}}};
       s["sweep"]["axes"][1] = {{"name", "b"}, {"param", "/epj/damping"}, {"linspace", {0, 1, 1 << 30}}};
       return s;
     },
     "/sweep/axes", "more than 2^50"},
    {"no_outputs", [](const TempDir& d) { return without(grid_study(d), "/sweep/outputs"); }, "/sweep/outputs", "missing required value"},
    {"empty_outputs", [](const TempDir& d) { return with(grid_study(d), "/sweep/outputs", json::array()); }, "/sweep/outputs",
     "must not be empty"},
    {"unknown_output", [](const TempDir& d) { return with(grid_study(d), "/sweep/outputs/1", "omega_fnal"); }, "/sweep/outputs/1",
     "unknown output 'omega_fnal'"},
    {"output_twice", [](const TempDir& d) { return with(grid_study(d), "/sweep/outputs/1", "omega_final"); }, "/sweep/outputs/1",
     "already a column"},
    {"output_not_a_name", [](const TempDir& d) { return with(grid_study(d), "/sweep/outputs/0", 7); }, "/sweep/outputs/0",
     "expected an output name"},
    {"csv_not_a_string", [](const TempDir& d) { return with(grid_study(d), "/output/csv", 1); }, "/output/csv", "expected a string"},
    {"unknown_output_key", [](const TempDir& d) { return with(grid_study(d), "/output/path", "x"); }, "/output/path", "unknown key"},
    {"csv_folder_cannot_be_made",
     [](const TempDir& d) { return with(grid_study(d), "/output/csv", d.write("plain_file", "x") + "/sub/out.csv"); }, "/output/csv",
     "cannot create the folder"},
    {"csv_is_a_folder", [](const TempDir& d) { return with(grid_study(d), "/output/csv", d.path); }, "/output/csv", "is a folder"},
};

class BadStudyCli : public ::testing::TestWithParam<BadStudy> {};

TEST_P(BadStudyCli, ExitsTwoWithOneLineNamingTheFileAndPointer) {
  const TempDir dir;
  const BadStudy& c = GetParam();
  const std::string path = dir.write("study.json", c.study(dir).dump(2));
  const CliResult r = run_cli({"sweep", path, "--threads", "1"});
  EXPECT_TRUE(user_error(r, path, c.pointer, c.words));
  EXPECT_FALSE(fs::exists(dir.file("out.csv"))) << "a bad study wrote rows";
}

INSTANTIATE_TEST_SUITE_P(Sweep, BadStudyCli, ::testing::ValuesIn(kBadStudies),
                         [](const ::testing::TestParamInfo<BadStudy>& i) { return std::string(i.param.label); });

TEST(SweepStudy, MissingStudyFile) {
  const TempDir dir;
  const std::string path = dir.file("none.json");
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), path, "", "cannot open file"));
}

TEST(SweepStudy, SyntaxErrorInTheStudy) {
  const TempDir dir;
  const std::string path = dir.write("s.json", "{\"model\": \"x.json\", \"sweep\": {\"mode\": }");
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), path, "/sweep/mode", "invalid JSON"));
}

TEST(SweepStudy, OverflowingNumberInTheStudy) {
  const TempDir dir;
  std::string text = grid_study(dir).dump();
  text.replace(text.find("1000"), 4, "1e999");
  const std::string path = dir.write("s.json", text);
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), path, "/sweep/axes/0/values/0", "must be finite"));
}

TEST(SweepStudy, StudyThatIsNotAnObject) {
  const TempDir dir;
  const std::string path = dir.write("s.json", "[1, 2]");
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), path, "", "expected an object"));
}

TEST(SweepStudy, BrokenModelNamesTheModelFile) {
  const TempDir dir;
  const std::string model = dir.write("model.json", "{\"bodies\": [}");
  const std::string path = dir.write("s.json", with(grid_study(dir), "/model", "model.json").dump());
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), model, "/bodies/0", "invalid JSON"));
}

TEST(SweepStudy, InvalidModelNamesTheModelFileAndPointer) {
  const TempDir dir;
  json model = test::prototype_document();
  model["epj"]["colour"] = "red";
  const std::string model_path = dir.write("model.json", model.dump());
  const std::string path = dir.write("s.json", with(grid_study(dir), "/model", "model.json").dump());
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), model_path, "/epj/colour", "unknown key"));
}

TEST(SweepStudy, BadCommandLineValues) {
  const TempDir dir;
  const std::string path = dir.write("s.json", grid_study(dir).dump());
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{{"--shard", "2/2"},
                                                                                    {"--shard", "1"},
                                                                                    {"--shard", "a/b"},
                                                                                    {"--shard", "0/0"},
                                                                                    {"--shard", "-1/2"},
                                                                                    {"--threads", "0"},
                                                                                    {"--threads", "many"},
                                                                                    {"--colour"}}) {
    std::vector<std::string> full{"sweep", path};
    full.insert(full.end(), args.begin(), args.end());
    const CliResult r = run_cli(full);
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << (args.size() > 1 ? args[1] : "") << ": " << describe(r);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << describe(r);
    EXPECT_NE(r.err.find(args[0]), std::string::npos) << describe(r);
  }
  EXPECT_FALSE(fs::exists(dir.file("out.csv")));
}

TEST(SweepStudy, UnwritableOutNamesThePath) {
  const TempDir dir;
  const std::string path = dir.write("s.json", grid_study(dir).dump());
  const std::string out = dir.write("plain_file", "x") + "/out.csv";
  EXPECT_TRUE(user_error(run_cli({"sweep", path, "--out", out}), out, "", "cannot create the folder"));
}

// --- What a valid study resolves to. ------------------------------------------------------

TEST(SweepStudy, ModelIsRelativeToTheStudyAndOutputToTheWorkingDirectory) {
  const TempDir dir;
  fs::create_directory(dir.file("configs"));
  dir.write("configs/robot.json", test::prototype_document().dump());
  json s = grid_study(dir);
  s["model"] = "robot.json";
  s["output"]["csv"] = "results/k.csv";
  const std::string path = dir.write("configs/k.json", s.dump());
  const Study st = load_study(path);
  EXPECT_EQ(st.model_file, "robot.json");
  EXPECT_EQ(fs::path(st.model_path), fs::path(dir.file("configs")) / "robot.json");
  EXPECT_EQ(st.csv, "results/k.csv");  // run_study opens it relative to the working directory
  EXPECT_EQ(st.points.size(), 4u);
}

TEST(SweepStudy, DefaultCsvIsNamedAfterTheStudy) {
  const TempDir dir;
  const std::string path = dir.write("fig5.json", without(grid_study(dir), "/output").dump());
  EXPECT_EQ(load_study(path).csv, "results/fig5.csv");
}

TEST(SweepStudy, SetChangesTheModelAndTheHash) {
  const TempDir dir;
  const Study plain = load_study(dir.write("a.json", grid_study(dir).dump()));
  const Study set = load_study(dir.write("b.json", with(grid_study(dir), "/set", {{"/epj/damping", 0.5}}).dump()));
  EXPECT_EQ(set.model_document["epj"]["damping"], 0.5);
  EXPECT_NE(plain.hash, set.hash);
  EXPECT_EQ(plain.hash.size(), 16u);
}

TEST(SweepStudy, HashIgnoresHowNumbersAndPathsAreWritten) {
  const TempDir dir;
  json a = grid_study(dir);
  json b = grid_study(dir);
  b["sweep"]["axes"][0]["values"] = {1000.0, 2e3};
  b["output"]["csv"] = dir.file("elsewhere.csv");
  b["description"] = "the same rows";
  EXPECT_EQ(load_study(dir.write("a.json", a.dump())).hash, load_study(dir.write("b.json", b.dump(4))).hash);
  b["sweep"]["outputs"] = {"omega_final", "jump_height"};
  EXPECT_NE(load_study(dir.write("a.json", a.dump())).hash, load_study(dir.write("b.json", b.dump())).hash);
}

TEST(SweepStudy, NormalWithoutAMeanScattersAroundTheModelsValue) {
  const TempDir dir;
  json s = random_study(dir);
  s["sweep"]["axes"][0].erase("uniform");
  s["sweep"]["axes"][0]["normal"] = {{"sd", 10}};
  const Study st = load_study(dir.write("s.json", s.dump()));
  const double stiffness = test::prototype_document()["epj"]["stiffness"].get<double>();
  EXPECT_EQ(st.axes[0].a, stiffness);
  EXPECT_EQ(st.axes[0].b, 10.0);
  EXPECT_EQ(st.resolved["axes"][0]["normal"]["mean"], stiffness);  // recorded: the hash follows the model's value
}

TEST(SweepStudy, ShippedStudiesLoad) {
  for (const char* name : {"sweep_stiffness", "sweep_joint_x", "sweep_joint_y", "sweep_grid_xyk", "robustness"}) {
    const Study s = load_study(test::source_path(std::string("configs/") + name + ".json"));
    EXPECT_GT(s.points.size(), 0u) << name;
    EXPECT_EQ(s.csv, std::string("results/") + name + ".csv") << name;
  }
  EXPECT_EQ(load_study(test::source_path("configs/sweep_grid_xyk.json")).points.size(), 21u * 21u * 21u);
  EXPECT_EQ(load_study(test::source_path("configs/sweep_stiffness.json")).points.size(), 102u);
}

// Friendlier studies: a misspelt key says what it meant, before the missing key it explains;
// a parameter may name its element instead of its index, and means the same value.
TEST(SweepStudy, AMisspeltKeySaysWhatItMeant) {
  const TempDir dir;
  json s = grid_study(dir);
  s["sweep"]["axes"][0].erase("param");
  s["sweep"]["axes"][0]["parm"] = "/epj/stiffness";
  const std::string path = dir.write("study.json", s.dump(2));
  EXPECT_TRUE(user_error(run_cli({"sweep", path}), path, "/sweep/axes/0/parm", "unknown key; did you mean \"param\"?"));
  s = random_study(dir);
  s["sweep"].erase("seed");
  s["sweep"]["sead"] = 3;
  EXPECT_TRUE(user_error(run_cli({"sweep", dir.write("study.json", s.dump(2))}), path, "/sweep/sead", "unknown key; did you mean \"seed\"?"));
}

TEST(SweepStudy, ANamePointerIsTheIndexPointer) {
  const TempDir dir;
  json by_name = grid_study(dir), by_index = grid_study(dir);
  by_name["sweep"]["axes"][0]["param"] = "/bodies/body/mass";
  by_index["sweep"]["axes"][0]["param"] = "/bodies/0/mass";
  by_name["sweep"]["axes"][0]["values"] = by_index["sweep"]["axes"][0]["values"] = {0.11, 0.13};
  by_name["set"] = {{"/joints/knee/angle", 2.31}};
  by_index["set"] = {{"/joints/1/angle", 2.31}};
  by_index["output"]["csv"] = dir.file("index.csv");
  ASSERT_EQ(run_cli({"sweep", dir.write("name.json", by_name.dump()), "--quiet"}).exit_code, 0);
  ASSERT_EQ(run_cli({"sweep", dir.write("index.json", by_index.dump()), "--quiet"}).exit_code, 0);
  EXPECT_EQ(test::slurp(dir.file("out.csv")), test::slurp(dir.file("index.csv")));
  const json a = json::parse(test::slurp(dir.file("out.csv.json"))), b = json::parse(test::slurp(dir.file("index.csv.json")));
  EXPECT_EQ(a["hash"], b["hash"]);  // the same study
  EXPECT_EQ(a["study"]["axes"][0]["param"], "/bodies/body/mass");  // written back by name
  EXPECT_EQ(b["study"]["axes"][0]["param"], "/bodies/body/mass");
}

}  // namespace
}  // namespace jumpsim::sweep
