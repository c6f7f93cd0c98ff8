// Tests of the CSV reader on records as laboratories write them (issue 15, item 6): a delimiter
// at the end of every line, whitespace-separated .dat files with tabs, --fs against a time
// column, a time column whose unit is probably not seconds. (A file of its own, next to
// csv_test.cc's contract tests.)
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sysid/csv.h"
#include "sysid/error.h"

namespace sysid {
namespace csv_lab_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

constexpr char kSource[] = "f.csv";

std::string ErrorOf(const std::string& text, const CsvOptions& options) {
  try {
    ParseIoCsv(text, kSource, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

CsvOptions Fs(double hz, bool check = false) {
  CsvOptions o;
  o.fs_hz = hz;
  o.check_time_against_fs = check;
  return o;
}

std::vector<double> Values(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

TEST(CsvLabTest, DelimiterAtTheEndOfEveryLineIsIgnored) {
  for (const char* d : {",", ";", "\t"}) {
    SCOPED_TRACE(std::string("delimiter '") + d + "'");
    const std::string D = d;
    // With a header (the header's trailing delimiter too) and without one.
    const IoRecord h = ParseIoCsv("t" + D + "u" + D + "y" + D + "\n0" + D + "1" + D + "2" + D +
                                      "\n0.5" + D + "3" + D + "4" + D + " \n",
                                  kSource);
    EXPECT_EQ(h.header, (std::vector<std::string>{"t", "u", "y"}));
    EXPECT_EQ(Values(h.u), (std::vector<double>{1, 3}));
    EXPECT_EQ(Values(h.y), (std::vector<double>{2, 4}));
    EXPECT_DOUBLE_EQ(h.sample_rate_hz, 2.0);
    // Two columns and a trailing delimiter: still columns 1 and 2, not 2 and an empty 3.
    const IoRecord n = ParseIoCsv("1" + D + "2" + D + "\n3" + D + "4" + D + "\n", kSource, Fs(10));
    EXPECT_EQ(n.input_index, 1);
    EXPECT_EQ(n.output_index, 2);
    EXPECT_EQ(Values(n.u), (std::vector<double>{1, 3}));
    // Rows with and without it mixed.
    const IoRecord m = ParseIoCsv("1" + D + "2\n3" + D + "4" + D + "\n", kSource, Fs(10));
    EXPECT_EQ(Values(m.y), (std::vector<double>{2, 4}));
  }
}

TEST(CsvLabTest, AnEmptyLastFieldOfADeclaredColumnIsStillACell) {
  // Header "u,y,z": the empty third field is column z's (missing) cell, not a trailing
  // delimiter; unselected, it is fine; selected, it is an error as before.
  const IoRecord r = ParseIoCsv("u,y,z\n1,2,\n3,4,5\n", kSource, Fs(1));
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  CsvOptions o = Fs(1);
  o.output_column = "z";
  EXPECT_EQ(ErrorOf("u,y,z\n1,2,\n3,4,5\n", o),
            "f.csv:2:5: field 3 ('z') is empty, not a finite number (fill in or remove this row)");
  // Two empty fields at the end are one too many.
  EXPECT_EQ(ErrorOf("u,y\n1,2,,\n", Fs(1)).substr(0, 27), "f.csv:2:5: row has 4 fields");
}

TEST(CsvLabTest, WhitespaceDatFileWithTabsAndSpaces) {
  // As benchmark collections ship them: no header, numbers in columns padded with spaces and
  // tabs, read with --fs.
  const std::string text =
      "  1.0000000e+00\t \t-2.5000000e-01\n"
      "  -3.0000000e+00\t\t 4.0000000e+00\n"
      "\t5.0e-1   6\t\n";
  const IoRecord r = ParseIoCsv(text, kSource, Fs(100));
  EXPECT_EQ(r.delimiter, ' ');
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, -3, 0.5}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{-0.25, 4, 6}));
  // Three columns (t, u, y) without a header: columns 2 and 3, as for CSV.
  const IoRecord t = ParseIoCsv("0 1\t\t2\n0.01 3\t\t4\n", kSource, Fs(100));
  EXPECT_EQ(Values(t.u), (std::vector<double>{1, 3}));
  // A tab-separated file with a header keeps empty cells as cells.
  const IoRecord h = ParseIoCsv("u\ty\tz\n1\t2\t\n3\t4\t5\n", kSource, Fs(1));
  EXPECT_EQ(h.delimiter, '\t');
  EXPECT_EQ(Values(h.y), (std::vector<double>{2, 4}));
}

TEST(CsvLabTest, FsMustAgreeWithATimeColumnWhenAsked) {
  const std::string text = "t,u,y\n0,1,2\n0.001,3,4\n0.002,5,6\n";
  // Agreeing (to 0.1 %): accepted; fs wins and the time column is not reported as used.
  const IoRecord ok = ParseIoCsv(text, kSource, Fs(1000.5, true));
  EXPECT_DOUBLE_EQ(ok.sample_rate_hz, 1000.5);
  EXPECT_EQ(ok.time_index, 0);
  EXPECT_EQ(ErrorOf(text, Fs(500, true)),
            "f.csv: 'fs_hz' 500 Hz disagrees with the time in field 1 ('t'): its mean step 0.001 "
            "gives 1000 Hz (give the right 'fs_hz', or leave 'fs_hz' out to take the rate from the "
            "time)");
  // A factor of 1000: the time is probably in ms (or fs in kHz).
  EXPECT_NE(
      ErrorOf(text, Fs(1e6, true)).find("(its unit may not be seconds; give the right 'fs_hz'"),
      std::string::npos);
  // Not asked (other readers: lift's fs = 1 "in samples"): the time column is ignored.
  EXPECT_DOUBLE_EQ(ParseIoCsv(text, kSource, Fs(1)).sample_rate_hz, 1.0);
  // A column named t that is the input is not a time.
  CsvOptions o = Fs(7, true);
  o.input_column = "t";
  EXPECT_EQ(Values(ParseIoCsv(text, kSource, o).u), (std::vector<double>{0, 0.001, 0.002}));
}

TEST(CsvLabTest, TimeColumnOutsideOneHertzToTenMegahertzIsAWarning) {
  const IoRecord ms = ParseIoCsv("t,u,y\n0,1,2\n2,3,4\n4,5,6\n", kSource);  // 0.5 Hz
  ASSERT_EQ(ms.warnings.size(), 1u);
  EXPECT_EQ(ms.warnings[0],
            "f.csv: the time in field 1 ('t') gives a sample rate of 0.5 Hz, below 1 Hz: its unit "
            "may not be seconds (give the time in seconds, or 'fs_hz' HZ)");
  const IoRecord ns = ParseIoCsv("t,u,y\n0,1,2\n1e-8,3,4\n2e-8,5,6\n", kSource);
  ASSERT_EQ(ns.warnings.size(), 1u);
  EXPECT_NE(ns.warnings[0].find("1e+08 Hz, above 10 MHz"), std::string::npos) << ns.warnings[0];
  EXPECT_TRUE(ParseIoCsv("t,u,y\n0,1,2\n1,3,4\n", kSource).warnings.empty());      // 1 Hz
  EXPECT_TRUE(ParseIoCsv("t,u,y\n0,1,2\n1e-7,3,4\n", kSource).warnings.empty());   // 10 MHz
}

}  // namespace
}  // namespace csv_lab_test
}  // namespace sysid
