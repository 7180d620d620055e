// Output files (sweep/files) and the commands that write them: inputs are never outputs, a
// second writer is refused naming the first, devices and symlinks are written in place, every
// write error is reported, and an interrupt ends even a 10^12-point sweep at once.
#include "sweep/files.hpp"

#include "core/load.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

extern char** environ;

namespace jumpsim::sweep {
namespace {

namespace fs = std::filesystem;
using test::run_cli;
using test::slurp;
using test::TempDir;

std::string prototype_path() { return test::source_path("configs/prototype.json"); }

// A sweep study of a few points next to a copy of the prototype.
std::string small_study(const TempDir& dir, int points = 4) {
  dir.write("prototype.json", slurp(prototype_path()));
  const nlohmann::json s = {{"model", "prototype.json"},
                            {"sweep", {{"mode", "grid"},
                                       {"axes", nlohmann::json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"linspace", {1200, 1600, points}}}})},
                                       {"outputs", {"omega_final"}}}}};
  return dir.write("study.json", s.dump(2));
}

TEST(Files, AnOutputThatIsAnInputIsRefusedByInodeNotName) {
  TempDir dir;
  const std::string in = dir.write("in.json", "{}");
  const std::string link = dir.file("other-name.json");
  ASSERT_EQ(::link(in.c_str(), link.c_str()), 0);
  try {
    refuse_input_as_output(link, {{"model", in}});
    FAIL() << "a hard link to the input was accepted as an output";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), link);
    EXPECT_NE(e.detail().find("is the model file '" + in + "'"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(refuse_input_as_output(dir.file("new.csv"), {{"model", in}}));   // not there yet
  EXPECT_NO_THROW(refuse_input_as_output(dir.write("x.csv", ""), {{"model", in}}));  // another file
}

TEST(Files, ARegularFileIsReplacedWholeAndNoTemporaryIsLeft) {
  TempDir dir;
  const std::string path = dir.write("r.json", "old");
  write_whole_file(path, "new text\n");
  EXPECT_EQ(slurp(path), "new text\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(Files, ASymlinksTargetIsWrittenInPlaceAndTheLinkStays) {
  TempDir dir;
  const std::string target = dir.write("target.txt", "old");
  const std::string link = dir.file("link.txt");
  ASSERT_EQ(symlink(target.c_str(), link.c_str()), 0);
  write_whole_file(link, "through the link\n");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(target), "through the link\n");
}

TEST(Files, ADeviceIsWrittenInPlaceNotReplaced) {
  TempDir dir;
  const std::string node = dir.file("null");
  if (mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) GTEST_SKIP() << "mknod needs root";
  write_whole_file(node, "into the device\n");
  struct stat st {};
  ASSERT_EQ(stat(node.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "the device node was replaced by a regular file";
  EXPECT_FALSE(fs::exists(node + ".tmp"));
  // The same through the command line: optimize --out onto the device node.
  const auto r = run_cli({"optimize", test::source_path("configs/zero_stiffness.json"), "--out", node});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(stat(node.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST(Files, AFullDiskIsAnErrorWithItsReason) {
  try {
    write_whole_file("/dev/full", "x");
    FAIL() << "writing /dev/full succeeded";
  } catch (const InputError& e) {
    EXPECT_NE(e.detail().find("No space left on device"), std::string::npos) << e.what();
  }
  const auto traj = run_cli({"run", prototype_path(), "--trajectory", "/dev/full"});
  EXPECT_EQ(traj.exit_code, 2);
  EXPECT_NE(traj.err.find("/dev/full: /: cannot write: No space left on device"), std::string::npos) << traj.err;
  // Standard output on a full disk: run --json and optimize exit 2, not 0.
  const std::string cli = JUMPSIM_CLI;
  for (const std::string& args : {" run " + prototype_path() + " --json", " optimize " + test::source_path("configs/zero_stiffness.json")}) {
    const int status = std::system((cli + args + " > /dev/full 2>/dev/null").c_str());
    ASSERT_TRUE(WIFEXITED(status)) << args;
    EXPECT_EQ(WEXITSTATUS(status), 2) << args;
  }
}

TEST(Files, NoCommandOverwritesItsInput) {
  TempDir dir;
  const std::string study = small_study(dir);
  const std::string model = dir.file("prototype.json");
  // A copy of an optimisation study beside the same model (a failure here must not clobber configs/).
  const std::string zero = dir.write("zero.json", slurp(test::source_path("configs/zero_stiffness.json")));
  const std::string study_text = slurp(study), model_text = slurp(model), zero_text = slurp(zero);
  for (const std::vector<std::string>& args : {std::vector<std::string>{"sweep", study, "--out", study},
                                               {"sweep", study, "--out", model},
                                               {"run", model, "--trajectory", model},
                                               {"optimize", zero, "--out", zero},
                                               {"optimize", zero, "--out", model}}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << args.back() << ": " << r.err;
    EXPECT_NE(r.err.find("this command reads; choose another output"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(study), study_text);
  EXPECT_EQ(slurp(model), model_text);
  EXPECT_EQ(slurp(zero), zero_text);
}

TEST(Files, ASecondWriterIsRefusedNamingTheFirst) {
  // This process holds the lock on the CSV; a sweep into it (another process) is refused with
  // exit 2 naming this process's pid, and leaves the file alone.
  TempDir dir;
  const std::string study = small_study(dir);
  const std::string csv = dir.write("out.csv", "not jumpsim's\n");
  {
    LockedFile held(csv);
    const auto r = run_cli({"sweep", study, "--out", csv, "--quiet"});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("is being written by another jumpsim (pid " + std::to_string(getpid()) + ")"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(csv), "not jumpsim's\n");
  }
  // Released: it runs, told to write over a CSV that has no manifest.
  const auto r = run_cli({"sweep", study, "--out", csv, "--quiet", "--overwrite"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(Files, ASweepToADeviceWritesNoManifest) {
  TempDir dir;
  const std::string study = small_study(dir);
  const std::string node = dir.file("null");
  if (mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) GTEST_SKIP() << "mknod needs root";
  const auto r = run_cli({"sweep", study, "--out", node, "--quiet"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(node + ".json"));
  EXPECT_FALSE(fs::exists(node + ".json.tmp"));
  const auto resume = run_cli({"sweep", study, "--out", node, "--resume", "--quiet"});
  EXPECT_EQ(resume.exit_code, 2);
  EXPECT_NE(resume.err.find("not a regular file"), std::string::npos) << resume.err;
}

TEST(Files, AHeaderOnlyCsvWithoutAManifestIsNothingToResume) {
  // What a SIGKILL in a sweep's first milliseconds leaves: --resume starts it afresh.
  TempDir dir;
  const std::string study = small_study(dir);
  const std::string csv = dir.file("out.csv");
  ASSERT_EQ(run_cli({"sweep", study, "--out", csv, "--quiet"}).exit_code, 0);
  const std::string whole = slurp(csv);
  const std::string header = whole.substr(0, whole.find('\n') + 1);
  for (const std::string& left : {header, header.substr(0, header.size() / 2), std::string()}) {
    dir.write("out.csv", left);
    fs::remove(csv + ".json");
    const auto r = run_cli({"sweep", study, "--out", csv, "--resume", "--quiet"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(slurp(csv), whole);
  }
  // A row without a manifest is still refused: nothing says it belongs to this study.
  dir.write("out.csv", whole.substr(0, whole.find('\n', header.size()) + 1));
  fs::remove(csv + ".json");
  const auto r = run_cli({"sweep", study, "--out", csv, "--resume", "--quiet"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing, so nothing says"), std::string::npos) << r.err;
}

TEST(Files, APathThatIsNotUtf8IsWrittenAsBytes) {
  // A path is bytes: its invalid UTF-8 byte shows as U+FFFD in the manifest's JSON, and the
  // files are written (it was exit 3, "invalid UTF-8 byte", after the CSV's header).
  TempDir dir;
  const std::string study = small_study(dir);
  const std::string csv = dir.file("r\xff.csv");
  const auto r = run_cli({"sweep", study, "--out", csv, "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json manifest = nlohmann::json::parse(slurp(csv + ".json"));
  EXPECT_EQ(manifest.at("completed"), true);
  EXPECT_NE(manifest.at("csv").get<std::string>().find("r\xef\xbf\xbd.csv"), std::string::npos);
  const auto resume = run_cli({"sweep", study, "--out", csv, "--resume", "--quiet"});
  EXPECT_EQ(resume.exit_code, 0) << resume.err;
  const auto opt = run_cli({"optimize", test::source_path("configs/zero_stiffness.json"), "--out", dir.file("o\xfe.json")});
  EXPECT_EQ(opt.exit_code, 0) << opt.err;
  EXPECT_TRUE(nlohmann::json::parse(slurp(dir.file("o\xfe.json"))).contains("roots"));
}

TEST(Files, AMergeThatCannotWriteSaysWhyAndLeavesNothing) {
  TempDir dir;
  const std::string study = small_study(dir);
  std::vector<std::string> shards;
  for (int i = 0; i < 2; ++i) {
    shards.push_back(dir.file("s" + std::to_string(i) + ".csv"));
    ASSERT_EQ(run_cli({"sweep", study, "--shard", std::to_string(i) + "/2", "--out", shards.back(), "--quiet"}).exit_code, 0);
  }
  const auto full = run_cli({"merge", "/dev/full", shards[0], shards[1]});
  EXPECT_EQ(full.exit_code, 2);
  EXPECT_NE(full.err.find("/dev/full: /: cannot write: No space left on device"), std::string::npos) << full.err;
  // A shard with an edited axis value: refused, naming the row (the merge rebuilds the study's
  // points from the manifest).
  const std::string first = slurp(shards[0]);
  const std::size_t k = first.find("\n0,") + 3, comma = first.find(',', k);
  dir.write("s0.csv", first.substr(0, k) + "777" + first.substr(comma));
  const auto edited = run_cli({"merge", dir.file("m.csv"), shards[0], shards[1]});
  EXPECT_EQ(edited.exit_code, 2);
  EXPECT_NE(edited.err.find("row 1 (index 0) has k = 777, but that point's is " + first.substr(k, comma - k)), std::string::npos) << edited.err;
  EXPECT_FALSE(fs::exists(dir.file("m.csv")));
  dir.write("s0.csv", first);
  // A shard cut short: refused, with neither OUT nor OUT.tmp left behind.
  const std::string text = slurp(shards[1]);
  dir.write("s1.csv", text.substr(0, text.rfind('\n', text.size() - 2) + 1));
  const std::string out = dir.file("merged.csv");
  const auto cut = run_cli({"merge", out, shards[0], shards[1]});
  EXPECT_EQ(cut.exit_code, 2) << cut.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".tmp"));
}

TEST(Files, ResumeChecksEveryKeptRowsAxisValues) {
  TempDir dir;
  const std::string study = small_study(dir);
  const std::string csv = dir.file("out.csv");
  ASSERT_EQ(run_cli({"sweep", study, "--out", csv, "--quiet"}).exit_code, 0);
  std::string text = slurp(csv);
  const std::size_t row2 = text.find("\n1,") + 3;  // index 1's k
  const std::size_t comma = text.find(',', row2);
  const std::string k = text.substr(row2, comma - row2);
  text.replace(row2, comma - row2, "777");
  dir.write("out.csv", text);
  const auto r = run_cli({"sweep", study, "--out", csv, "--resume", "--quiet"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(index 1) has k = 777, but that point's is " + k), std::string::npos) << r.err;
  EXPECT_EQ(slurp(csv), text);  // refused before anything was written
}

TEST(Files, ThreadsThatCannotStartAreAUserErrorNotAnAbort) {
  // Under a process limit (ulimit -u) OpenMP's runtime printed its own error and exited 1 with
  // a header-only CSV; --threads is now tried first. Root is not held to ulimit -u, so the
  // command runs as nobody.
  if (geteuid() != 0 || std::system("command -v runuser bash > /dev/null") != 0) GTEST_SKIP() << "needs root, runuser and bash";
  TempDir dir;
  std::filesystem::permissions(dir.path, fs::perms::all);
  const std::string study = small_study(dir);
  for (const char* f : {"study.json", "prototype.json"}) std::filesystem::permissions(dir.file(f), fs::perms::all);
  const std::string out = dir.file("out.csv");
  if (std::system(("runuser -u nobody -- test -x " + std::string(JUMPSIM_CLI) + " -a -r " + study).c_str()) != 0)
    GTEST_SKIP() << "nobody cannot run " << JUMPSIM_CLI << " here";
  const std::string command = "runuser -u nobody -- bash -c 'ulimit -u 5; " + std::string(JUMPSIM_CLI) + " sweep " + study +
                              " --threads 16 --out " + out + " --quiet 2> " + dir.file("err.txt") + "'";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(slurp(dir.file("err.txt")).find("--threads: cannot start 16 threads here"), std::string::npos) << slurp(dir.file("err.txt"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(Files, AnInterruptEndsA10To12PointSweepWithinASecond) {
  TempDir dir;
  dir.write("prototype.json", slurp(prototype_path()));
  const nlohmann::json s = {
      {"model", "prototype.json"},
      {"sweep", {{"mode", "grid"},
                 {"axes", nlohmann::json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"linspace", {500, 3000, 10000}}},
                                                 {{"name", "x"}, {"param", "/epj/joint_x"}, {"linspace", {0.025, 0.035, 10000}}},
                                                 {{"name", "y"}, {"param", "/epj/joint_y"}, {"linspace", {0.002, 0.006, 10000}}}})},
                 {"outputs", {"omega_final"}}}},
      {"output", {{"csv", dir.file("huge.csv")}}}};
  const std::string study = dir.write("huge.json", s.dump());
  const std::string cli = JUMPSIM_CLI;
  std::vector<std::string> args{cli, "sweep", study, "--quiet", "--threads", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), nullptr, nullptr, argv.data(), environ), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  pid_t done = 0;
  while ((done = waitpid(pid, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (done == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    FAIL() << "still running 10 s after SIGINT";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_LT(waited, 1.0);
  const nlohmann::json manifest = nlohmann::json::parse(slurp(dir.file("huge.csv.json")));
  EXPECT_EQ(manifest.at("interrupted"), true);
  EXPECT_EQ(manifest.at("points"), 1000000000000ull);
}

}  // namespace
}  // namespace jumpsim::sweep
