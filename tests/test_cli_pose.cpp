// `jumpsim validate` (cli/pose.cpp): a model's assembled crouch (--pose, --pose --json), and
// studies checked as sweep and optimize check them. The pose must be the one the simulation
// starts from: it is compared with the first row of `jumpsim run --trajectory`.
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::CliResult;
using test::run_cli;

std::string describe(const CliResult& r) {
  return "exit " + std::to_string(r.exit_code) + ", stderr [" + r.err + "], stdout [" + r.out.substr(0, 300) + "]";
}

json pose(const std::vector<std::string>& extra) {
  std::vector<std::string> args{"validate", "--pose", "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.err, "");
  return json::parse(r.out);
}

// The trajectory's first row (t = 0), column name -> value.
std::map<std::string, double> first_row(const std::string& model, const std::vector<std::string>& extra) {
  const test::TempDir dir;
  const std::string csv = dir.file("t.csv");
  std::vector<std::string> args{"run", model, "--trajectory", csv};
  args.insert(args.end(), extra.begin(), extra.end());
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  std::ifstream in(csv);
  std::string head, row, cell;
  std::getline(in, head);
  std::getline(in, row);
  std::vector<std::string> names;
  std::stringstream h(head), v(row);
  while (std::getline(h, cell, ',')) names.push_back(cell);
  std::map<std::string, double> out;
  for (std::size_t i = 0; std::getline(v, cell, ','); ++i)
    if (i != 1) out[names.at(i)] = std::stod(cell);  // column 1 is the phase
  return out;
}

void expect_pose_is_the_simulations_start(const std::string& model, const std::vector<std::string>& sets) {
  std::vector<std::string> extra{model};
  extra.insert(extra.end(), sets.begin(), sets.end());
  const json p = pose(extra);
  const auto row = first_row(model, sets);
  int points = 0;
  for (const json& b : p.at("bodies")) {
    const std::string name = b.at("name");
    EXPECT_NEAR(b["com"][0].get<double>(), row.at(name + ".x"), 1e-12) << name;
    EXPECT_NEAR(b["com"][1].get<double>(), row.at(name + ".y"), 1e-12) << name;
    EXPECT_NEAR(b["theta"].get<double>(), row.at(name + ".theta"), 1e-12) << name;
    for (const auto& [point, at] : b.at("points").items()) {
      EXPECT_NEAR(at[0].get<double>(), row.at(name + "." + point + ".x"), 1e-12) << name << "." << point;
      EXPECT_NEAR(at[1].get<double>(), row.at(name + "." + point + ".y"), 1e-12) << name << "." << point;
      ++points;
    }
  }
  EXPECT_GT(points, 0);
  EXPECT_NEAR(p["com"][0].get<double>(), row.at("com_x"), 1e-12);
  EXPECT_NEAR(p["com"][1].get<double>(), row.at("com_y"), 1e-12);
  EXPECT_NEAR(p["foot"]["at"][1].get<double>(), 0.0, 1e-9) << "the foot stands on the ground";
  for (const json& c : p.at("contacts")) {
    if (c.at("initial")) {
      EXPECT_NEAR(c["at"][1].get<double>(), 0.0, 1e-9) << c.at("name");
    }
  }
  if (!p.at("epj").is_null()) {
    EXPECT_NEAR(p["epj"]["spring_length"].get<double>(), row.at("spring_length"), 1e-12);
  }
}

TEST(CliPose, PoseJsonIsWhereTheSimulationStarts) {
  expect_pose_is_the_simulations_start(test::source_path("configs/prototype.json"), {});
  expect_pose_is_the_simulations_start(test::source_path("configs/examples/hopper.json"), {});
  expect_pose_is_the_simulations_start(test::source_path("configs/examples/epj_robot.json"), {"--set", "/epj/joint_x=0.032"});
}

TEST(CliPose, SetMovesThePose) {
  const std::string model = test::source_path("configs/examples/epj_robot.json");
  const json a = pose({model}), b = pose({model, "--set", "/epj/joint_x=0.032"});
  ASSERT_TRUE(a.at("epj").is_object());
  // O moves 2 mm forward in the body frame (the robot is assembled anew about its pinned foot,
  // so it is O's distance from the body's tail, 30.4 mm before, that shows it).
  const auto from_tail = [](const json& p) {
    const json& tail = p["bodies"][0]["points"]["tail"];
    return std::hypot(p["epj"]["O"][0].get<double>() - tail[0].get<double>(), p["epj"]["O"][1].get<double>() - tail[1].get<double>());
  };
  EXPECT_NEAR(from_tail(b) - from_tail(a), std::hypot(0.032, 0.0038) - std::hypot(0.0302, 0.0038), 1e-9);
  EXPECT_TRUE(pose({test::source_path("configs/examples/hopper.json")}).at("epj").is_null());
}

TEST(CliPose, PoseTextNamesEveryBodyAndJoint) {
  const std::string model = test::source_path("configs/examples/epj_robot.json");
  const CliResult r = run_cli({"validate", "--pose", model});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const char* name : {"body", "rear_frame", "femur", "tibia", "joint hip", "joint knee", "joint epj", "EPJ spring"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name << " in " << r.out;
  // Where the spring's end C sits: on the rear frame's arm, or off it when OC is longer.
  EXPECT_NE(r.out.find("EPJ spring ends: C ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("on rear_frame (on or inside its outline), D ("), std::string::npos) << r.out;
  const CliResult off = run_cli({"validate", "--pose", model, "--set", "/epj/l_oc=0.045"});
  ASSERT_EQ(off.exit_code, 0) << describe(off);
  EXPECT_NE(off.out.find(" mm outside the outline of rear_frame, D ("), std::string::npos) << off.out;
}

TEST(CliPose, ValidateChecksStudies) {
  const CliResult sweep = run_cli({"validate", test::source_path("configs/examples/epj_sweep.json")});
  EXPECT_EQ(sweep.exit_code, 0) << describe(sweep);
  EXPECT_NE(sweep.out.find("ok (sweep study, grid, 52 points;"), std::string::npos) << sweep.out;
  const CliResult zero = run_cli({"validate", test::source_path("configs/zero_stiffness.json")});
  EXPECT_EQ(zero.exit_code, 0) << describe(zero);
  EXPECT_NE(zero.out.find("ok (optimisation study, zero_crossing"), std::string::npos) << zero.out;
  // A mistake in a study is found without running it: one line naming the file and pointer.
  json study = test::read_document("configs/examples/hopper_sweep.json");
  study["model"] = test::source_path("configs/examples/hopper.json");
  study["sweep"]["axes"][0]["param"] = "/torsion_springs/0/stifness";
  const test::TempFile f(study.dump(), ".json");
  const CliResult bad = run_cli({"validate", f.path});
  EXPECT_EQ(bad.exit_code, 2) << describe(bad);
  EXPECT_EQ(bad.err.rfind(f.path + ": /sweep/axes/0/param: ", 0), 0u) << describe(bad);
  // --pose and --set are for models.
  EXPECT_EQ(run_cli({"validate", "--pose", test::source_path("configs/examples/epj_sweep.json")}).exit_code, 2);
  EXPECT_EQ(run_cli({"validate", test::source_path("configs/examples/epj_sweep.json"), "--set", "/a=1"}).exit_code, 2);
}

}  // namespace
}  // namespace jumpsim
