// Running a study: points in parallel (OpenMP, dynamic schedule), rows streamed to the CSV
// in index order through a bounded reorder window, a manifest next to it, resume and shards.
//
// Determinism: a point's row depends only on the study and its index (points.hpp), and rows
// are written in index order, so the CSV is the same bytes for any thread count, and a
// resumed or merged file is the same bytes as an uninterrupted run.
//
// Memory: each thread holds one copy of the model document and the model and workspace of
// the point it computes; rows that finish ahead of a slower point wait in a window of
// window_per_thread x threads rows; a thread whose row would not fit waits. Nothing grows
// with the number of points.
//
// Durability: the manifest is written (completed = false) before the first row; the CSV is
// handed to the OS every 1024 rows or 0.5 s, whichever comes first, so after a SIGKILL the
// file is a prefix of the complete one, cut anywhere; --resume drops a torn last line and
// carries on.
#pragma once

#include "core/model.hpp"
#include "core/outputs.hpp"
#include "points.hpp"
#include "tally.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

namespace jumpsim::sweep {

struct Study;

// What computes a point's result from its model. The default, simulate_point, runs
// jumpsim::simulate in a workspace kept per thread and rebound to each point's model
// (Workspace::bind keeps the CVODE memory), so a point costs no set-up. Benchmarks
// substitute a stub to time the engine alone.
using SimulateFn = std::function<Result(const Model&)>;
Result simulate_point(const Model& model);

struct RunOptions {
  std::string csv;                 // output path (the manifest is csv + ".json")
  bool csv_from_study = true;      // an unwritable path is reported at the study's /output/csv, else as the path itself
  int threads = 0;                 // 0: OpenMP's default (OMP_NUM_THREADS, else every core)
  bool resume = false;
  // Start over even where the CSV's manifest says its run is unfinished (without it or
  // resume, such a CSV is refused: its rows would be lost).
  bool overwrite = false;
  Shard shard;                     // 0 of 1: the whole study
  bool quiet = false;              // no progress
  const std::atomic<bool>* stop = nullptr;  // when it turns true: hand out no more points, finish, flush
  SimulateFn simulate = simulate_point;
  std::uint64_t window_per_thread = 4096;
  std::uint64_t flush_rows = 1024;  // rows reach the OS every flush_rows rows or flush_seconds, whichever is first
  double flush_seconds = 0.5;
};

struct RunReport {
  bool completed = false;          // every point of the shard has its row
  bool already_complete = false;   // --resume found nothing left to do (files untouched)
  std::uint64_t points = 0;        // rows of the complete CSV
  std::uint64_t rows = 0;          // rows in the CSV now
  std::uint64_t resumed_rows = 0;  // rows that were already there
  int threads = 0;
  double wall_time_s = 0, simulations_per_second = 0;
  Tally tally;                     // over every row of the CSV
};

// Throws InputError for an output that cannot be written or a --resume that does not fit
// (exit 2); everything else about the study was checked by load_study.
RunReport run_study(const Study& study, const RunOptions& options);

// The default CSV of a shard: results/x.csv -> results/x.shard-3-of-16.csv.
std::string shard_csv_path(const std::string& csv, const Shard& shard);

// Creates the CSV's folder if needed and checks that the CSV can be written there.
void prepare_output(const std::string& csv, const std::string& study_file_or_empty);

}  // namespace jumpsim::sweep
