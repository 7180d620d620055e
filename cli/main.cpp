// jumpsim: command line. User errors print one line and exit 2; a physically failed
// simulation is a result (exit 0) with its status; any other exception is a bug, reported
// in one line with exit 3. An interrupted sweep or minimize / maximize / calibrate study
// (SIGINT, SIGTERM) writes what it has and exits 130.
#include "cli/commands.hpp"
#include "core/load.hpp"
#include "core/outputs.hpp"
#include "core/simulate.hpp"
#include "optim/drivers.hpp"
#include "optim/report.hpp"
#include "optim/study.hpp"
#include "sweep/engine.hpp"
#include "sweep/files.hpp"
#include "sweep/interrupt.hpp"
#include "sweep/merge.hpp"
#include "sweep/study.hpp"
#include "jumpsim_commit.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace {

constexpr int kExitUserError = 2;
constexpr int kExitInternalError = 3;
constexpr int kExitInterrupted = 130;

// A bad command-line value found after parsing: one line, exit 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Every message is one line on stderr: line breaks (from a --set value, say) are escaped.
std::string one_line(const std::string& message) {
  std::string out;
  for (const char c : message) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else out += c;
  }
  return out;
}

std::vector<jumpsim::Override> parse_overrides(const std::vector<std::string>& sets, const std::string& file) {
  std::vector<jumpsim::Override> out;
  for (const auto& s : sets) out.push_back(jumpsim::parse_override(s, file));
  return out;
}

// Standard output, flushed: a full disk or a closed pipe is an error with its reason, not a
// silent exit 0.
void flush_stdout() {
  errno = 0;
  std::cout.flush();
  if (!std::cout) throw jumpsim::InputError("standard output", "", std::string("cannot write: ") + std::strerror(errno ? errno : EIO));
}

// The model of run and validate: the file with every --set applied, written to --write-model
// when given (before loading, so that a model that fails can be looked at); a failure the
// --set values cause names the one that does.
jumpsim::Model load_cli_model(const std::string& model_path, const std::vector<std::string>& sets, const std::string& write_model) {
  const std::vector<jumpsim::Override> overrides = parse_overrides(sets, model_path);
  const nlohmann::json document = jumpsim::read_json_file(model_path);
  if (!write_model.empty()) {
    nlohmann::json resolved = document;
    for (const jumpsim::Override& o : overrides) jumpsim::apply_override(resolved, o, model_path);
    jumpsim::sweep::refuse_input_as_output(write_model, {{"model", model_path}});
    jumpsim::sweep::write_whole_file(write_model, jumpsim::json_text(resolved) + "\n");
  }
  std::vector<std::string> labels;
  for (const std::string& set : sets) labels.push_back("--set " + set);
  return jumpsim::load_model_explained(document, overrides, labels, model_path);
}

// run's answer, last on stderr: what the robot did.
void print_run_answer(const jumpsim::Result& r) { std::cerr << one_line("jumpsim run: " + jumpsim::verdict(r)) << "\n"; }

int run_command(const std::string& model_path, const std::vector<std::string>& sets, bool json, const std::string& trajectory,
                const std::string& write_model) {
  const jumpsim::Model model = load_cli_model(model_path, sets, write_model);
  std::ostringstream traj_text;
  std::unique_ptr<jumpsim::TrajectoryWriter> writer;
  jumpsim::SimulationOptions options;
  if (!trajectory.empty()) {
    jumpsim::sweep::refuse_input_as_output(trajectory, {{"model", model_path}});
    writer = std::make_unique<jumpsim::TrajectoryWriter>(traj_text, model);
    options.trajectory = writer.get();
  }
  const jumpsim::Result r = jumpsim::simulate(model, options);
  if (!trajectory.empty()) jumpsim::sweep::write_whole_file(trajectory, traj_text.str());
  if (json)
    std::cout << jumpsim::json_text(jumpsim::result_to_json(model, r)) << "\n";
  else
    jumpsim::print_summary(std::cout, model, r);
  flush_stdout();
  print_run_answer(r);
  return 0;
}

// --threads: at least 1, and at most 8 per core of this machine (more only queue for the cores:
// 5000 threads took 22.5 s for 102 points on 2 cores, and each costs a stack).
void check_threads(const char* command, int threads) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::string prefix = std::string("jumpsim ") + command + ": --threads: ";
  if (threads < 1) throw UsageError(prefix + "must be at least 1, got " + std::to_string(threads));
  if (threads > 8 * cores)
    throw UsageError(prefix + "must be at most " + std::to_string(8 * cores) + " (8 per core of this machine's " + std::to_string(cores) +
                     "), got " + std::to_string(threads));
  // That many threads can run at once here (a process limit, ulimit -u, may say no): checked
  // by starting them, since OpenMP's runtime would print its own error and exit 1 mid-run.
  std::vector<std::thread> probe;
  try {
    for (int i = 1; i < threads; ++i) probe.emplace_back([] {});
  } catch (const std::system_error& e) {
    for (std::thread& t : probe) t.join();
    throw UsageError(prefix + "cannot start " + std::to_string(threads) + " threads here (" + e.code().message() +
                     "; a process limit such as ulimit -u?)");
  }
  for (std::thread& t : probe) t.join();
}

// "I/N" with 0 <= I < N.
jumpsim::sweep::Shard parse_shard(const std::string& text) {
  jumpsim::sweep::Shard s;
  const auto slash = text.find('/');
  auto whole = [](std::string_view t, std::uint64_t& v) {
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
  };
  if (slash == std::string::npos || !whole(std::string_view(text).substr(0, slash), s.index) ||
      !whole(std::string_view(text).substr(slash + 1), s.count) || s.count == 0 || s.index >= s.count)
    throw UsageError("jumpsim sweep: --shard: expected I/N with 0 <= I < N, got '" + text + "'");
  return s;
}

struct SweepArgs {
  std::string study, out, shard;
  int threads = 0;
  bool resume = false, overwrite = false, quiet = false, dry_run = false;
};

constexpr std::size_t kDryRunPoints = 5;  // first points a dry run shows

// sweep --dry-run: the resolved study, the point count and the first points on stdout (JSON),
// without simulating or writing anything.
int sweep_dry_run(const jumpsim::sweep::Study& study, const jumpsim::sweep::Shard& shard, const std::string& csv) {
  const std::uint64_t points = shard.size(study.points.size());
  nlohmann::json first = nlohmann::json::array();
  std::vector<double> values(study.axes.size());
  for (std::uint64_t k = 0; k < points && k < kDryRunPoints; ++k) {
    const std::uint64_t index = shard.global(k);
    study.points.values(index, values.data());
    nlohmann::json point = {{"index", index}};
    for (std::size_t a = 0; a < study.axes.size(); ++a)
      point[study.axes[a].name] = study.axes[a].boolean ? nlohmann::json(values[a] != 0) : nlohmann::json(values[a]);
    first.push_back(point);
  }
  const nlohmann::json out = {{"study", study.resolved}, {"hash", study.hash}, {"csv", csv}, {"points", points},
                              {"points_total", study.points.size()}, {"first_points", first}};
  std::cout << jumpsim::json_text(out) << "\n";
  flush_stdout();
  std::cerr << "jumpsim sweep: dry run: " << points << " points would go to " << csv << "; nothing simulated, nothing written\n";
  return 0;
}

// The sweep's answer, last on stderr: the statuses and the outcome counts.
void print_tally(const char* command, const jumpsim::sweep::Tally& tally) {
  std::cerr << "jumpsim " << command << ": statuses: " << tally.statuses_text() << "\n";
  if (const std::string nf = tally.no_flip_text(); !nf.empty()) std::cerr << "jumpsim " << command << ": no_flip: " << nf << "\n";
  if (const std::string e = tally.epj_end_text(); !e.empty()) std::cerr << "jumpsim " << command << ": epj_end: " << e << "\n";
}

int sweep_command(const SweepArgs& a, bool threads_given) {
  namespace sw = jumpsim::sweep;
  if (threads_given) check_threads("sweep", a.threads);
  const sw::Study study = sw::load_study(a.study);
  sw::RunOptions opt;
  if (!a.shard.empty()) opt.shard = parse_shard(a.shard);
  opt.csv = !a.out.empty() ? a.out : a.shard.empty() ? study.csv : sw::shard_csv_path(study.csv, opt.shard);
  opt.csv_from_study = a.out.empty();
  opt.threads = a.threads;
  if (a.dry_run) return sweep_dry_run(study, opt.shard, opt.csv);
  if (a.resume && a.overwrite) throw UsageError("jumpsim sweep: --resume and --overwrite exclude each other: continue the run or start it over");
  opt.resume = a.resume;
  opt.overwrite = a.overwrite;
  opt.quiet = a.quiet;
  const sw::InterruptHandler interrupt;
  opt.stop = &interrupt.flag();
  const sw::RunReport r = sw::run_study(study, opt);
  if (!a.quiet) {
    char figures[160];
    std::snprintf(figures, sizeof figures, "%llu points in %.2f s (%.1f points/s on %d threads)",
                  static_cast<unsigned long long>(r.rows - r.resumed_rows), r.wall_time_s, r.simulations_per_second, r.threads);
    if (r.already_complete)
      std::cerr << "jumpsim sweep: " << opt.csv << " is already complete (" << r.rows << " rows); nothing to do\n";
    else if (r.completed)
      std::cerr << "jumpsim sweep: completed: " << figures << (r.resumed_rows ? ", after " + std::to_string(r.resumed_rows) + " resumed rows" : "")
                << "\n";
    else
      std::cerr << "jumpsim sweep: interrupted: " << r.rows << " of " << r.points << " rows written (" << figures
                << "); continue with --resume\n";
    print_tally("sweep", r.tally);
  }
  return r.completed ? 0 : kExitInterrupted;
}

struct OptimizeArgs {
  std::string study, out;
  int threads = 0;
  bool dry_run = false;
};

// optimize --dry-run: the study as it will run (the model after "set", the optimize block),
// how many points start it (scan points, or starts) and the first of them, on stdout (JSON),
// without simulating or writing a file (loading the study makes its output folders, as for
// every optimize command).
int optimize_dry_run(const jumpsim::optim::OptimizeStudy& study) {
  namespace op = jumpsim::optim;
  nlohmann::json first = nlohmann::json::array();
  std::size_t points = 0;
  if (study.goal == op::Goal::zero_crossing) {
    const op::ZeroCrossingSpec& z = study.zero;
    const std::vector<double> xs = op::scan_points(z.param.lo, z.param.hi, z.roots.scan);
    points = xs.size() * (z.trace ? z.trace->values.size() : 1);
    for (std::size_t i = 0; i < xs.size() && first.size() < kDryRunPoints; ++i) {
      nlohmann::json p = {{z.param.name, xs[i]}};
      if (z.trace) p[z.trace->name] = z.trace->values.front();
      first.push_back(p);
    }
  } else {
    points = study.search.starts;
    for (std::uint64_t s = 0; s < study.search.starts && first.size() < kDryRunPoints; ++s) {
      const std::vector<double> x = op::start_point(study.search, s);
      nlohmann::json p = nlohmann::json::object();
      for (std::size_t i = 0; i < x.size(); ++i) p[study.search.parameters[i].name] = x[i];
      first.push_back(p);
    }
  }
  const char* what = study.goal == op::Goal::zero_crossing ? "scan_points" : "starts";
  nlohmann::json out = {{"mode", op::goal_name(study.goal)}, {"model", study.model_file}, {"model_document", study.model_document},
                        {"optimize", study.optimize}, {what, points}, {"first_points", first}};
  if (!study.csv.empty()) out["csv"] = study.csv;
  std::cout << jumpsim::json_text(out) << "\n";
  flush_stdout();
  std::cerr << "jumpsim optimize: dry run: " << points << " " << (study.goal == op::Goal::zero_crossing ? "scan points" : "starts")
            << "; nothing simulated, no file written\n";
  return 0;
}

// optimize's answer, last on stderr: the roots, the best point or the fit.
void print_optimize_answer(const nlohmann::json& result) {
  for (const std::string& line : jumpsim::optim::answer_lines(result)) std::cerr << one_line("jumpsim optimize: " + line) << "\n";
}

// The result JSON goes to stdout, or to --out; a one-line summary and the answer to stderr.
int optimize_command(const OptimizeArgs& a, bool threads_given) {
  namespace op = jumpsim::optim;
  if (threads_given) check_threads("optimize", a.threads);
  const op::OptimizeStudy study = op::load_optimize_study(a.study);
  if (a.dry_run) return optimize_dry_run(study);
  if (!a.out.empty()) {
    jumpsim::sweep::prepare_output(a.out, "");
    jumpsim::sweep::refuse_input_as_output(a.out, {{"study", study.file}, {"model", study.model_path}});
  }
  for (const std::string& written : {study.csv, study.fitted_model})
    if (!written.empty()) jumpsim::sweep::refuse_input_as_output(written, {{"study", study.file}, {"model", study.model_path}});
  op::RunSettings settings;
  settings.threads = a.threads;
  // minimize / maximize / calibrate stop at the first SIGINT or SIGTERM and still write their
  // result, history and fitted model: the best point of each start so far. A zero crossing
  // or trace (seconds) keeps the default: the signal ends it.
  std::optional<jumpsim::sweep::InterruptHandler> interrupt;
  if (study.goal != op::Goal::zero_crossing) settings.stop = &interrupt.emplace().flag();
  std::cerr << "jumpsim optimize: " << study.file << ": " << op::goal_name(study.goal) << std::endl;
  const auto t0 = std::chrono::steady_clock::now();
  nlohmann::json result = op::run_optimize_study(study, settings);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result["wall_time_s"] = wall;
  const std::string text = jumpsim::json_text(result) + "\n";
  if (a.out.empty()) {
    std::cout << text;
    flush_stdout();
  } else {
    op::write_file(a.out, text);
  }
  char figures[200];
  std::snprintf(figures, sizeof figures, "%ld simulations in %.2f s", result.value("simulations", 0L), wall);
  std::string summary = figures;
  if (result.contains("roots")) summary += ", " + std::to_string(result["roots"].size()) + " roots/discontinuities";
  if (result.contains("message")) summary += "; " + result["message"].get<std::string>();
  const bool interrupted = result.value("interrupted", false);
  if (interrupted) summary = "interrupted: the best so far of each start is reported; " + summary;
  std::cerr << one_line("jumpsim optimize: " + summary) << "\n";
  print_optimize_answer(result);
  return interrupted ? 130 : 0;
}

struct ValidateArgs {
  std::string path, write_model;
  std::vector<std::string> sets;
  bool pose = false;  // print the model's assembled crouch (cli/pose.cpp)
  bool json = false;  // ... as one JSON object
};

void refuse_model_flags_on_a_study(const ValidateArgs& a) {
  if (a.pose) throw UsageError("jumpsim validate: --pose draws a model; a study names its model in \"model\"");
  if (!a.sets.empty()) throw UsageError("jumpsim validate: --set applies to a model; a study sets its model's values in \"set\"");
}

// validate --write-model of a study: its model after the study's "set", never over the study or
// the model file it names.
void write_study_model(const std::string& out, const std::string& study_file, const std::string& model_path,
                       const nlohmann::json& document) {
  if (out.empty()) return;
  jumpsim::sweep::refuse_input_as_output(out, {{"study", study_file}, {"model", model_path}});
  jumpsim::sweep::write_whole_file(out, jumpsim::json_text(document) + "\n");
}

// validate of a sweep study: the model with "set" loads (load_study) and so does every axis at
// its extreme values.
int validate_sweep_study(const ValidateArgs& a) {
  namespace sw = jumpsim::sweep;
  refuse_model_flags_on_a_study(a);
  const sw::Study study = sw::load_study(a.path);
  sw::check_axis_extremes(study);
  write_study_model(a.write_model, study.file, study.model_path, study.model_document);
  std::string axes;
  for (std::size_t i = 0; i < study.axes.size(); ++i) {
    const sw::AxisExtremes e = sw::axis_extremes(study, i);
    const bool boolean = study.axes[i].boolean;
    axes += (axes.empty() ? "" : ", ") + study.axes[i].name + " " +
            (boolean ? std::string(e.lo != e.hi ? "false, true" : e.lo != 0 ? "true" : "false")
                     : jumpsim::format_number(e.lo) + " .. " + jumpsim::format_number(e.hi));
  }
  std::cout << a.path << ": ok (sweep study, " << sw::mode_name(study.mode) << ", " << study.points.size()
            << " points; the model with \"set\" and every axis's extreme values load: " << axes << ")\n";
  flush_stdout();
  return 0;
}

// validate of an optimisation study: load_optimize_study checks it whole.
int validate_optimize_study(const ValidateArgs& a) {
  namespace op = jumpsim::optim;
  refuse_model_flags_on_a_study(a);
  const op::OptimizeStudy study = op::load_optimize_study(a.path);
  for (const std::string& why : op::parameter_extremes_refused(study))
    std::cerr << one_line("jumpsim validate: note: " + a.path + ": " + why + "; the optimiser takes such points as failed") << "\n";
  write_study_model(a.write_model, study.file, study.model_path, study.model_document);
  std::cout << a.path << ": ok (optimisation study, " << op::goal_name(study.goal);
  if (study.goal == op::Goal::zero_crossing) std::cout << ", " << study.zero.roots.scan << " scan points";
  else std::cout << ", " << study.search.parameters.size() << " parameters, " << study.search.starts << " starts";
  std::cout << ")\n";
  flush_stdout();
  return 0;
}

// jumpsim validate FILE: a model (with --set), or a sweep or optimisation study.
int validate_command(const ValidateArgs& a) {
  const nlohmann::json document = jumpsim::read_json_file(a.path);
  if (document.is_object() && document.contains("sweep")) return validate_sweep_study(a);
  if (document.is_object() && document.contains("optimize")) return validate_optimize_study(a);
  const jumpsim::Model m = load_cli_model(a.path, a.sets, a.write_model);
  if (a.pose) jumpsim::cli::print_pose(std::cout, m, a.json);
  else
    std::cout << a.path << ": ok (" << m.bodies.size() << " bodies, " << m.joints.size() << " joints, " << m.contacts.size()
              << " contact points)\n";
  flush_stdout();
  return 0;
}

int merge_command(const std::string& out, const std::vector<std::string>& shards) {
  const jumpsim::sweep::MergeReport r = jumpsim::sweep::merge_shards(out, shards);
  std::cerr << "jumpsim merge: " << r.rows << " rows from " << r.shards << " shards -> " << out << "\n";
  print_tally("merge", r.tally);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"jumpsim: simulate and design small jumping robots with an elastic passive joint (EPJ)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(JUMPSIM_VERSION) + " (" + JUMPSIM_GIT_COMMIT + ")");

  std::string model_path, trajectory;
  std::vector<std::string> sets;
  bool json = false;
  auto* run = app.add_subcommand("run", "simulate one jump of MODEL.json");
  run->add_option("model", model_path, "model file (JSON)")->required();
  run->add_option("--set", sets, "override a model value: /json/pointer=VALUE (VALUE is JSON; repeatable)");
  run->add_flag("--json", json, "print the result as one JSON object");
  run->add_option("--trajectory", trajectory, "write the trajectory to this CSV file");

  std::string run_write_model;
  run->add_option("--write-model", run_write_model, "write the model after every --set to this file (running it gives the same result)");

  ValidateArgs validate_args;
  auto* validate = app.add_subcommand("validate", "load, check and assemble MODEL.json, or check a sweep or optimize STUDY.json (exit 0 or 2)");
  validate->add_option("file", validate_args.path, "model or study file (JSON)")->required();
  validate->add_option("--set", validate_args.sets, "override a model value: /json/pointer=VALUE");
  validate->add_option("--write-model", validate_args.write_model, "write the model after every --set (a study's: after its \"set\") to this file");
  auto* pose_flag = validate->add_flag("--pose", validate_args.pose, "print the assembled crouch (world frame)");
  validate->add_flag("--json", validate_args.json, "with --pose: the pose as one JSON object")->needs(pose_flag);

  std::string init_template, init_path;
  auto* init = app.add_subcommand("init", "write a starter model FILE (never over an existing file)");
  init->add_option("--template", init_template, "hopper (two links, no EPJ) or epj (a small EPJ robot)")
      ->required()
      ->check(CLI::IsMember(jumpsim::cli::template_names()));
  init->add_option("file", init_path, "model file to create")->required();

  SweepArgs sweep_args;
  auto* sweep = app.add_subcommand("sweep", "run the parameter study STUDY.json into a CSV (rows in index order) and its manifest");
  sweep->add_option("study", sweep_args.study, "study file (JSON)")->required();
  auto* threads_option = sweep->add_option("--threads", sweep_args.threads, "threads (default: OMP_NUM_THREADS, else every core)");
  sweep->add_option("--out", sweep_args.out, "CSV to write (default: the study's output.csv); the manifest is FILE.csv.json");
  sweep->add_flag("--resume", sweep_args.resume, "continue an interrupted run of the same study in the same CSV");
  sweep->add_flag("--overwrite", sweep_args.overwrite, "start over even where the CSV holds an unfinished run (refused without this or --resume)");
  sweep->add_option("--shard", sweep_args.shard, "I/N: compute only the points with index % N == I (into its own CSV)");
  sweep->add_flag("--quiet", sweep_args.quiet, "print nothing but errors");
  sweep->add_flag("--dry-run", sweep_args.dry_run, "print the resolved study, its point count and first points; simulate and write nothing");

  OptimizeArgs optimize_args;
  auto* optimize = app.add_subcommand("optimize", "zero crossings, design optimisation or calibration (STUDY.json's optimize block), with NLopt or Ceres");
  optimize->add_option("study", optimize_args.study, "study file (JSON)")->required();
  optimize->add_option("--out", optimize_args.out, "write the result JSON here (default: stdout)");
  optimize->add_flag("--dry-run", optimize_args.dry_run, "print the study as it will run and its first points; simulate and write nothing");
  auto* optimize_threads = optimize->add_option("--threads", optimize_args.threads, "threads (default: OMP_NUM_THREADS, else every core)");

  std::string merge_out;
  std::vector<std::string> merge_inputs;
  auto* merge = app.add_subcommand("merge", "merge the shard CSVs of one study into the CSV a single run would have written");
  merge->add_option("out", merge_out, "merged CSV to write")->required();
  merge->add_option("shards", merge_inputs, "every shard's CSV (its manifest next to it)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << one_line(std::string("jumpsim: ") + e.what()) << "\n";
    return kExitUserError;
  }

  try {
    if (*run) return run_command(model_path, sets, json, trajectory, run_write_model);
    if (*sweep) return sweep_command(sweep_args, threads_option->count() > 0);
    if (*merge) return merge_command(merge_out, merge_inputs);
    if (*optimize) return optimize_command(optimize_args, optimize_threads->count() > 0);
    if (*validate) return validate_command(validate_args);
    if (*init) return jumpsim::cli::init_command(init_template, init_path);
  } catch (const jumpsim::InputError& e) {
    std::cerr << one_line(e.what()) << "\n";
    return kExitUserError;
  } catch (const UsageError& e) {
    std::cerr << one_line(e.what()) << "\n";
    return kExitUserError;
  } catch (const std::exception& e) {
    std::cerr << one_line(std::string("jumpsim: internal error: ") + e.what()) << "\n";
    return kExitInternalError;
  } catch (...) {
    std::cerr << "jumpsim: internal error: unknown exception\n";
    return kExitInternalError;
  }
  return 0;
}
