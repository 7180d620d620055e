// Counts of the rows of a CSV: per status, and the no_flip and epj_end outcomes when the study
// reports them. Fed in index order, from a computed row or from a row read back (resume, merge).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace jumpsim::sweep {

// no_flip of one row: true, false, or unknown (the robot did not land); kNoFlipAbsent when
// the study does not report it.
enum class NoFlip : std::int8_t { absent = -2, unknown = -1, no = 0, yes = 1 };
NoFlip no_flip_of(double value);              // from the output value (1, 0 or NaN)
NoFlip no_flip_of_text(std::string_view cell);  // from the CSV cell ("true", "false", "nan")

class Tally {
 public:
  // epj_end: the row's epj_end cell ("relocked", "nan" ...); "" when the study does not report it.
  void add(std::string_view status, NoFlip no_flip, std::string_view epj_end = {});
  std::uint64_t rows() const { return rows_; }
  std::uint64_t count(std::string_view status) const;

  nlohmann::json statuses_json() const;  // {"ok": 97, "invalid_model": 3}
  nlohmann::json no_flip_json() const;   // null, or {"true": n, "false": n, "unknown": n, "fraction_true": x}
  std::string statuses_text() const;     // "ok 97, invalid_model 3" (display order, then alphabetical)
  std::string no_flip_text() const;      // "" if not reported
  nlohmann::json epj_end_json() const;   // null, or {"relocked": n, "open": n, ..., "unknown": n}
  std::string epj_end_text() const;      // "relocked 12, open 3"; "" if not reported

 private:
  std::vector<std::pair<std::string, std::uint64_t>> counts_;
  std::uint64_t rows_ = 0;
  bool has_no_flip_ = false;
  std::uint64_t flip_[3] = {0, 0, 0};  // unknown, no, yes
  std::vector<std::pair<std::string, std::uint64_t>> epj_end_;  // in order of first appearance
  bool has_epj_end_ = false;
};

}  // namespace jumpsim::sweep
