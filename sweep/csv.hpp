// The CSV a sweep writes, and reading it back (resume, merge).
//
// Columns: index, one per axis (its name), the requested outputs, status, message. Numbers are
// core's format_number (shortest text that reads back as the same double; NaN is "nan"),
// booleans true/false, categories (epj_end) their name. The message is quoted when it holds a comma, a quote or leading or
// trailing blanks (RFC 4180, quotes doubled); line breaks in it are written as \n and \r,
// so every row is exactly one line ending in '\n'. A file is complete up to its last '\n';
// anything after it is a torn row (the process died while writing).
#pragma once

#include "core/outputs.hpp"
#include "points.hpp"
#include "tally.hpp"

#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace jumpsim::sweep {

struct Study;

std::string header_line(const Study& study);  // with the '\n'

void append_csv_field(std::string& out, std::string_view text);

// One row, with its '\n', into out (replacing its contents). r is null when there is no
// result (the model did not load): every output is then nan.
void format_row(std::string& out, std::uint64_t index, const Study& study, const double* axis_values, const Result* r,
                std::string_view status, std::string_view message);

// Splits one line (without its '\n') into fields; false if the quoting is broken.
bool split_csv_line(std::string_view line, std::vector<std::string>& fields);

// Where the columns of a header are.
struct Columns {
  std::size_t count = 0, status = 0;
  std::ptrdiff_t no_flip = -1;  // -1: not reported
  std::ptrdiff_t epj_end = -1;  // -1: not reported
};
Columns columns_of(std::string_view header_without_newline);

struct ParsedRow {
  std::uint64_t index = 0;
  std::string status;
  NoFlip no_flip = NoFlip::absent;
  std::string epj_end;  // the cell; "" if not reported
};
// false if the line is not a row with these columns.
bool parse_row(std::string_view line, const Columns& columns, std::vector<std::string>& scratch, ParsedRow& row);

// Line by line, keeping the byte offset just past the last complete line.
class LineReader {
 public:
  explicit LineReader(const std::string& path);  // InputError if the file cannot be opened
  // The next line (without '\n'); complete is false for a last line without '\n'.
  bool next(std::string& line, bool& complete);
  std::uint64_t complete_bytes() const { return offset_; }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t offset_ = 0;
};

// What an existing CSV of this study and shard holds (resume): rows are checked to be the
// shard's first rows in index order; a torn last line is not counted (complete_bytes ends
// before it). A file too short to hold the header counts as empty (header = false).
struct ExistingCsv {
  bool header = false;
  std::uint64_t rows = 0;
  std::uint64_t complete_bytes = 0;
  bool torn = false;
  Tally tally;
};
// With `points`, every row's axis values must be those of the point its index names.
ExistingCsv scan_csv(const std::string& path, const std::string& header, const Shard& shard, std::uint64_t shard_points,
                     const PointSet* points = nullptr);

// "" if a row's axis fields (fields[1..]) are the values of point `index`, as the CSV writes
// them; else which axis differs and how (an edited row, or another study's).
std::string axis_mismatch(const std::vector<std::string>& fields, std::uint64_t index, const PointSet& points, std::vector<double>& scratch);

}  // namespace jumpsim::sweep
