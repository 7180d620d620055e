// `jumpsim sweep` and `jumpsim merge` end to end (sweep/engine, sweep/merge): the CSV is the
// same bytes for 1 and 2 threads, after a SIGKILL plus --resume, after SIGINT/SIGTERM plus
// --resume, and for shards merged back; failed points get rows; memory stays flat.
//
// The studies use synthetic models that cost microseconds per point: a pendulum hanging from
// its pin (status no_takeoff at t_max; t_max sets the cost) and a block jammed on the ground
// (ends at once). A negative mass on an axis makes some points invalid_model rows.
#include "support.hpp"
#include "core/simulate.hpp"
#include "jumpsim_commit.hpp"
#include "sweep/outputs.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <set>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace jumpsim {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using nlohmann::json;

#if defined(JUMPSIM_SANITIZED) || defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;  // everything is several times slower and uses more memory
#else
constexpr bool kSanitized = false;
#endif

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json manifest_of(const std::string& csv) { return json::parse(slurp(csv + ".json")); }

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

// A jumpsim process: started at once, waited for (or signalled) later.
class Child {
 public:
  explicit Child(const std::vector<std::string>& args, const std::string& cwd = "",
                 const std::vector<std::pair<std::string, std::string>>& env = {})
      : out_(test::write_temp("", ".out")), err_(test::write_temp("", ".err")) {
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      if (!freopen(out_.c_str(), "w", stdout) || !freopen(err_.c_str(), "w", stderr)) _exit(127);
      if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(127);
      for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      std::vector<std::string> copy = args;
      std::string exe = JUMPSIM_CLI;
      std::vector<char*> argv{exe.data()};
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::remove(out_.c_str());
    std::remove(err_.c_str());
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool running() {
    if (reaped_) return false;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) record(status, nullptr);
    return !reaped_;
  }
  void signal(int sig) { kill(pid_, sig); }
  // Exit code, or 128 + signal.
  int wait() {
    if (!reaped_) {
      int status = 0;
      rusage ru{};
      wait4(pid_, &status, 0, &ru);
      record(status, &ru);
    }
    return code_;
  }
  long max_rss_kb() const { return max_rss_kb_; }
  std::string err() const { return slurp(err_); }
  std::string out() const { return slurp(out_); }
  std::string describe() { return "exit " + std::to_string(wait()) + ", stderr [" + err() + "]"; }

 private:
  void record(int status, const rusage* ru) {
    reaped_ = true;
    code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (ru) max_rss_kb_ = ru->ru_maxrss;
  }
  std::string out_, err_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int code_ = -1;
  long max_rss_kb_ = 0;
};

int run(const std::vector<std::string>& args, std::string* err = nullptr) {
  Child c(args);
  const int code = c.wait();
  if (err) *err = c.err();
  return code;
}

// Waits until the CSV holds at least `rows` complete rows after its header; false if the
// process ended first.
bool wait_for_rows(Child& c, const std::string& csv, std::size_t rows) {
  for (;;) {
    if (lines(slurp(csv)) >= rows + 1) return true;
    if (!c.running()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

json pendulum(double t_max) {
  return {{"name", "pendulum"},
          {"bodies", json::array({{{"name", "bob"}, {"mass", 0.8}, {"inertia", 0.012}, {"com", {0.0, 0.0}}, {"angle", 0.3},
                                   {"points", {{"pivot", {0.0, 0.25}}}}}})},
          {"ground", {{"foot", "bob.pivot"}, {"mu", 100.0}}},
          {"solver", {{"rtol", 1e-6}, {"atol_position", 1e-8}, {"atol_velocity", 1e-8}, {"t_max", t_max}}}};
}

json jammed_block() {
  return {{"name", "jammed block"},
          {"bodies", json::array({{{"name", "block"}, {"mass", 1.0}, {"inertia", 0.01}, {"com", {0.05, 0.05}},
                                   {"points", {{"foot", {0.0, 0.0}}, {"toe", {0.1, 0.0}}}},
                                   {"outline", {{0.0, 0.0}, {0.1, 0.0}, {0.1, 0.1}, {0.0, 0.1}}}}})},
          {"ground", {{"foot", "block.foot"}, {"initial_contacts", {"block.toe"}}}},
          {"solver", {{"t_max", 0.001}}}};
}

// angle (linspace) x mass (0.8, -1: an invalid model, 1.2).
json pendulum_grid(std::uint64_t angles, const std::string& csv) {
  return {{"model", "pendulum.json"},
          {"sweep",
           {{"mode", "grid"},
            {"axes", json::array({{{"name", "angle"}, {"param", "/bodies/0/angle"}, {"linspace", {-1.0, 1.0, angles}}},
                                  {{"name", "mass"}, {"param", "/bodies/0/mass"}, {"values", {0.8, -1, 1.2}}}})},
            {"outputs", {"omega_final", "jump_height", "t_takeoff", "steps"}}}},
          {"output", {{"csv", csv}}}};
}

// angle uniform, mass normal (sd large enough for a few negative, invalid masses).
json pendulum_random(std::uint64_t samples, const std::string& csv, const char* mode = "random") {
  return {{"model", "pendulum.json"},
          {"sweep",
           {{"mode", mode},
            {"samples", samples},
            {"seed", 12345},
            {"axes", json::array({{{"name", "angle"}, {"param", "/bodies/0/angle"}, {"uniform", {-1.0, 1.0}}},
                                  {{"name", "mass"}, {"param", "/bodies/0/mass"}, {"normal", {{"mean", 0.8}, {"sd", 0.4}}}}})},
            {"outputs", {"omega_final", "steps"}}}},
          {"output", {{"csv", csv}}}};
}

// --- One study, run many ways, always the same bytes. -------------------------------------
//
// Big enough to be mid-run when it is killed: rows reach the file every 1024 rows (or 0.5 s),
// the study has 24000 (7500 under the sanitizers), and the test kills it as soon as the first
// rows are there.
class SweepRuns : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    dir_->write("pendulum.json", pendulum(0.3).dump());
    study_ = dir_->write("study.json", pendulum_grid(kSanitized ? 2500 : 8000, dir_->file("out.csv")).dump(2));
    const std::string ref = dir_->file("reference.csv");
    Child c({"sweep", study_, "--threads", "2", "--quiet", "--out", ref});
    ASSERT_EQ(c.wait(), 0) << c.describe();
    reference_ = new std::string(slurp(ref));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete reference_;
  }
  static const std::string& reference() { return *reference_; }

  static TempDir* dir_;
  static std::string study_;
  static std::string* reference_;
};
TempDir* SweepRuns::dir_ = nullptr;
std::string SweepRuns::study_;
std::string* SweepRuns::reference_ = nullptr;

TEST_F(SweepRuns, ReferenceHasEveryRowInIndexOrder) {
  const std::string& r = reference();
  ASSERT_EQ(r.rfind("index,angle,mass,omega_final,jump_height,t_takeoff,steps,status,message\n", 0), 0u) << r.substr(0, 200);
  const std::size_t points = (kSanitized ? 2500 : 8000) * 3;
  EXPECT_EQ(lines(r), points + 1);
  std::istringstream in(r);
  std::string line;
  std::getline(in, line);
  for (std::size_t i = 0; std::getline(in, line); ++i) ASSERT_EQ(line.rfind(std::to_string(i) + ",", 0), 0u) << line;
}

TEST_F(SweepRuns, OneThreadWritesTheSameBytes) {
  const std::string out = dir_->file("one_thread.csv");
  Child c({"sweep", study_, "--threads", "1", "--quiet", "--out", out});
  ASSERT_EQ(c.wait(), 0) << c.describe();
  EXPECT_TRUE(slurp(out) == reference()) << "1 thread and 2 threads wrote different CSVs";
}

TEST_F(SweepRuns, ResumeAfterSigkillEndsWithTheUninterruptedBytes) {
  const std::string out = dir_->file("killed.csv");
  {
    Child c({"sweep", study_, "--threads", "2", "--quiet", "--out", out});
    ASSERT_TRUE(wait_for_rows(c, out, 1)) << "the study ended before it could be killed: " << c.describe();
    c.signal(SIGKILL);
    ASSERT_EQ(c.wait(), 128 + SIGKILL);
  }
  const std::string cut = slurp(out);
  ASSERT_LT(cut.size(), reference().size()) << "the study completed before the kill";
  EXPECT_TRUE(reference().compare(0, cut.size(), cut) == 0) << "a killed run's CSV is not a prefix of the complete one";
  EXPECT_EQ(manifest_of(out)["completed"], false);

  std::string err;
  ASSERT_EQ(run({"sweep", study_, "--threads", "2", "--out", out, "--resume"}, &err), 0) << err;
  EXPECT_TRUE(slurp(out) == reference()) << "resumed CSV differs from an uninterrupted run";
  const json m = manifest_of(out);
  EXPECT_EQ(m["completed"], true);
  EXPECT_EQ(m["rows"], lines(reference()) - 1);
  EXPECT_GT(m["resumed_rows"].get<std::uint64_t>(), 0u);
  EXPECT_NE(err.find("after"), std::string::npos) << err;
}

TEST_F(SweepRuns, ResumeDropsATornLastLine) {
  const std::string out = dir_->file("torn.csv");
  std::size_t cut = reference().size() * 3 / 5;
  while (reference()[cut - 1] == '\n') ++cut;  // in the middle of a row
  std::ofstream(out, std::ios::binary) << reference().substr(0, cut);
  json m = manifest_of(dir_->file("reference.csv"));
  m["completed"] = false;
  std::ofstream(out + ".json") << m.dump();
  ASSERT_EQ(run({"sweep", study_, "--threads", "2", "--quiet", "--out", out, "--resume"}), 0);
  EXPECT_TRUE(slurp(out) == reference());
}

class SweepInterrupt : public SweepRuns, public ::testing::WithParamInterface<int> {};

TEST_P(SweepInterrupt, ExitsWith130AndResumeCompletesTheFile) {
  const int sig = GetParam();
  const std::string out = dir_->file(std::string("interrupted_") + std::to_string(sig) + ".csv");
  Child c({"sweep", study_, "--threads", "2", "--out", out});
  ASSERT_TRUE(wait_for_rows(c, out, 1)) << "the study ended before it could be interrupted: " << c.describe();
  c.signal(sig);
  ASSERT_EQ(c.wait(), 130) << c.describe();
  EXPECT_NE(c.err().find("interrupted"), std::string::npos) << c.err();
  const std::string part = slurp(out);
  ASSERT_FALSE(part.empty());
  EXPECT_EQ(part.back(), '\n') << "the in-flight rows were not flushed whole";
  EXPECT_LT(part.size(), reference().size());
  EXPECT_TRUE(reference().compare(0, part.size(), part) == 0);
  json m = manifest_of(out);
  EXPECT_EQ(m["completed"], false);
  EXPECT_EQ(m["interrupted"], true);
  EXPECT_EQ(m["rows"], lines(part) - 1);
  EXPECT_TRUE(m["end_time"].is_string());

  ASSERT_EQ(run({"sweep", study_, "--threads", "2", "--quiet", "--out", out, "--resume"}), 0);
  EXPECT_TRUE(slurp(out) == reference());
  m = manifest_of(out);
  EXPECT_EQ(m["completed"], true);
  EXPECT_EQ(m["interrupted"], false);
}

INSTANTIATE_TEST_SUITE_P(Sweep, SweepInterrupt, ::testing::Values(SIGINT, SIGTERM),
                         [](const ::testing::TestParamInfo<int>& i) { return i.param == SIGINT ? "sigint" : "sigterm"; });

TEST_F(SweepRuns, ShardsMergeIntoTheSingleRunBytes) {
  // Both shards at once, one thread each, into their default files next to the study's CSV.
  Child s0({"sweep", study_, "--threads", "1", "--quiet", "--shard", "0/2"});
  Child s1({"sweep", study_, "--threads", "1", "--quiet", "--shard", "1/2"});
  ASSERT_EQ(s0.wait(), 0) << s0.describe();
  ASSERT_EQ(s1.wait(), 0) << s1.describe();
  const std::string a = dir_->file("out.shard-0-of-2.csv"), b = dir_->file("out.shard-1-of-2.csv");
  ASSERT_TRUE(fs::exists(a) && fs::exists(b));
  EXPECT_EQ(manifest_of(a)["shard"], json({{"index", 0}, {"count", 2}}));
  EXPECT_EQ(lines(slurp(a)) + lines(slurp(b)), lines(reference()) + 1);  // two headers

  const std::string merged = dir_->file("merged.csv");
  std::string err;
  ASSERT_EQ(run({"merge", merged, b, a}, &err), 0) << err;  // any order
  EXPECT_TRUE(slurp(merged) == reference()) << "merged shards differ from a single run";
  const json m = manifest_of(merged);
  EXPECT_EQ(m["completed"], true);
  EXPECT_EQ(m["hash"], manifest_of(dir_->file("reference.csv"))["hash"]);
  EXPECT_EQ(m["merged_from"].size(), 2u);
  EXPECT_EQ(m["rows"], lines(reference()) - 1);
  EXPECT_EQ(m["statuses"], manifest_of(dir_->file("reference.csv"))["statuses"]);
}

// --- Rows of failed points. -----------------------------------------------------------------

std::vector<std::vector<std::string>> rows_of(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::string f;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted) {
        if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') f += '"', ++i;
        else if (c == '"') quoted = false;
        else f += c;
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        fields.push_back(f), f.clear();
      } else {
        f += c;
      }
    }
    fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

TEST(Sweep, FailedPointsGetRowsWithTheirStatusAndMessage) {
  const TempDir dir;
  dir.write("pendulum.json", pendulum(0.01).dump());
  const std::string study = dir.write("s.json", pendulum_grid(3, dir.file("out.csv")).dump());
  std::string err;
  ASSERT_EQ(run({"sweep", study, "--threads", "2"}, &err), 0) << err;
  const std::string csv = slurp(dir.file("out.csv"));
  const auto rows = rows_of(csv);
  ASSERT_EQ(rows.size(), 9u) << csv;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    ASSERT_EQ(r.size(), 9u) << csv;
    EXPECT_EQ(r[0], std::to_string(i));
    if (i % 3 == 1) {  // mass -1
      EXPECT_EQ(r[2], "-1");
      EXPECT_EQ(r[7], "invalid_model");
      EXPECT_EQ(r[8], "pendulum.json: /bodies/bob/mass: must be positive, got -1.0 (caused by axis 'mass' = -1.0)") << csv;
      for (int k = 3; k <= 6; ++k) EXPECT_EQ(r[k], "nan");
    } else {
      EXPECT_EQ(r[7], "no_takeoff");
      EXPECT_EQ(r[8], "still on the ground at t_max = 0.01 s");
      EXPECT_EQ(r[4], "0");    // jump_height: the CoM never rose
      EXPECT_EQ(r[5], "nan");  // t_takeoff: did not happen
      EXPECT_GT(std::stol(r[6]), 0);
    }
  }
  EXPECT_NE(csv.find("\"pendulum.json: /bodies/bob/mass: must be positive, got -1.0 (caused by axis 'mass' = -1.0)\""), std::string::npos) << "a message with a comma is quoted";
  EXPECT_NE(err.find("statuses: no_takeoff 6, invalid_model 3\n"), std::string::npos) << err;
  EXPECT_EQ(manifest_of(dir.file("out.csv"))["statuses"], json({{"no_takeoff", 6}, {"invalid_model", 3}}));
}

TEST(Sweep, AnAxisValueThePrototypeRefusesIsAnInvalidModelRow) {
  const TempDir dir;
  const json study = {{"model", test::source_path("configs/prototype.json")},
                      {"sweep",
                       {{"mode", "zip"},
                        {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"values", {-5, 1566}}}})},
                        {"outputs", {"omega_final", "no_flip"}}}},
                      {"output", {{"csv", dir.file("k.csv")}}}};
  std::string err;
  ASSERT_EQ(run({"sweep", dir.write("k.json", study.dump()), "--threads", "2"}, &err), 0) << err;
  const auto rows = rows_of(slurp(dir.file("k.csv")));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0][4], "invalid_model");
  EXPECT_NE(rows[0][5].find("/epj/stiffness: must be positive"), std::string::npos) << rows[0][5];
  EXPECT_EQ(rows[0][3], "nan");  // no_flip unknown
  EXPECT_EQ(rows[1][4], "ok");
  EXPECT_TRUE(rows[1][3] == "true" || rows[1][3] == "false") << rows[1][3];
  EXPECT_NE(err.find("no_flip: "), std::string::npos) << err;
  const json nf = manifest_of(dir.file("k.csv"))["no_flip"];
  EXPECT_EQ(nf["true"].get<int>() + nf["false"].get<int>(), 1);
  EXPECT_EQ(nf["unknown"], 1);
}

// --- Determinism of the sampled modes and of the default thread count. ----------------------

class SampledDeterminism : public ::testing::TestWithParam<const char*> {};

TEST_P(SampledDeterminism, OneAndTwoThreadsWriteTheSameBytes) {
  const TempDir dir;
  dir.write("pendulum.json", pendulum(0.02).dump());
  const std::string study = dir.write("s.json", pendulum_random(1500, dir.file("out.csv"), GetParam()).dump());
  ASSERT_EQ(run({"sweep", study, "--threads", "1", "--quiet", "--out", dir.file("one.csv")}), 0);
  ASSERT_EQ(run({"sweep", study, "--threads", "2", "--quiet", "--out", dir.file("two.csv")}), 0);
  const std::string one = slurp(dir.file("one.csv"));
  EXPECT_EQ(lines(one), 1501u);
  EXPECT_TRUE(one == slurp(dir.file("two.csv")));
  EXPECT_NE(one.find("invalid_model"), std::string::npos) << "the normal mass axis should reach negative masses";
}

INSTANTIATE_TEST_SUITE_P(Sweep, SampledDeterminism, ::testing::Values("random", "lhs"));

TEST(Sweep, ThreadsDefaultToOmpNumThreads) {
  const TempDir dir;
  dir.write("pendulum.json", pendulum(0.01).dump());
  const std::string study = dir.write("s.json", pendulum_grid(4, dir.file("out.csv")).dump());
  Child c({"sweep", study, "--quiet"}, "", {{"OMP_NUM_THREADS", "1"}});
  ASSERT_EQ(c.wait(), 0) << c.describe();
  EXPECT_EQ(manifest_of(dir.file("out.csv"))["threads"], 1);
}

// --- Files: where they go, what the manifest says, what the terminal shows. -----------------

TEST(Sweep, OutputIsRelativeToTheWorkingDirectoryAndItsFolderIsCreated) {
  const TempDir dir;
  dir.write("configs/pendulum.json", pendulum(0.01).dump());
  const std::string study = dir.write("configs/s.json", pendulum_grid(2, "out/deep/s.csv").dump());
  fs::create_directory(dir.file("work"));
  Child c({"sweep", study, "--quiet"}, dir.file("work"));
  ASSERT_EQ(c.wait(), 0) << c.describe();
  EXPECT_TRUE(fs::exists(dir.file("work/out/deep/s.csv")));
  EXPECT_TRUE(fs::exists(dir.file("work/out/deep/s.csv.json")));
  EXPECT_FALSE(fs::exists(dir.file("configs/out")));
}

TEST(Sweep, ManifestDescribesTheRun) {
  const TempDir dir;
  dir.write("pendulum.json", pendulum(0.01).dump());
  const std::string study = dir.write("s.json", pendulum_grid(5, dir.file("out.csv")).dump());
  ASSERT_EQ(run({"sweep", study, "--threads", "2", "--quiet"}), 0);
  const json m = manifest_of(dir.file("out.csv"));
  for (const char* key : {"study", "hash", "study_file", "model_file", "csv", "jumpsim", "shard", "points", "points_total", "rows",
                          "threads", "start_time", "end_time", "wall_time_s", "simulations_per_second", "statuses", "completed"})
    EXPECT_TRUE(m.contains(key)) << key << " missing from " << m.dump();
  EXPECT_EQ(m["completed"], true);
  EXPECT_EQ(m["interrupted"], false);
  EXPECT_EQ(m["points"], 15);
  EXPECT_EQ(m["rows"], 15);
  EXPECT_EQ(m["threads"], 2);
  EXPECT_EQ(m["jumpsim"]["version"], JUMPSIM_VERSION);
  EXPECT_EQ(m["jumpsim"]["commit"], JUMPSIM_GIT_COMMIT);
  EXPECT_EQ(m["hash"].get<std::string>().size(), 16u);
  EXPECT_EQ(m["study"]["model"]["name"], "pendulum");
  EXPECT_EQ(m["study"]["axes"][0]["linspace"], json({-1.0, 1.0, 5}));
  EXPECT_GT(m["simulations_per_second"].get<double>(), 0);
  EXPECT_EQ(m["statuses"]["no_takeoff"].get<int>() + m["statuses"]["invalid_model"].get<int>(), 15);
  EXPECT_EQ(m["start_time"].get<std::string>().size(), 20u);  // 2026-12-12T13:50:35Z
}

TEST(Sweep, QuietPrintsNothingAndTheSummaryOtherwise) {
  const TempDir dir;
  dir.write("pendulum.json", pendulum(0.01).dump());
  const std::string study = dir.write("s.json", pendulum_grid(5, dir.file("out.csv")).dump());
  Child quiet({"sweep", study, "--threads", "2", "--quiet"});
  ASSERT_EQ(quiet.wait(), 0);
  EXPECT_EQ(quiet.err(), "");
  EXPECT_EQ(quiet.out(), "");
  Child loud({"sweep", study, "--threads", "2"});
  ASSERT_EQ(loud.wait(), 0);
  const std::string err = loud.err();
  EXPECT_NE(err.find("15 points"), std::string::npos) << err;
  EXPECT_NE(err.find("completed"), std::string::npos) << err;
  EXPECT_NE(err.find("statuses: no_takeoff 10, invalid_model 5"), std::string::npos) << err;
  EXPECT_EQ(err.find('\r'), std::string::npos) << "no live bar when stderr is not a terminal";
  EXPECT_EQ(loud.out(), "");
}

// --- --resume and merge refuse what does not fit. -------------------------------------------

struct SmallStudy {
  SmallStudy() {
    dir.write("pendulum.json", pendulum(0.01).dump());
    study = dir.write("s.json", pendulum_grid(10, dir.file("out.csv")).dump());
    other = dir.write("other.json", pendulum_grid(11, dir.file("out.csv")).dump());
  }
  TempDir dir;
  std::string study, other;
  std::string csv() const { return dir.file("out.csv"); }
};

::testing::AssertionResult one_line_error(int code, const std::string& err, const std::string& prefix, const std::string& words) {
  if (code != 2) return ::testing::AssertionFailure() << "exit " << code << ": " << err;
  if (lines(err) != 1 || err.back() != '\n') return ::testing::AssertionFailure() << "not one line: " << err;
  if (err.rfind(prefix, 0) != 0) return ::testing::AssertionFailure() << "does not start with '" << prefix << "': " << err;
  if (err.find(words) == std::string::npos) return ::testing::AssertionFailure() << "does not say '" << words << "': " << err;
  return ::testing::AssertionSuccess();
}

TEST(SweepResume, WithNothingToResumeStartsFresh) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet", "--resume"}), 0);
  const std::string fresh = slurp(s.csv());
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet", "--out", s.dir.file("plain.csv")}), 0);
  EXPECT_EQ(fresh, slurp(s.dir.file("plain.csv")));
}

TEST(SweepResume, OfACompleteStudyChangesNothing) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string csv = slurp(s.csv()), manifest = slurp(s.csv() + ".json");
  std::string err;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--resume"}, &err), 0) << err;
  EXPECT_NE(err.find("already complete"), std::string::npos) << err;
  EXPECT_EQ(slurp(s.csv()), csv);
  EXPECT_EQ(slurp(s.csv() + ".json"), manifest);
}

TEST(SweepResume, OfAnotherStudyIsRefused) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string before = slurp(s.csv());
  std::string err;
  const int code = run({"sweep", s.other, "--threads", "2", "--out", s.csv(), "--resume"}, &err);
  EXPECT_TRUE(one_line_error(code, err, s.csv() + ".json: /hash: ", "another study"));
  EXPECT_EQ(slurp(s.csv()), before);
}

TEST(SweepResume, OfAnotherShardIsRefused) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet", "--shard", "0/2", "--out", s.csv()}), 0);
  std::string err;
  const int code = run({"sweep", s.study, "--threads", "2", "--shard", "1/2", "--out", s.csv(), "--resume"}, &err);
  EXPECT_TRUE(one_line_error(code, err, s.csv() + ".json: /shard: ", "shard 0/2"));
}

TEST(SweepResume, WithoutAManifestIsRefused) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  fs::remove(s.csv() + ".json");
  std::string err;
  const int code = run({"sweep", s.study, "--threads", "2", "--resume"}, &err);
  EXPECT_TRUE(one_line_error(code, err, s.csv() + ".json: /: ", "run without --resume"));
}

TEST(SweepResume, OfAnEditedCsvIsRefused) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  std::string csv = slurp(s.csv());
  csv.replace(csv.find("\n3,"), 3, "\n7,");
  std::ofstream(s.csv(), std::ios::binary) << csv;
  json m = manifest_of(s.csv());
  m["completed"] = false;
  std::ofstream(s.csv() + ".json") << m.dump();
  std::string err;
  const int code = run({"sweep", s.study, "--threads", "2", "--resume"}, &err);
  EXPECT_TRUE(one_line_error(code, err, s.csv() + ": /: ", "has index 7, expected 3"));
}

// --- No silent loss: an unfinished run is not wiped without --resume or --overwrite. --------

// The manifest of a run that was stopped part way (what SIGINT leaves).
void mark_interrupted(const std::string& csv) {
  json m = manifest_of(csv);
  m["completed"] = false;
  m["interrupted"] = true;
  m["rows"] = 4;
  std::ofstream(csv + ".json") << m.dump();
}

TEST(SweepOverwrite, AnInterruptedCsvIsRefusedWithoutResumeOrOverwrite) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  mark_interrupted(s.csv());
  const std::string csv = slurp(s.csv()), manifest = slurp(s.csv() + ".json");
  std::string err;
  const int code = run({"sweep", s.study, "--threads", "2"}, &err);
  EXPECT_TRUE(one_line_error(code, err, s.csv() + ": /: ", "interrupted run (4 of 30 rows)"));
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  EXPECT_NE(err.find("--overwrite"), std::string::npos) << err;
  EXPECT_EQ(slurp(s.csv()), csv);  // nothing touched
  EXPECT_EQ(slurp(s.csv() + ".json"), manifest);
}

TEST(SweepOverwrite, AnIncompleteCsvOfAnotherStudyIsRefusedToo) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  json m = manifest_of(s.csv());
  m["completed"] = false;
  std::ofstream(s.csv() + ".json") << m.dump();
  const std::string csv = slurp(s.csv());
  std::string err;
  EXPECT_TRUE(one_line_error(run({"sweep", s.other, "--threads", "2", "--out", s.csv()}, &err), err, s.csv() + ": /: ", "incomplete run"));
  EXPECT_EQ(slurp(s.csv()), csv);
}

TEST(SweepOverwrite, ACsvWithoutAManifestIsRefusedWithoutOverwrite) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string reference = slurp(s.csv());
  fs::remove(s.csv() + ".json");
  std::string err;
  const int code = run({"sweep", s.study, "--threads", "2"}, &err);
  EXPECT_TRUE(one_line_error(code, err, s.csv() + ": /: ", "no manifest")) << err;
  EXPECT_NE(err.find("start over with --overwrite"), std::string::npos) << err;
  EXPECT_NE(err.find("--resume cannot"), std::string::npos) << err;
  EXPECT_EQ(slurp(s.csv()), reference);  // nothing touched, no manifest made
  EXPECT_FALSE(fs::exists(s.csv() + ".json"));
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet", "--overwrite"}, &err), 0) << err;
  EXPECT_EQ(slurp(s.csv()), reference);
  EXPECT_TRUE(manifest_of(s.csv())["completed"].get<bool>());
}

TEST(SweepOverwrite, AHeaderOnlyCsvWithoutAManifestHoldsNothingToLose) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string reference = slurp(s.csv());
  std::ofstream(s.csv(), std::ios::binary) << reference.substr(0, reference.find('\n') + 1);
  fs::remove(s.csv() + ".json");
  std::string err;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}, &err), 0) << err;
  EXPECT_EQ(slurp(s.csv()), reference);
}

TEST(SweepOverwrite, OverwriteStartsOver) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string reference = slurp(s.csv());
  mark_interrupted(s.csv());
  std::ofstream(s.csv(), std::ios::app) << "garbage that a fresh run drops\n";
  std::string err;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--overwrite"}, &err), 0) << err;
  EXPECT_EQ(slurp(s.csv()), reference);
  EXPECT_TRUE(manifest_of(s.csv())["completed"].get<bool>());
}

TEST(SweepOverwrite, ResumeStillContinuesAnInterruptedCsv) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string reference = slurp(s.csv());
  mark_interrupted(s.csv());
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet", "--resume"}), 0);
  EXPECT_EQ(slurp(s.csv()), reference);
}

TEST(SweepOverwrite, ACompleteCsvIsStillOverwritten) {
  const SmallStudy s;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  const std::string reference = slurp(s.csv());
  std::string err;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2"}, &err), 0) << err;
  EXPECT_EQ(slurp(s.csv()), reference);
}

TEST(SweepOverwrite, ResumeAndOverwriteTogetherAreRefused) {
  const SmallStudy s;
  std::string err;
  EXPECT_TRUE(one_line_error(run({"sweep", s.study, "--resume", "--overwrite"}, &err), err, "jumpsim sweep: ", "--overwrite"));
  EXPECT_FALSE(fs::exists(s.csv()));
}

// --- A row's outputs are simulate()'s, bit for bit. -----------------------------------------

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Every sweep test compares CSVs written by the same code; this one compares the CSV with the
// simulator: each cell read back is the double simulate() returned for that point (or the
// same boolean or category), so a CSV that rounds its numbers fails here. The stiffnesses give
// the three outcomes of the compression alternative: relocked, resting on the opening stop, and
// shut.
TEST(Sweep, ARowsOutputsReadBackBitIdenticalToSimulate) {
  const TempDir dir;
  json outputs = json::array();
  for (const sweep::OutputField& f : sweep::output_fields()) outputs.push_back(f.name);
  const std::vector<double> stiffness{900.5, 1566.25, 3000};
  const json study = {{"model", test::source_path("configs/alternatives/prototype_compression.json")},
                      {"sweep",
                       {{"mode", "grid"},
                        {"axes", json::array({{{"name", "k"}, {"param", "/epj/stiffness"}, {"values", stiffness}},
                                              {{"name", "epj"}, {"param", "/epj/enabled"}, {"values", {true, false}}}})},
                        {"outputs", outputs}}},
                      {"output", {{"csv", dir.file("all.csv")}}}};
  std::string err;
  ASSERT_EQ(run({"sweep", dir.write("all.json", study.dump()), "--threads", "2"}, &err), 0) << err;
  const auto rows = rows_of(slurp(dir.file("all.csv")));
  ASSERT_EQ(rows.size(), 6u);
  std::set<std::string> ends;
  for (const auto& row : rows) {
    const std::size_t index = std::stoul(row[0]);
    json doc = test::compression_prototype_document();
    doc["epj"]["stiffness"] = stiffness[index / 2];
    doc["epj"]["enabled"] = index % 2 == 0;
    const Result r = simulate(test::model_from(doc));
    ASSERT_EQ(row.size(), 3 + sweep::output_fields().size() + 2);
    for (std::size_t i = 0; i < sweep::output_fields().size(); ++i) {
      const sweep::OutputField& f = sweep::output_fields()[i];
      const std::string& cell = row[3 + i];
      const double expected = f.get(r), read = sweep::output_value(f, cell);
      if (std::isnan(expected)) EXPECT_EQ(cell, "nan") << f.name << " at row " << index;
      else EXPECT_EQ(bits(read), bits(expected)) << f.name << " at row " << index << ": " << cell << " vs " << format_number(expected);
      if (f.name == std::string(sweep::kEpjEnd)) ends.insert(cell);
    }
    EXPECT_EQ(row[3 + sweep::output_fields().size()], status_name(r.status));
  }
  EXPECT_EQ(ends, (std::set<std::string>{"relocked", "on_stop", "shut"}));
  // The outcome counts: on stderr and in the manifest.
  EXPECT_NE(err.find("epj_end: on_stop 1, relocked 2, shut 3\n"), std::string::npos) << err;
  EXPECT_EQ(manifest_of(dir.file("all.csv"))["epj_end"], json({{"relocked", 2}, {"on_stop", 1}, {"shut", 3}}));
  EXPECT_EQ(manifest_of(dir.file("all.csv"))["statuses"], json({{"ok", 6}}));
}

TEST(SweepMerge, RefusesShardsThatDoNotMakeOneStudy) {
  const SmallStudy s;
  auto shard = [&](const std::string& study, const std::string& spec, const std::string& name) {
    const std::string out = s.dir.file(name);
    EXPECT_EQ(run({"sweep", study, "--threads", "1", "--quiet", "--shard", spec, "--out", out}), 0);
    return out;
  };
  const std::string a = shard(s.study, "0/3", "a.csv"), b = shard(s.study, "1/3", "b.csv"), c = shard(s.study, "2/3", "c.csv");
  const std::string other = shard(s.other, "2/3", "other.csv"), half = shard(s.study, "1/2", "half.csv");
  const std::string out = s.dir.file("merged.csv");
  std::string err;
  EXPECT_TRUE(one_line_error(run({"merge", out, a, b}, &err), err, out + ": /: ", "missing 2/3"));
  EXPECT_TRUE(one_line_error(run({"merge", out, a, b, b}, &err), err, b + ".json: /shard/index: ", "given twice"));
  EXPECT_TRUE(one_line_error(run({"merge", out, a, b, other}, &err), err, other + ".json: /hash: ", "another study"));
  EXPECT_TRUE(one_line_error(run({"merge", out, a, b, half}, &err), err, half + ".json: /shard/count: ", "one of 3"));
  json m = manifest_of(c);
  m["completed"] = false;
  std::ofstream(c + ".json") << m.dump();
  EXPECT_TRUE(one_line_error(run({"merge", out, a, b, c}, &err), err, c + ".json: /completed: ", "--resume"));
  m["completed"] = true;
  std::ofstream(c + ".json") << m.dump();
  std::string rows = slurp(c);
  std::ofstream(c, std::ios::binary) << rows.substr(0, rows.rfind('\n', rows.size() - 2) + 1);  // one row short
  EXPECT_TRUE(one_line_error(run({"merge", out, a, b, c}, &err), err, c + ": /: ", "ends before"));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(one_line_error(run({"merge", out, s.dir.file("none.csv")}, &err), err, s.dir.file("none.csv") + ".json: /: ", "manifest"));
  std::ofstream(c, std::ios::binary) << rows;
  ASSERT_EQ(run({"merge", out, c, a, b}, &err), 0) << err;
  ASSERT_EQ(run({"sweep", s.study, "--threads", "2", "--quiet"}), 0);
  EXPECT_EQ(slurp(out), slurp(s.csv()));
}

// --- Memory does not grow with the number of points. ----------------------------------------

long peak_rss_kb(const TempDir& dir, std::uint64_t points) {
  const json study = {{"model", "block.json"},
                      {"sweep",
                       {{"mode", "grid"},
                        {"axes", json::array({{{"name", "mass"}, {"param", "/bodies/0/mass"}, {"linspace", {1.0, 2.0, points}}}})},
                        {"outputs", {"omega_final", "jump_height"}}}},
                      {"output", {{"csv", dir.file("block.csv")}}}};
  // Under AddressSanitizer freed memory sits in a quarantine (256 MB by default) before it is
  // reused, which would look like growth; a small quarantine keeps use-after-free detection.
  Child c({"sweep", dir.write("block_study.json", study.dump()), "--threads", "2", "--quiet"}, "",
          {{"ASAN_OPTIONS", "quarantine_size_mb=8:detect_leaks=1"}});
  EXPECT_EQ(c.wait(), 0) << c.describe();
  EXPECT_EQ(lines(slurp(dir.file("block.csv"))), points + 1);
  return c.max_rss_kb();
}

TEST(SweepMemory, StaysFlatOverALongStudy) {
  const TempDir dir;
  dir.write("block.json", jammed_block().dump());
  // Under AddressSanitizer the small run starts past the points that fill its 8 MB quarantine
  // (about 20,000 of these: a point frees little), so that the quarantine is not counted as growth.
  const std::uint64_t small = kSanitized ? 40000 : 10000, large = kSanitized ? 160000 : 200000;
  const long rss_small = peak_rss_kb(dir, small), rss_large = peak_rss_kb(dir, large);
  RecordProperty("peak_rss_kb_small", static_cast<int>(rss_small));
  RecordProperty("peak_rss_kb_large", static_cast<int>(rss_large));
  // Keeping the rows (~60 bytes each) or the results (~1 kB each) would add 8 MB to 200 MB.
  EXPECT_LT(rss_large - rss_small, 4 * 1024) << small << " points: " << rss_small << " kB, " << large << " points: " << rss_large << " kB";
  if (!kSanitized) {
    EXPECT_LT(rss_large, 100 * 1024) << large << " points";
  }
}

}  // namespace
}  // namespace jumpsim
