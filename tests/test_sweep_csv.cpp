// sweep/csv: escaping, splitting, and reading an existing CSV back for --resume (rows in
// index order, a torn last line dropped, anything else foreign refused).
#include "support.hpp"
#include "sweep/csv.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace jumpsim::sweep {
namespace {

std::string escaped(std::string_view s) {
  std::string out;
  append_csv_field(out, s);
  return out;
}

TEST(SweepCsv, PlainFieldsAreWrittenAsTheyAre) {
  EXPECT_EQ(escaped(""), "");
  EXPECT_EQ(escaped("still on the ground at t_max = 2 s"), "still on the ground at t_max = 2 s");
}

TEST(SweepCsv, CommasAndQuotesAreQuoted) {
  EXPECT_EQ(escaped("must be positive, got -5"), "\"must be positive, got -5\"");
  EXPECT_EQ(escaped("no point named \"toe\""), "\"no point named \"\"toe\"\"\"");
  EXPECT_EQ(escaped(" padded"), "\" padded\"");
}

TEST(SweepCsv, LineBreaksNeverSplitARow) {
  EXPECT_EQ(escaped("a\nb\r"), "a\\nb\\r");
  EXPECT_EQ(escaped("a,\nb").find('\n'), std::string::npos);
}

TEST(SweepCsv, SplitReadsBackWhatWasWritten) {
  const std::vector<std::string> fields{"12", "true", "-0.5", "nan", "invalid_model", "x.json: /a: must be positive, got \"-1\""};
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    append_csv_field(line, fields[i]);
  }
  std::vector<std::string> back;
  ASSERT_TRUE(split_csv_line(line, back));
  EXPECT_EQ(back, fields);
  ASSERT_TRUE(split_csv_line("a,,b,", back));
  EXPECT_EQ(back, (std::vector<std::string>{"a", "", "b", ""}));
}

TEST(SweepCsv, BrokenQuotingIsRefused) {
  std::vector<std::string> f;
  EXPECT_FALSE(split_csv_line("1,\"open", f));
  EXPECT_FALSE(split_csv_line("1,\"a\"b", f));
  EXPECT_FALSE(split_csv_line("1,a\"b", f));
}

TEST(SweepCsv, ColumnsComeFromTheHeader) {
  const Columns c = columns_of("index,k,omega_final,no_flip,status,message");
  EXPECT_EQ(c.count, 6u);
  EXPECT_EQ(c.status, 4u);
  EXPECT_EQ(c.no_flip, 3);
  EXPECT_EQ(columns_of("index,k,status,message").no_flip, -1);
}

TEST(SweepCsv, ParseRowReadsIndexStatusAndNoFlip) {
  const Columns c = columns_of("index,k,no_flip,status,message");
  std::vector<std::string> scratch;
  ParsedRow r;
  ASSERT_TRUE(parse_row("17,1500,true,ok,", c, scratch, r));
  EXPECT_EQ(r.index, 17u);
  EXPECT_EQ(r.status, "ok");
  EXPECT_EQ(r.no_flip, NoFlip::yes);
  ASSERT_TRUE(parse_row("18,-1,nan,invalid_model,\"m.json: /k: must be positive, got -1\"", c, scratch, r));
  EXPECT_EQ(r.no_flip, NoFlip::unknown);
  EXPECT_FALSE(parse_row("x,1500,true,ok,", c, scratch, r));
  EXPECT_FALSE(parse_row("19,1500,ok,", c, scratch, r));        // a column short
  EXPECT_FALSE(parse_row("20,1500,true,,", c, scratch, r));      // no status
}

struct TempCsv {
  explicit TempCsv(const std::string& text) : path(test::write_temp(text, ".csv")) {}
  ~TempCsv() { std::remove(path.c_str()); }
  std::string path;
};

const std::string kHeader = "index,k,status,message\n";

TEST(SweepCsv, ScanCountsCompleteRowsAndDropsATornLine) {
  const std::string rows = "0,1,ok,\n1,2,\"slip\",\n2,3,invalid_model,\"a, b\"\n";
  const TempCsv f(kHeader + rows + "3,4,o");
  const ExistingCsv e = scan_csv(f.path, kHeader, Shard{}, 10);
  EXPECT_TRUE(e.header);
  EXPECT_EQ(e.rows, 3u);
  EXPECT_TRUE(e.torn);
  EXPECT_EQ(e.complete_bytes, kHeader.size() + rows.size());
  EXPECT_EQ(e.tally.count("ok"), 1u);
  EXPECT_EQ(e.tally.count("slip"), 1u);
  EXPECT_EQ(e.tally.count("invalid_model"), 1u);
}

TEST(SweepCsv, ScanFollowsTheShardsIndices) {
  const TempCsv f(kHeader + "1,1,ok,\n4,2,ok,\n");
  EXPECT_EQ(scan_csv(f.path, kHeader, Shard{1, 3}, 4).rows, 2u);
  EXPECT_THROW(scan_csv(f.path, kHeader, Shard{0, 3}, 4), InputError);
}

TEST(SweepCsv, ScanOfATornHeaderStartsOver) {
  const TempCsv f("index,k,sta");
  const ExistingCsv e = scan_csv(f.path, kHeader, Shard{}, 10);
  EXPECT_FALSE(e.header);
  EXPECT_EQ(e.rows, 0u);
}

TEST(SweepCsv, ScanRefusesForeignFiles) {
  const TempCsv other_header("index,x,status,message\n0,1,ok,\n");
  EXPECT_THROW(scan_csv(other_header.path, kHeader, Shard{}, 10), InputError);
  const TempCsv gap(kHeader + "0,1,ok,\n2,1,ok,\n");
  EXPECT_THROW(scan_csv(gap.path, kHeader, Shard{}, 10), InputError);
  const TempCsv garbage(kHeader + "0,1,ok,\nhello\n");
  EXPECT_THROW(scan_csv(garbage.path, kHeader, Shard{}, 10), InputError);
  const TempCsv too_long(kHeader + "0,1,ok,\n1,1,ok,\n");
  EXPECT_THROW(scan_csv(too_long.path, kHeader, Shard{}, 1), InputError);
}

}  // namespace
}  // namespace jumpsim::sweep
