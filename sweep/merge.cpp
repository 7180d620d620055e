#include "merge.hpp"

#include "files.hpp"

#include "core/load.hpp"
#include "csv.hpp"
#include "engine.hpp"
#include "manifest.hpp"
#include "study.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

namespace jumpsim::sweep {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct ShardFile {
  std::string csv, manifest;
  ManifestInfo info;
  std::unique_ptr<LineReader> reader;
};

std::string shard_text(const Shard& s) { return std::to_string(s.index) + "/" + std::to_string(s.count); }

}  // namespace

MergeReport merge_shards(const std::string& out, const std::vector<std::string>& inputs) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string start_time = utc_now();
  if (inputs.empty()) throw InputError(out, "", "merge needs the CSV of every shard");
  std::vector<ShardFile> given;
  for (const std::string& csv : inputs) {
    ShardFile s;
    s.csv = csv;
    s.manifest = manifest_path(csv);
    std::error_code ec;
    if (!fs::exists(s.manifest, ec)) throw InputError(s.manifest, "", "missing: every shard's CSV needs the manifest its run wrote");
    s.info = read_manifest(s.manifest);
    if (fs::exists(out, ec) && fs::equivalent(out, csv, ec)) throw InputError(out, "", "is also one of the shards");
    given.push_back(std::move(s));
  }
  const ShardFile& first = given.front();
  const std::uint64_t n = first.info.shard.count;
  for (ShardFile& s : given) {
    if (s.info.hash != first.info.hash)
      throw InputError(s.manifest, "/hash", "belongs to another study than " + first.csv + " (hash " + s.info.hash + ", not " +
                                                first.info.hash + ")");
    if (s.info.shard.count != n)
      throw InputError(s.manifest, "/shard/count", "is shard " + shard_text(s.info.shard) + ", but " + first.csv + " is one of " +
                                                       std::to_string(n));
    if (s.info.shard.index >= n) throw InputError(s.manifest, "/shard/index", "must be less than the shard count " + std::to_string(n));
    if (!s.info.completed)
      throw InputError(s.manifest, "/completed", "shard " + shard_text(s.info.shard) +
                                                     " is not complete: finish it with jumpsim sweep ... --shard " + shard_text(s.info.shard) +
                                                     " --resume");
  }
  auto missing_shards = [&] {
    std::string missing;
    std::uint64_t count = 0;
    for (std::uint64_t i = 0; i < n; ++i) {
      bool found = false;
      for (const ShardFile& s : given) found |= s.info.shard.index == i;
      if (!found && ++count <= 10) missing += (missing.empty() ? "" : ", ") + shard_text({i, n});
    }
    return InputError(out, "", "the study was split into " + std::to_string(n) + " shards; missing " + missing +
                                   (count > 10 ? " and " + std::to_string(count - 10) + " more" : ""));
  };
  if (n > given.size()) throw missing_shards();
  std::vector<ShardFile*> by_index(static_cast<std::size_t>(n), nullptr);
  for (ShardFile& s : given) {
    ShardFile*& slot = by_index[static_cast<std::size_t>(s.info.shard.index)];
    if (slot) throw InputError(s.manifest, "/shard/index", "shard " + shard_text(s.info.shard) + " is given twice (also " + slot->csv + ")");
    slot = &s;
  }
  const json& raw = first.info.raw;
  const json total_json = raw.value("points_total", json());
  if (!total_json.is_number_unsigned()) throw InputError(first.manifest, "/points_total", "expected a whole number");
  const std::uint64_t total = total_json.get<std::uint64_t>();
  for (ShardFile* s : by_index)
    if (s->info.points != s->info.shard.size(total))
      throw InputError(s->manifest, "/points", "does not match the study's " + std::to_string(total) + " points");

  // Every row must be the point its index names: the study's points, rebuilt from the manifest.
  const PointSet points = resolved_points(raw.value("study", json()), first.manifest, "/study");
  if (points.size() != total) throw InputError(first.manifest, "/study", "has " + std::to_string(points.size()) + " points, not points_total");
  prepare_output(out, "");
  std::string header;
  Columns columns;
  for (ShardFile* s : by_index) {
    s->reader = std::make_unique<LineReader>(s->csv);
    std::string line;
    bool complete = false;
    if (!s->reader->next(line, complete) || !complete) throw InputError(s->csv, "", "has no header line");
    if (s == by_index.front()) header = line, columns = columns_of(line);
    else if (line != header) throw InputError(s->csv, "", "its header differs from " + by_index.front()->csv + "'s");
  }

  // Written through OUT.tmp renamed over OUT (locked while it is written; the temporary removed
  // if anything fails), or in place where OUT is a device, FIFO or symlink.
  const bool regular = replaceable(out);
  std::optional<LockedFile> lock;
  if (regular) lock.emplace(out);
  const std::string target = regular ? out + ".tmp" : out;
  const int fd = open(target.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(out, "", "cannot write " + target + ": " + std::strerror(errno));
  auto abandon = [&] {
    ::close(fd);
    if (regular) std::remove(target.c_str());
    if (lock) lock->discard();
  };
  auto fail = [&](const std::string& why) {
    abandon();
    throw InputError(out, "", why);
  };
  MergeReport report;
  report.shards = n;
  std::string buffer = header + '\n';
  auto flush = [&] {
    if (!write_all(fd, buffer)) fail("cannot write: " + std::string(std::strerror(errno)));
    buffer.clear();
  };
  try {
    std::string line;
    std::vector<std::string> fields;
    std::vector<double> axis_values;
    ParsedRow row;
    for (std::uint64_t g = 0; g < total; ++g) {
      ShardFile& s = *by_index[static_cast<std::size_t>(g % n)];
      bool complete = false;
      const std::string where = "row " + std::to_string(g / n + 1);
      if (!s.reader->next(line, complete) || !complete) throw InputError(s.csv, "", "ends before its " + where + " (index " + std::to_string(g) + ")");
      if (!parse_row(line, columns, fields, row)) throw InputError(s.csv, "", where + " is not a row of this study");
      if (row.index != g) throw InputError(s.csv, "", where + " has index " + std::to_string(row.index) + ", expected " + std::to_string(g));
      if (const std::string why = axis_mismatch(fields, g, points, axis_values); !why.empty())
        throw InputError(s.csv, "", where + " (index " + std::to_string(g) + ") " + why + "; the file was edited or is another study's");
      report.tally.add(row.status, row.no_flip, row.epj_end);
      buffer += line;
      buffer += '\n';
      if (buffer.size() >= (1u << 20)) flush();
    }
    for (ShardFile* s : by_index) {
      bool complete = false;
      if (s->reader->next(line, complete)) throw InputError(s->csv, "", "has more rows than its share of the study");
    }
  } catch (const InputError&) {
    abandon();
    throw;
  }
  flush();
  if (::close(fd) != 0) {
    const int e = errno;
    if (regular) std::remove(target.c_str());
    if (lock) lock->discard();
    throw InputError(out, "", "cannot write: " + std::string(std::strerror(e)));
  }
  if (regular && std::rename(target.c_str(), out.c_str()) != 0) {
    const int e = errno;
    std::remove(target.c_str());
    if (lock) lock->discard();
    throw InputError(out, "", "cannot write (renaming " + target + " over it): " + std::string(std::strerror(e)));
  }
  if (lock) lock->close_checked();
  report.rows = report.tally.rows();
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  Manifest m;
  m.resolved = raw.at("study");
  m.hash = first.info.hash;
  m.study_file = raw.value("study_file", "");
  m.model_file = raw.value("model_file", "");
  m.csv = out;
  m.points = m.points_total = total;
  m.rows = report.rows;
  m.start_time = start_time;
  m.end_time = utc_now();
  m.wall_time_s = report.wall_time_s;
  m.simulations_per_second = std::nan("");  // the shards ran elsewhere; their figures are in merged_from
  m.tally = report.tally;
  m.completed = true;
  m.merged_from = json::array();
  for (ShardFile* s : by_index) {
    const json& r = s->info.raw;
    m.merged_from.push_back({{"csv", s->csv},
                             {"shard", r.value("shard", json())},
                             {"threads", r.value("threads", json())},
                             {"start_time", r.value("start_time", json())},
                             {"end_time", r.value("end_time", json())},
                             {"wall_time_s", r.value("wall_time_s", json())},
                             {"simulations_per_second", r.value("simulations_per_second", json())}});
  }
  write_manifest(manifest_path(out), m);
  return report;
}

}  // namespace jumpsim::sweep
