#include "csv.hpp"

#include "core/load.hpp"
#include "study.hpp"

#include <charconv>
#include <cmath>

namespace jumpsim::sweep {

std::string header_line(const Study& study) {
  std::string h = "index";
  for (const Axis& a : study.axes) h.append(",").append(a.name);
  for (const OutputField* f : study.outputs) h.append(",").append(f->name);
  return h.append(",status,message\n");
}

void append_csv_field(std::string& out, std::string_view text) {
  bool quote = !text.empty() && (text.front() == ' ' || text.back() == ' ' || text.front() == '\t' || text.back() == '\t');
  for (const char c : text) quote |= c == ',' || c == '"';
  if (quote) out += '"';
  for (const char c : text) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '"') out += "\"\"";
    else out += c;
  }
  if (quote) out += '"';
}

namespace {

void append_value(std::string& out, double v, bool boolean) {
  if (boolean && !std::isnan(v)) out += v != 0 ? "true" : "false";
  else out += format_number(v);
}

}  // namespace

void format_row(std::string& out, std::uint64_t index, const Study& study, const double* axis_values, const Result* r,
                std::string_view status, std::string_view message) {
  out.clear();
  char buf[24];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, index).ptr);
  for (std::size_t a = 0; a < study.axes.size(); ++a) {
    out += ',';
    append_value(out, axis_values[a], study.axes[a].boolean);
  }
  for (const OutputField* f : study.outputs) {
    out += ',';
    out += output_text(*f, r ? f->get(*r) : kNaN);
  }
  out += ',';
  out += status;
  out += ',';
  append_csv_field(out, message);
  out += '\n';
}

bool split_csv_line(std::string_view line, std::vector<std::string>& fields) {
  fields.clear();
  std::size_t i = 0;
  for (;;) {
    std::string field;
    if (i < line.size() && line[i] == '"') {
      ++i;
      for (;;) {
        if (i >= line.size()) return false;  // no closing quote
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      if (i < line.size() && line[i] != ',') return false;
    } else {
      const std::size_t end = std::min(line.find(',', i), line.size());
      field.assign(line.substr(i, end - i));
      if (field.find('"') != std::string::npos) return false;
      i = end;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) return true;
    ++i;  // the comma
  }
}

Columns columns_of(std::string_view header) {
  std::vector<std::string> names;
  Columns c;
  if (!split_csv_line(header, names) || names.size() < 3) return c;
  c.count = names.size();
  c.status = names.size() - 2;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == kNoFlip) c.no_flip = static_cast<std::ptrdiff_t>(i);
    else if (names[i] == kEpjEnd) c.epj_end = static_cast<std::ptrdiff_t>(i);
  return c;
}

bool parse_row(std::string_view line, const Columns& columns, std::vector<std::string>& fields, ParsedRow& row) {
  if (!split_csv_line(line, fields) || fields.size() != columns.count || columns.count < 3) return false;
  const std::string& index = fields[0];
  const auto res = std::from_chars(index.data(), index.data() + index.size(), row.index);
  if (res.ec != std::errc() || res.ptr != index.data() + index.size() || index.empty()) return false;
  row.status = fields[columns.status];
  if (row.status.empty()) return false;
  row.no_flip = columns.no_flip < 0 ? NoFlip::absent : no_flip_of_text(fields[static_cast<std::size_t>(columns.no_flip)]);
  if (columns.epj_end < 0) row.epj_end.clear();
  else row.epj_end = fields[static_cast<std::size_t>(columns.epj_end)];
  return true;
}

LineReader::LineReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
  if (!in_) throw InputError(path, "", "cannot open file");
}

bool LineReader::next(std::string& line, bool& complete) {
  if (!std::getline(in_, line)) return false;
  complete = !in_.eof();  // getline stopped at a '\n' (not at the end of the file)
  if (complete) offset_ += line.size() + 1;
  return true;
}

std::string axis_mismatch(const std::vector<std::string>& fields, std::uint64_t index, const PointSet& points, std::vector<double>& scratch) {
  const std::vector<Axis>& axes = points.axes();
  scratch.resize(axes.size());
  points.values(index, scratch.data());
  std::string expected;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    expected.clear();
    append_value(expected, scratch[a], axes[a].boolean);
    if (1 + a >= fields.size() || fields[1 + a] != expected)
      return "has " + axes[a].name + " = " + (1 + a < fields.size() ? fields[1 + a] : std::string("nothing")) + ", but that point's is " + expected;
  }
  return "";
}

ExistingCsv scan_csv(const std::string& path, const std::string& header, const Shard& shard, std::uint64_t shard_points,
                     const PointSet* points) {
  ExistingCsv e;
  std::vector<double> axis_values;
  LineReader in(path);
  std::string line;
  bool complete = false;
  const std::string_view expected_header(header.data(), header.size() - 1);
  if (!in.next(line, complete) || !complete) {
    if (expected_header.substr(0, line.size()) != line)
      throw InputError(path, "", "does not start with the header of this study");
    return e;  // the header itself is torn: start over
  }
  if (line != expected_header) throw InputError(path, "", "its header does not match the study");
  e.header = true;
  e.complete_bytes = in.complete_bytes();
  const Columns columns = columns_of(line);
  std::vector<std::string> fields;
  ParsedRow row;
  while (in.next(line, complete)) {
    if (!complete) {
      e.torn = true;
      break;
    }
    const std::uint64_t line_number = e.rows + 2;
    if (e.rows >= shard_points) throw InputError(path, "", "has more rows than the study (line " + std::to_string(line_number) + ")");
    if (!parse_row(line, columns, fields, row))
      throw InputError(path, "", "line " + std::to_string(line_number) + " is not a row of this study");
    if (row.index != shard.global(e.rows))
      throw InputError(path, "", "line " + std::to_string(line_number) + " has index " + std::to_string(row.index) + ", expected " +
                                     std::to_string(shard.global(e.rows)));
    if (points) {  // a kept row must be the point its index names: an edited axis value is caught
      const std::string why = axis_mismatch(fields, row.index, *points, axis_values);
      if (!why.empty())
        throw InputError(path, "", "line " + std::to_string(line_number) + " (index " + std::to_string(row.index) + ") " + why +
                                       "; the file was edited or is another study's");
    }
    e.tally.add(row.status, row.no_flip, row.epj_end);
    ++e.rows;
    e.complete_bytes = in.complete_bytes();
  }
  return e;
}

}  // namespace jumpsim::sweep
