// jumpsim merge OUT.csv SHARD.csv...: the shards of one study (same hash, same shard count,
// every shard index once, each complete) interleaved back into index order: the bytes a
// single run would have written, plus a manifest (merged_from lists the shards' figures).
// The CSV is written to OUT.csv.tmp and renamed, so a failed merge leaves no partial file.
#pragma once

#include "tally.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace jumpsim::sweep {

struct MergeReport {
  std::uint64_t rows = 0;
  std::uint64_t shards = 0;
  double wall_time_s = 0;
  Tally tally;
};

MergeReport merge_shards(const std::string& out_csv, const std::vector<std::string>& shard_csvs);  // InputError on misfit

}  // namespace jumpsim::sweep
