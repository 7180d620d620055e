#include "manifest.hpp"

#include "files.hpp"

#include "core/load.hpp"
#include "core/outputs.hpp"
#include "study.hpp"
#include "jumpsim_commit.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>

namespace jumpsim::sweep {

using nlohmann::json;

std::string manifest_path(const std::string& csv) { return csv + ".json"; }

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

json manifest_json(const Manifest& m) {
  auto time_or_null = [](const std::string& s) { return s.empty() ? json(nullptr) : json(s); };
  return {
      {"study", m.study ? m.study->resolved : m.resolved},
      {"hash", m.hash},
      {"study_file", m.study_file},
      {"model_file", m.model_file},
      {"csv", m.csv},
      {"jumpsim", {{"version", JUMPSIM_VERSION}, {"commit", JUMPSIM_GIT_COMMIT}}},
      {"shard", {{"index", m.shard.index}, {"count", m.shard.count}}},
      {"points", m.points},
      {"points_total", m.points_total},
      {"rows", m.rows},
      {"resumed_rows", m.resumed_rows},
      {"threads", m.threads > 0 ? json(m.threads) : json(nullptr)},
      {"start_time", time_or_null(m.start_time)},
      {"end_time", time_or_null(m.end_time)},
      {"wall_time_s", number_or_null(m.wall_time_s)},
      {"simulations_per_second", number_or_null(m.simulations_per_second)},
      {"statuses", m.tally.statuses_json()},
      {"no_flip", m.tally.no_flip_json()},
      {"epj_end", m.tally.epj_end_json()},
      {"completed", m.completed},
      {"interrupted", m.interrupted},
      {"merged_from", m.merged_from},
  };
}

void write_manifest(const std::string& path, const Manifest& m) { write_whole_file(path, json_text(manifest_json(m)) + "\n"); }

ManifestInfo read_manifest(const std::string& path) {
  ManifestInfo info;
  info.raw = read_json_file(path);
  auto need = [&](const char* pointer) -> const json& {
    const json::json_pointer p(pointer);
    if (!info.raw.contains(p)) throw InputError(path, pointer, "missing: not a jumpsim sweep manifest");
    return info.raw.at(p);
  };
  auto whole = [&](const char* pointer) {
    const json& v = need(pointer);
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
      throw InputError(path, pointer, "expected a whole number, got " + v.dump());
    return v.get<std::uint64_t>();
  };
  if (!info.raw.is_object()) throw InputError(path, "", "not a jumpsim sweep manifest");
  const json& hash = need("/hash");
  if (!hash.is_string()) throw InputError(path, "/hash", "expected a string");
  info.hash = hash.get<std::string>();
  info.shard.index = whole("/shard/index");
  info.shard.count = whole("/shard/count");
  info.points = whole("/points");
  const json& completed = need("/completed");
  if (!completed.is_boolean()) throw InputError(path, "/completed", "expected a boolean");
  info.completed = completed.get<bool>();
  if (!info.raw.contains("study")) throw InputError(path, "/study", "missing: not a jumpsim sweep manifest");
  return info;
}

}  // namespace jumpsim::sweep
