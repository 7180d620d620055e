#include "engine.hpp"

#include "core/load.hpp"
#include "core/patch.hpp"
#include "core/simulate.hpp"
#include "csv.hpp"
#include "files.hpp"
#include "manifest.hpp"
#include "progress.hpp"
#include "study.hpp"
#include "jumpsim_commit.hpp"

#include <fcntl.h>
#include <omp.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>

namespace jumpsim::sweep {

namespace fs = std::filesystem;

Result simulate_point(const Model& model) {
  // Scratch only: simulate() re-initialises everything a run reads, so a reused workspace
  // gives the same bits as a fresh one (tests/test_workspace.cpp checks it).
  thread_local std::unique_ptr<Workspace> ws;
  if (ws) ws->bind(model);
  else ws = std::make_unique<Workspace>(model);
  return simulate(model, *ws);
}

std::string shard_csv_path(const std::string& csv, const Shard& shard) {
  const fs::path p(csv);
  const std::string name =
      p.stem().string() + ".shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count) + p.extension().string();
  return (p.parent_path() / name).string();
}

void prepare_output(const std::string& csv, const std::string& study_file) {
  auto fail = [&](const std::string& what) {
    if (study_file.empty()) throw InputError(csv, "", what);
    throw InputError(study_file, "/output/csv", "'" + csv + "': " + what);
  };
  const fs::path p(csv);
  if (p.filename().empty()) fail("names a folder, not a file");
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail("cannot create the folder " + dir.string() + ": " + ec.message());
  if (fs::is_directory(p, ec)) fail("is a folder");
  if (fs::exists(p, ec) ? access(p.c_str(), W_OK) != 0 : access(dir.c_str(), W_OK | X_OK) != 0)
    fail(std::string("cannot be written: ") + std::strerror(errno));
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The CSV file, written through the descriptor that holds its lock: rows are buffered and
// handed to the OS every flush_rows rows or flush_seconds seconds, whichever comes first, so a
// killed run loses at most that much. A regular file is emptied to its header (fresh) or cut
// after its last complete row; a device or FIFO is only written.
class CsvWriter {
 public:
  CsvWriter(const std::string& path, int fd, bool regular, bool fresh, std::uint64_t keep_bytes, const std::string& header,
            std::uint64_t flush_rows, double flush_seconds)
      : path_(path), fd_(fd), flush_rows_(flush_rows), flush_seconds_(flush_seconds), last_flush_(Clock::now()) {
    if (fresh) {
      if (regular && ftruncate(fd_, 0) != 0) fail("cannot empty");
      buffer_ = header;
      flush();
    } else if (ftruncate(fd_, static_cast<off_t>(keep_bytes)) != 0 || lseek(fd_, 0, SEEK_END) < 0) {
      fail("cannot cut the torn last line");
    }
  }

  void append(std::string_view row) {
    buffer_ += row;
    if (++rows_ >= flush_rows_ || seconds_since(last_flush_) >= flush_seconds_) flush();
  }
  void flush() {
    if (!write_all(fd_, buffer_)) fail("cannot write");
    buffer_.clear();
    rows_ = 0;
    last_flush_ = Clock::now();
  }

 private:
  [[noreturn]] void fail(const char* what) { throw InputError(path_, "", std::string(what) + ": " + std::strerror(errno)); }

  std::string path_;
  int fd_;
  std::string buffer_;
  std::uint64_t rows_ = 0, flush_rows_;
  double flush_seconds_;
  Clock::time_point last_flush_;
};

struct Row {
  std::string text;
  const char* status = "";
  NoFlip no_flip = NoFlip::absent;
  const char* epj_end = "";  // the row's epj_end cell, "" when not reported (static storage)
  bool ready = false;
};

// Rows finish in any order; they leave in index order. Slot k % capacity holds row k while
// it waits for the rows before it.
class ReorderWindow {
 public:
  ReorderWindow(std::size_t capacity, std::uint64_t first) : slots_(capacity), next_(first) {}

  // Hands in row k (taking its text) and passes every row that is now next in line to sink,
  // under the lock. A row more than `capacity` ahead waits for room, unless stopping() says
  // the run is ending: then it is dropped (the file stays a prefix; --resume recomputes it).
  template <class Sink, class Stopping>
  void deliver(std::uint64_t k, Row& row, Sink&& sink, Stopping&& stopping) {
    std::unique_lock lock(mutex_);
    while (k >= next_ + slots_.size()) {
      if (stopping()) return;
      room_.wait_for(lock, std::chrono::milliseconds(100));
    }
    Row& slot = slots_[k % slots_.size()];
    std::swap(slot.text, row.text);
    slot.status = row.status;
    slot.no_flip = row.no_flip;
    slot.epj_end = row.epj_end;
    slot.ready = true;
    const std::uint64_t before = next_;
    for (Row* r = &slots_[next_ % slots_.size()]; r->ready; r = &slots_[next_ % slots_.size()]) {
      sink(*r);
      r->ready = false;
      ++next_;
    }
    if (next_ != before) room_.notify_all();
  }
  std::uint64_t next() const {
    std::lock_guard lock(mutex_);
    return next_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable room_;
  std::vector<Row> slots_;
  std::uint64_t next_;
};

// One per thread: its own model, loaded once, into which each point's values are patched
// (patch.hpp), and its own copy of the model document, whose swept values are overwritten in
// place and loaded for a point the patch cannot set (the pointers to them resolved once).
class PointEvaluator {
 public:
  PointEvaluator(const Study& study, const SimulateFn& simulate)
      : study_(study), simulate_(simulate), document_(study.model_document), values_(study.axes.size()),
        base_(load_model(study.model_document, study.model_file)), patch_(base_, patch_targets(study)) {
    for (const auto& p : study.axis_pointers) slots_.push_back(&document_.at(p));
    for (const OutputField* f : study.outputs) {
      if (std::string_view(f->name) == kNoFlip) no_flip_ = f;
      if (std::string_view(f->name) == kEpjEnd) epj_end_ = f;
    }
    if (patch_.patchable()) patched_.emplace(base_);
  }

  void evaluate(std::uint64_t index, Row& row) {
    study_.points.values(index, values_.data());
    row.no_flip = no_flip_ ? NoFlip::unknown : NoFlip::absent;
    row.epj_end = epj_end_ ? "nan" : "";
    const Model* model = nullptr;
    std::optional<Model> loaded;
    if (patched_ && patch_.apply(*patched_, values_.data())) model = &*patched_;
    else {
      if (patched_) *patched_ = base_;  // the refused values may be half set
      for (std::size_t a = 0; a < slots_.size(); ++a) {
        if (study_.axes[a].boolean) *slots_[a] = values_[a] != 0;
        else *slots_[a] = values_[a];
      }
      try {
        model = &loaded.emplace(load_model(document_, study_.model_file));
      } catch (const InputError& e) {
        return failed(index, row, kInvalidModel, e.what() + culprit_axis());
      } catch (const std::exception& e) {
        return failed(index, row, kInternalError, std::string("loading the model: ") + e.what());
      }
    }
    try {
      const Result r = simulate_(*model);
      row.status = status_name(r.status);
      if (no_flip_) row.no_flip = no_flip_of(no_flip_->get(r));
      if (epj_end_ && r.epj_end != EpjEnd::none) row.epj_end = epj_end_name(r.epj_end);
      format_row(row.text, index, study_, values_.data(), &r, row.status, r.message);
    } catch (const std::exception& e) {
      failed(index, row, kInternalError, e.what());
    }
  }

 private:
  // " (caused by axis 'k' = 2500)": the first axis whose value, put back to the model's (which
  // loads: load_study checked it), makes the point's model load; "" if none alone does. Costs
  // loads only for a point that did not load.
  std::string culprit_axis() {
    if (slots_.size() < 2) return slots_.empty() ? "" : " (caused by axis '" + study_.axes[0].name + "' = " + slots_[0]->dump() + ")";
    for (std::size_t a = 0; a < slots_.size(); ++a) {
      const nlohmann::json value = *slots_[a];
      *slots_[a] = study_.model_document.at(study_.axis_pointers[a]);
      bool loads = true;
      try {
        (void)load_model(document_, study_.model_file);
      } catch (const std::exception&) {
        loads = false;
      }
      *slots_[a] = value;
      if (loads) return " (caused by axis '" + study_.axes[a].name + "' = " + value.dump() + ")";
    }
    return "";
  }

  void failed(std::uint64_t index, Row& row, const char* status, const std::string& message) {
    row.status = status;
    format_row(row.text, index, study_, values_.data(), nullptr, status, message);
  }

  static std::vector<PatchTarget> patch_targets(const Study& study) {
    std::vector<PatchTarget> out;
    for (const Axis& a : study.axes) out.push_back({a.param, a.boolean});
    return out;
  }

  const Study& study_;
  const SimulateFn& simulate_;
  nlohmann::json document_;
  std::vector<nlohmann::json*> slots_;
  std::vector<double> values_;
  const Model base_;
  const ModelPatch patch_;
  std::optional<Model> patched_;
  const OutputField* no_flip_ = nullptr;
  const OutputField* epj_end_ = nullptr;
};

// Whether the file is empty or holds only a prefix of the header line (with its newline).
bool holds_no_rows(const std::string& path, const std::string& header) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec || size > header.size()) return false;
  std::ifstream in(path, std::ios::binary);
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  return in && header.compare(0, text.size(), text) == 0;
}

// Checks an existing manifest and CSV for --resume; fills in where to carry on.
struct ResumePoint {
  bool fresh = true;            // no usable CSV: write it from the header
  std::uint64_t rows = 0, keep_bytes = 0;
  Tally tally;
  bool complete_manifest = false;
};

ResumePoint find_resume_point(const Study& study, const RunOptions& opt, const std::string& header, std::uint64_t points) {
  ResumePoint rp;
  const std::string mpath = manifest_path(opt.csv);
  std::error_code ec;
  const bool have_manifest = fs::exists(mpath, ec), have_csv = fs::exists(opt.csv, ec);
  if (!have_manifest) {
    // A CSV that holds no more than (a part of) its header holds no results: a run killed in
    // its first milliseconds, or the file this run has just created and locked.
    if (have_csv && !holds_no_rows(opt.csv, header))
      throw InputError(mpath, "", "missing, so nothing says that " + opt.csv + " belongs to this study; run without --resume to start over");
    return rp;  // nothing to resume: a fresh start
  }
  const ManifestInfo info = read_manifest(mpath);
  if (info.hash != study.hash)
    throw InputError(mpath, "/hash", opt.csv + " holds another study's results (hash " + info.hash + ", this study " + study.hash +
                                          "); start over with --overwrite");
  if (!(info.shard == opt.shard))
    throw InputError(mpath, "/shard", "written by shard " + std::to_string(info.shard.index) + "/" + std::to_string(info.shard.count) +
                                           ", not by " + std::to_string(opt.shard.index) + "/" + std::to_string(opt.shard.count));
  const nlohmann::json commit = info.raw.value(nlohmann::json::json_pointer("/jumpsim/commit"), nlohmann::json());
  if (commit != JUMPSIM_GIT_COMMIT)
    std::cerr << "jumpsim sweep: warning: " << opt.csv << " was started by jumpsim " << commit.dump() << ", this is "
              << JUMPSIM_GIT_COMMIT << "; rows from the two may differ\n";
  if (!have_csv) return rp;
  const ExistingCsv e = scan_csv(opt.csv, header, opt.shard, points, &study.points);
  if (!e.header) return rp;
  rp.fresh = false;
  rp.rows = e.rows;
  rp.keep_bytes = e.complete_bytes;
  rp.tally = e.tally;
  rp.complete_manifest = info.completed && e.rows == points && !e.torn;
  return rp;
}

// Without --resume or --overwrite, a CSV whose manifest says its run did not complete (it was
// interrupted, killed, or is a shard of another run), or that has no manifest at all (nothing
// says it is complete, or jumpsim's), is not wiped: that would lose its rows.
void refuse_to_wipe_unfinished(const RunOptions& opt, const std::string& header) {
  const std::string mpath = manifest_path(opt.csv);
  std::error_code ec;
  if (!fs::exists(opt.csv, ec) || holds_no_rows(opt.csv, header)) return;
  if (!fs::exists(mpath, ec))
    throw InputError(opt.csv, "", "has rows but no manifest (" + mpath + "), so nothing says its run is complete; start over with --overwrite "
                                  "(--resume cannot continue it without the manifest)");
  nlohmann::json manifest;
  try {
    manifest = read_json_file(mpath);
  } catch (const InputError&) {
    manifest = nullptr;  // unreadable: nothing says the rows are complete
  }
  const nlohmann::json* completed = manifest.is_object() && manifest.contains("completed") ? &manifest["completed"] : nullptr;
  if (completed && completed->is_boolean() && completed->get<bool>()) return;
  std::string state = "incomplete";
  if (manifest.is_object() && manifest.value("interrupted", false)) state = "interrupted";
  std::string rows;
  if (manifest.is_object() && manifest.contains("rows") && manifest.contains("points"))
    rows = " (" + manifest["rows"].dump() + " of " + manifest["points"].dump() + " rows)";
  throw InputError(opt.csv, "", "holds an " + state + " run" + rows + ", says " + mpath +
                                    "; continue it with --resume, or start over with --overwrite");
}

}  // namespace

RunReport run_study(const Study& study, const RunOptions& opt) {
  const auto t0 = Clock::now();
  if (opt.shard.count == 0 || opt.shard.index >= opt.shard.count) throw std::invalid_argument("run_study: bad shard");
  const std::uint64_t points = opt.shard.size(study.points.size());
  const std::string header = header_line(study);
  const std::string mpath = manifest_path(opt.csv);
  prepare_output(opt.csv, opt.csv_from_study ? study.file : "");
  const Inputs inputs{{"study", study.file}, {"model", study.model_path}};
  refuse_input_as_output(opt.csv, inputs);
  // A device or FIFO (--out /dev/null) is written, but has no manifest and cannot be resumed.
  const bool regular = replaceable(opt.csv);
  if (regular) refuse_input_as_output(mpath, inputs);
  else if (opt.resume) throw InputError(opt.csv, "", "is not a regular file, so there is nothing to resume");
  LockedFile csv_file(opt.csv);  // before anything reads it: a second writer is refused here
  if (opt.resume && opt.overwrite) throw std::invalid_argument("run_study: resume and overwrite together");
  if (regular && !opt.resume && !opt.overwrite) refuse_to_wipe_unfinished(opt, header);

  RunReport report;
  report.points = points;
  report.threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  ResumePoint rp;
  if (opt.resume) rp = find_resume_point(study, opt, header, points);
  if (rp.complete_manifest) {
    report.completed = report.already_complete = true;
    report.rows = report.resumed_rows = rp.rows;
    report.tally = rp.tally;
    return report;
  }

  if (!opt.quiet) {  // after every check: a refused run prints only its error
    std::cerr << "jumpsim sweep: " << study.file << ": " << study.points.size() << " points";
    if (opt.shard.count > 1) std::cerr << ", shard " << opt.shard.index << "/" << opt.shard.count << ": " << points;
    if (rp.rows) std::cerr << ", resuming after " << rp.rows << " rows";
    std::cerr << ", " << report.threads << " threads -> " << opt.csv << std::endl;
  }

  Manifest man;
  man.study = &study;
  man.hash = study.hash;
  man.study_file = study.file;
  man.model_file = study.model_path;
  man.csv = opt.csv;
  man.shard = opt.shard;
  man.points = points;
  man.points_total = study.points.size();
  man.rows = man.resumed_rows = rp.rows;
  man.threads = report.threads;
  man.start_time = utc_now();
  man.tally = rp.tally;
  // The CSV first (emptied to its header, or cut after its last complete row), then the
  // manifest, both before the first row: a crash in between leaves a CSV that --resume
  // refuses (an old manifest's hash, or none) rather than old rows under a new manifest.
  CsvWriter writer(opt.csv, csv_file.fd(), regular, rp.fresh, rp.keep_bytes, header, opt.flush_rows, opt.flush_seconds);
  if (regular) write_manifest(mpath, man);
  Tally tally = rp.tally;
  Progress progress(points, rp.rows, !opt.quiet);
  ReorderWindow window(static_cast<std::size_t>(opt.window_per_thread) * static_cast<std::size_t>(report.threads), rp.rows);
  std::atomic<bool> io_failed{false};
  std::optional<InputError> io_error;  // set once, under the window's lock
  auto stopping = [&] { return io_failed.load(std::memory_order_relaxed) || (opt.stop && opt.stop->load(std::memory_order_relaxed)); };
  auto sink = [&](const Row& row) {
    if (io_failed.load(std::memory_order_relaxed)) return;
    try {
      writer.append(row.text);
    } catch (const InputError& e) {
      io_error.emplace(e);
      io_failed = true;
      return;
    }
    tally.add(row.status, row.no_flip, row.epj_end);
    progress.update(tally.rows());
  };

  // The points are handed out one at a time from a shared counter (dynamic scheduling without
  // OpenMP's worksharing loop, which cannot stop early): an interrupt stops the hand-out at
  // once, whatever the count. A point's result depends only on its index, not on its thread.
  const auto last = static_cast<std::uint64_t>(points);
  std::atomic<std::uint64_t> next{rp.rows};
#pragma omp parallel num_threads(report.threads)
  {
    PointEvaluator evaluator(study, opt.simulate);
    Row row;
    while (!stopping()) {
      const std::uint64_t k = next.fetch_add(1, std::memory_order_relaxed);
      if (k >= last) break;
      evaluator.evaluate(opt.shard.global(k), row);
      window.deliver(k, row, sink, stopping);
    }
  }

  if (!io_failed) {
    try {
      writer.flush();
    } catch (const InputError& e) {
      io_error.emplace(e);
      io_failed = true;
    }
  }
  progress.finish(tally.rows());
  report.rows = tally.rows();
  report.resumed_rows = rp.rows;
  report.completed = !io_failed && report.rows == points;
  report.wall_time_s = seconds_since(t0);
  report.simulations_per_second =
      report.wall_time_s > 0 ? static_cast<double>(report.rows - rp.rows) / report.wall_time_s : 0.0;
  report.tally = tally;

  man.rows = report.rows;
  man.end_time = utc_now();
  man.wall_time_s = report.wall_time_s;
  man.simulations_per_second = report.simulations_per_second;
  man.tally = tally;
  man.completed = report.completed;
  man.interrupted = !report.completed && opt.stop && opt.stop->load();
  if (io_error) {  // the CSV's own error is the one to report; the manifest says incomplete if it can
    if (regular) try {
        write_manifest(mpath, man);
      } catch (const InputError&) {
      }
    throw *io_error;
  }
  csv_file.close_checked();
  if (regular) write_manifest(mpath, man);
  return report;
}

}  // namespace jumpsim::sweep
