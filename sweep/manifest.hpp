// The manifest next to every CSV (FILE.csv.json): what produced the rows and how far it got.
// Written when a run starts (completed = false) and again when it ends, each time to a
// temporary file renamed over the old one, so it is never torn.
//
//   study            the resolved study (Study::resolved: model after "set", axes, outputs ...)
//   hash             fnv1a64 of study (what --resume and merge compare)
//   study_file, model_file, csv
//   jumpsim          {"version", "commit"}
//   shard            {"index", "count"} (0 of 1 for a whole study)
//   points           rows this CSV holds when complete; points_total: points of the study
//   rows             rows in the CSV; resumed_rows: rows found there when this run started
//   threads, start_time, end_time (UTC, ISO 8601; end null while running), wall_time_s,
//   simulations_per_second (this run's simulations over its wall time)
//   statuses         rows per status; no_flip: {"true", "false", "unknown", "fraction_true"} or null;
//                    epj_end: rows per way the EPJ ended {"relocked": n, "open": n, ...} or null
//   completed        every point has its row; interrupted: stopped by SIGINT/SIGTERM
//   merged_from      (merge only) the shards' CSVs and their run figures
#pragma once

#include "points.hpp"
#include "tally.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace jumpsim::sweep {

struct Study;

struct Manifest {
  const Study* study = nullptr;  // or, for a merge, the study of the shards:
  nlohmann::json resolved;       // used when study is null
  std::string hash, study_file, model_file, csv;
  Shard shard;
  std::uint64_t points = 0, points_total = 0, rows = 0, resumed_rows = 0;
  int threads = 0;  // 0: not applicable (merge), written as null
  std::string start_time, end_time;
  double wall_time_s = 0, simulations_per_second = 0;
  Tally tally;
  bool completed = false, interrupted = false;
  nlohmann::json merged_from;  // null unless merged
};

std::string manifest_path(const std::string& csv);  // csv + ".json"
std::string utc_now();                               // 2026-12-12T13:50:35Z
nlohmann::json manifest_json(const Manifest& m);
void write_manifest(const std::string& path, const Manifest& m);  // InputError if it cannot be written

// A manifest read back: the raw JSON plus what resume and merge check.
struct ManifestInfo {
  nlohmann::json raw;
  std::string hash;
  Shard shard;
  std::uint64_t points = 0;
  bool completed = false;
};
ManifestInfo read_manifest(const std::string& path);  // InputError naming the file and pointer

}  // namespace jumpsim::sweep
