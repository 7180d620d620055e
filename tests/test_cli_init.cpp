// `jumpsim init --template NAME FILE` (cli/init.cpp): writes the starter model of
// configs/examples/ byte for byte, a model that validates and jumps, and never writes over an
// existing file.
#include "support.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

namespace jumpsim {
namespace {

using nlohmann::json;
using test::CliResult;
using test::run_cli;
using test::slurp;

std::string describe(const CliResult& r) {
  return "exit " + std::to_string(r.exit_code) + ", stderr [" + r.err + "], stdout [" + r.out.substr(0, 300) + "]";
}

// Exit 2 with one line on stderr that names the file and says `words`.
::testing::AssertionResult user_error(const CliResult& r, const std::string& file, const std::string& words) {
  if (r.exit_code != 2) return ::testing::AssertionFailure() << "expected exit 2: " << describe(r);
  if (r.err.empty() || r.err.find('\n') != r.err.size() - 1) return ::testing::AssertionFailure() << "not one line: " << describe(r);
  if (r.err.find(file) == std::string::npos || r.err.find(words) == std::string::npos)
    return ::testing::AssertionFailure() << "expected '" << file << "' and '" << words << "': " << describe(r);
  return ::testing::AssertionSuccess();
}

struct Template {
  const char* name;
  const char* source;
};
const Template kTemplates[] = {{"hopper", "configs/examples/hopper.json"}, {"epj", "configs/examples/epj_robot.json"}};

TEST(CliInit, WritesEachTemplateAsItsExampleFileAModelThatJumps) {
  for (const Template& t : kTemplates) {
    const test::TempDir dir;
    const std::string path = dir.file(std::string(t.name) + ".json");
    const CliResult r = run_cli({"init", "--template", t.name, path});
    ASSERT_EQ(r.exit_code, 0) << t.name << ": " << describe(r);
    EXPECT_NE(r.out.find("jumpsim run " + path), std::string::npos) << "no next step: " << r.out;
    const std::string text = slurp(path);
    EXPECT_EQ(text, slurp(test::source_path(t.source))) << t.name;
    EXPECT_NE(text.find("//"), std::string::npos) << t.name << ": a template explains itself in comments";
    const CliResult run = run_cli({"run", path, "--json"});
    ASSERT_EQ(run.exit_code, 0) << t.name << ": " << describe(run);
    EXPECT_EQ(json::parse(run.out).at("status"), "ok") << t.name << ": " << run.out.substr(0, 400);
  }
}

TEST(CliInit, NeverWritesOverAFile) {
  const test::TempDir dir;
  const std::string path = dir.write("mine.json", "keep me");
  EXPECT_TRUE(user_error(run_cli({"init", "--template", "hopper", path}), path, "already exists"));
  EXPECT_EQ(slurp(path), "keep me");
  // Nor through a symlink, even a dangling one (O_EXCL refuses both).
  const std::string link = dir.file("link.json"), target = dir.file("target.json");
  ASSERT_EQ(::symlink(target.c_str(), link.c_str()), 0);
  EXPECT_TRUE(user_error(run_cli({"init", "--template", "epj", link}), link, "already exists"));
  EXPECT_FALSE(std::filesystem::exists(target));
}

TEST(CliInit, BadTemplateOrFolderExits2WithOneLine) {
  const test::TempDir dir;
  const std::string path = dir.file("x.json");
  const CliResult r = run_cli({"init", "--template", "quadruped", path});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("quadruped"), std::string::npos) << describe(r);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_EQ(run_cli({"init", path}).exit_code, 2);  // --template is required
  const std::string nowhere = dir.file("no/such/folder/x.json");
  EXPECT_TRUE(user_error(run_cli({"init", "--template", "hopper", nowhere}), nowhere, "cannot create"));
}

}  // namespace
}  // namespace jumpsim
