// Tests of the CSV data-record reader against the contract (docs/cli.md, "Data records: CSV").
// Error messages are asserted in full: `FILE:LINE:COLUMN: what (what to do)`.
#include "sysid/csv.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "internal/csv_large_file.h"
#include "internal/csv_scan.h"
#include "sysid/error.h"
#include "util/test_util.h"

namespace sysid {
namespace csv_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

constexpr char kSource[] = "f.csv";

// The full message of the InputError that parsing `text` throws, or "no error".
std::string ErrorOf(const std::string& text, const CsvOptions& options = {}) {
  try {
    ParseIoCsv(text, kSource, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

CsvOptions Fs(double hz) {
  CsvOptions options;
  options.fs_hz = hz;
  return options;
}

std::vector<double> Values(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// A file in the temporary folder, removed at the end of the test.
class TempFile {
 public:
  explicit TempFile(const std::string& contents) {
    path_ = (std::filesystem::temp_directory_path() /
             ("csv_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".csv"))
                .string();
    std::ofstream out(path_, std::ios::binary);
    out << contents;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::string path_;
};

// ---------------------------------------------------------------------------------------------
// Well-formed records.

TEST(CsvTest, HeaderWithTimeColumnParsesValuesExactly) {
  const IoRecord r = ParseIoCsv("t,u,y\n0,0.1,-2.5e-3\n0.1,12345.6789,1e-300\n0.2,-0,7\n", kSource);
  // Each value is the double nearest to its decimal text, as the compiler's literal is.
  EXPECT_EQ(Values(r.u), (std::vector<double>{0.1, 12345.6789, -0.0}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{-2.5e-3, 1e-300, 7.0}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 10.0);
  EXPECT_EQ(r.header, (std::vector<std::string>{"t", "u", "y"}));
  EXPECT_EQ(r.input_index, 2);
  EXPECT_EQ(r.output_index, 3);
  EXPECT_EQ(r.time_index, 1);
  EXPECT_EQ(r.delimiter, ',');
  EXPECT_EQ(r.source, kSource);
  EXPECT_EQ(r.size(), 3);
}

TEST(CsvTest, NoHeaderThreeColumnsUsesColumnsTwoAndThree) {
  const IoRecord r = ParseIoCsv("0,1,2\n1,3,4\n", kSource, Fs(1000.0));
  EXPECT_TRUE(r.header.empty());
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
  EXPECT_EQ(r.input_index, 2);
  EXPECT_EQ(r.output_index, 3);
  EXPECT_EQ(r.time_index, 0);
  EXPECT_EQ(r.sample_rate_hz, 1000.0);
}

TEST(CsvTest, NoHeaderTwoColumnsUsesColumnsOneAndTwo) {
  const IoRecord r = ParseIoCsv("1,2\n3,4\n5,6", kSource, Fs(50.0));
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3, 5}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4, 6}));
  EXPECT_EQ(r.input_index, 1);
  EXPECT_EQ(r.output_index, 2);
}

TEST(CsvTest, NoHeaderFourColumnsUsesColumnsOneAndTwo) {
  const IoRecord r = ParseIoCsv("1,2,8,9\n3,4,8,9\n", kSource, Fs(50.0));
  EXPECT_EQ(r.input_index, 1);
  EXPECT_EQ(r.output_index, 2);
}

TEST(CsvTest, HeaderWithoutUAndYNamesUsesPositions) {
  const IoRecord r = ParseIoCsv("time,force,disp\n0,1,2\n0.5,3,4\n", kSource);
  EXPECT_EQ(r.input_index, 2);
  EXPECT_EQ(r.output_index, 3);
  EXPECT_EQ(r.time_index, 1);
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 2.0);
}

TEST(CsvTest, ColumnsNamedUAndYAreFoundAnywhere) {
  const IoRecord r = ParseIoCsv("y,x,time,u\n1,2,0,4\n5,6,0.25,8\n", kSource);
  EXPECT_EQ(r.input_index, 4);
  EXPECT_EQ(r.output_index, 1);
  EXPECT_EQ(r.time_index, 3);
  EXPECT_EQ(Values(r.u), (std::vector<double>{4, 8}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{1, 5}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 4.0);
}

TEST(CsvTest, NamesAreCaseSensitive) {
  // `U`, `Y` and `T` are not `u`, `y` and `t`: positions are used, and there is no time column.
  const IoRecord r = ParseIoCsv("T,U,Y\n0,1,2\n1,3,4\n", kSource, Fs(1.0));
  EXPECT_EQ(r.input_index, 2);
  EXPECT_EQ(r.output_index, 3);
  EXPECT_EQ(
      ErrorOf("T,U,Y\n0,1,2\n1,3,4\n"),
      "f.csv: no sample rate: give 'fs_hz' HZ or a time column named t or time (or 'time_column' "
      "COL)");
}

TEST(CsvTest, ColumnsByNameAndByIndex) {
  CsvOptions options;
  options.input_column = "b";
  options.output_column = "1";
  options.time_column = "4";
  const IoRecord r = ParseIoCsv("a,b,c,clock\n1,2,3,0\n4,5,6,0.001\n", kSource, options);
  EXPECT_EQ(r.input_index, 2);
  EXPECT_EQ(r.output_index, 1);
  EXPECT_EQ(r.time_index, 4);
  EXPECT_EQ(Values(r.u), (std::vector<double>{2, 5}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{1, 4}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 1000.0);
}

TEST(CsvTest, IndicesWorkWithoutHeader) {
  CsvOptions options;
  options.input_column = "3";
  options.output_column = "1";
  options.time_column = "2";
  const IoRecord r = ParseIoCsv("10,0,30\n11,2,31\n", kSource, options);
  EXPECT_EQ(Values(r.u), (std::vector<double>{30, 31}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{10, 11}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 0.5);
}

TEST(CsvTest, QuotedAndPaddedHeaderNamesAreTrimmed) {
  const IoRecord r = ParseIoCsv(" \"t\" , \"u\",y \n0,1,2\n1,3,4\n", kSource);
  EXPECT_EQ(r.header, (std::vector<std::string>{"t", "u", "y"}));
  EXPECT_EQ(r.time_index, 1);
}

TEST(CsvTest, QuotedNumbersAndLeadingPlusAreNumbers) {
  const IoRecord r = ParseIoCsv("\"0\",\"+1.5\",+2\n1,\" 3 \",.5\n", kSource, Fs(1.0));
  EXPECT_TRUE(r.header.empty());
  EXPECT_EQ(Values(r.u), (std::vector<double>{1.5, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 0.5}));
  EXPECT_EQ(ErrorOf("1,2,3\n1,+-2,3\n", Fs(1.0)),
            "f.csv:2:3: field 2 (input) is '+-2', not a finite number (fix or remove this row)");
}

TEST(CsvTest, SemicolonDelimiter) {
  const IoRecord r = ParseIoCsv("t;u;y\n0;1.5;2\n0.5;3;4\n", kSource);
  EXPECT_EQ(r.delimiter, ';');
  EXPECT_EQ(Values(r.u), (std::vector<double>{1.5, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
}

TEST(CsvTest, TabDelimiter) {
  const IoRecord r = ParseIoCsv("t\tu\ty\n0\t1\t2\n0.5\t 3 \t4\n", kSource);
  EXPECT_EQ(r.delimiter, '\t');
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
}

TEST(CsvTest, TabWinsOverOtherDelimiters) {
  // A tab in the first line makes it the delimiter; the commas are then inside fields.
  EXPECT_EQ(ErrorOf("t\tu\ty\n0\t1,5\t2\n"),
            "f.csv:2:3: field 2 ('u') is '1,5', not a finite number (fix or remove this row; the "
            "decimal separator must be '.')");
}

TEST(CsvTest, SemicolonWinsOverComma) {
  EXPECT_EQ(ErrorOf("t;u;y\n0;1,5;2\n"),
            "f.csv:2:3: field 2 ('u') is '1,5', not a finite number (fix or remove this row; the "
            "decimal separator must be '.')");
}

TEST(CsvTest, SpaceDelimiterTakesRunsAndIgnoresLeadingAndTrailingBlanks) {
  const IoRecord r = ParseIoCsv("  t   u   y  \n   0  1 \t  2 \n0.5 3 4\n", kSource);
  EXPECT_EQ(r.delimiter, ' ');
  EXPECT_EQ(r.header, (std::vector<std::string>{"t", "u", "y"}));
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 2.0);
}

TEST(CsvTest, SpacesAroundCommaFieldsAreTrimmed) {
  const IoRecord r = ParseIoCsv("t , u , y\n 0 , 1 , 2 \n0.5,3   ,  4\n", kSource);
  EXPECT_EQ(r.header, (std::vector<std::string>{"t", "u", "y"}));
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
}

TEST(CsvTest, CommentLinesAreSkippedAnywhere) {
  const IoRecord r = ParseIoCsv(
      "# recorded 2024\n\n   # indented comment, with a ; and a \t tab\nt,u,y\n# between\n"
      "0,1,2\n#\n0.5,3,4\n# at the end\n",
      kSource);
  EXPECT_EQ(r.delimiter, ',');  // comments do not take part in the detection
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 2.0);
}

TEST(CsvTest, CrlfLineEndings) {
  const IoRecord r = ParseIoCsv("t,u,y\r\n0,1,2\r\n0.5,3,4\r\n\r\n", kSource);
  EXPECT_EQ(r.header, (std::vector<std::string>{"t", "u", "y"}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
}

TEST(CsvTest, TrailingEmptyLinesAreIgnored) {
  const IoRecord r = ParseIoCsv("t,u,y\n0,1,2\n0.5,3,4\n\n  \n\t\n# done\n\n", kSource);
  EXPECT_EQ(r.size(), 2);
}

TEST(CsvTest, LastLineWithoutNewline) {
  const IoRecord r = ParseIoCsv("t,u,y\n0,1,2\n0.5,3,4", kSource);
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
}

TEST(CsvTest, LeadingEmptyLinesAreIgnored) {
  const IoRecord r = ParseIoCsv("\n\n  \nt,u,y\n0,1,2\n0.5,3,4\n", kSource);
  EXPECT_EQ(r.size(), 2);
}

TEST(CsvTest, Utf8ByteOrderMarkIsSkipped) {
  const IoRecord r = ParseIoCsv("\xEF\xBB\xBFt,u,y\n0,1,2\n0.5,3,4\n", kSource);
  EXPECT_EQ(r.header, (std::vector<std::string>{"t", "u", "y"}));
  EXPECT_EQ(r.time_index, 1);
}

TEST(CsvTest, UnselectedColumnsAreNotParsed) {
  const IoRecord r = ParseIoCsv("t,u,note,y\n0,1,n/a,2\n0.5,3,,4\n", kSource);
  EXPECT_EQ(Values(r.u), (std::vector<double>{1, 3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{2, 4}));
}

TEST(CsvTest, UnderflowIsZeroNotAnError) {
  const IoRecord r = ParseIoCsv("1e-400,4e-320\n", kSource, Fs(1.0));
  EXPECT_EQ(r.u[0], 0.0);
  EXPECT_EQ(r.y[0], 4e-320);
}

// ---------------------------------------------------------------------------------------------
// Sample rate.

TEST(CsvTest, FsOverridesAndIgnoresTheTimeColumn) {
  // The time column is neither read nor checked (it is not uniform, and one cell is text).
  const IoRecord r = ParseIoCsv("t,u,y\n0,1,2\n7,3,4\nx,5,6\n", kSource, Fs(2500.0));
  EXPECT_EQ(r.sample_rate_hz, 2500.0);
  EXPECT_EQ(r.time_index, 0);
  EXPECT_EQ(r.size(), 3);
}

TEST(CsvTest, TimeWithinToleranceIsAccepted) {
  // Steps of 1e-4 s with jitter of 1e-11 s (1e-7 relative, below the 1e-6 tolerance).
  std::string text = "t,u,y\n";
  for (int k = 0; k < 1000; ++k) {
    const double t = k * 1e-4 + ((k % 3) - 1) * 1e-11;
    char line[80];
    std::snprintf(line, sizeof(line), "%.17g,%d,%d\n", t, k, -k);
    text += line;
  }
  const IoRecord r = ParseIoCsv(text, kSource);
  EXPECT_NEAR(r.sample_rate_hz, 1e4, 1e-6);
  EXPECT_EQ(r.size(), 1000);
}

TEST(CsvTest, NonUniformTimeNamesTheFirstBadLine) {
  EXPECT_EQ(
      ErrorOf("t,u,y\n0,1,1\n0.1,1,1\n# comment\n0.25,1,1\n0.3,1,1\n"),
      "f.csv:5:1: field 1 ('t'): time step 0.15 from the previous row differs from the median "
      "step 0.1 by 0.5 relative, more than 1e-06 (the time column must be uniform; fix it "
      "or give 'fs_hz' HZ)");
}

TEST(CsvTest, NonUniformTimeColumnPointsAtTheTimeCell) {
  CsvOptions options;
  options.time_column = "clock";
  EXPECT_EQ(ErrorOf("u ,  clock,y\n1,   0,2\n1,   1,2\n1,   2,2\n1,   3.5,2\n1,   4,2\n", options),
            "f.csv:5:6: field 2 ('clock'): time step 1.5 from the previous row differs from the "
            "median step 1 by 0.5 relative, more than 1e-06 (the time column must be uniform; fix "
            "it or give 'fs_hz' HZ)");
}

TEST(CsvTest, TimeMustIncreaseStrictly) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,1\n1,1,1\n1,1,1\n3,1,1\n"),
            "f.csv:4:1: field 1 ('t'): time 1 is not after the previous row's 1 (the time column "
            "must increase strictly)");
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,1\n1,1,1\n-5,1,1\n"),
            "f.csv:4:1: field 1 ('t'): time -5 is not after the previous row's 1 (the time "
            "column must increase strictly)");
}

TEST(CsvTest, ToleranceIsAnOption) {
  CsvOptions options;
  options.time_tolerance = 0.6;
  const IoRecord r = ParseIoCsv("t,u,y\n0,1,1\n0.1,1,1\n0.25,1,1\n0.3,1,1\n", kSource, options);
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 10.0);
}

TEST(CsvTest, OneRowWithTimeColumnHasNoSampleRate) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n"),
            "f.csv: one data row: a time column needs at least two rows to give the sample rate "
            "(add rows or give 'fs_hz' HZ)");
}

TEST(CsvTest, NoSampleRate) {
  EXPECT_EQ(
      ErrorOf("a,b\n1,2\n"),
      "f.csv: no sample rate: give 'fs_hz' HZ or a time column named t or time (or 'time_column' "
      "COL)");
  EXPECT_EQ(
      ErrorOf("0,1,2\n"),
      "f.csv: no sample rate: give 'fs_hz' HZ or a time column named t or time (or 'time_column' "
      "COL)");
}

TEST(CsvTest, InvalidOptionsThrowInvalidArgument) {
  CsvOptions both;
  both.fs_hz = 100.0;
  both.time_column = "t";
  EXPECT_EQ(both.Validate(), "both fs_hz (100) and time_column ('t') are given (give one of them)");
  EXPECT_THROW(ParseIoCsv("t,u,y\n0,1,2\n", kSource, both), std::invalid_argument);
  CsvOptions negative;
  negative.fs_hz = -1.0;
  EXPECT_EQ(negative.Validate(),
            "fs_hz is -1 (give a positive sample rate in Hz, or 0 to take it from the time "
            "column)");
  CsvOptions not_finite;
  not_finite.fs_hz = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(not_finite.Validate().empty());
  EXPECT_EQ(CsvOptions{}.Validate(), "");
}

// ---------------------------------------------------------------------------------------------
// Bad records: every message in full (line and column included).

TEST(CsvTest, EmptyFile) {
  EXPECT_EQ(ErrorOf(""), "f.csv: no data rows (the file is empty or has only comments)");
  EXPECT_EQ(ErrorOf("\n\n  \r\n"), "f.csv: no data rows (the file is empty or has only comments)");
}

TEST(CsvTest, OnlyComments) {
  EXPECT_EQ(ErrorOf("# a\n\n# b\n"),
            "f.csv: no data rows (the file is empty or has only comments)");
}

TEST(CsvTest, HeaderOnly) {
  EXPECT_EQ(ErrorOf("t,u,y\n"),
            "f.csv:1: header but no data rows (add data rows below the header)");
  EXPECT_EQ(ErrorOf("# c\nt,u,y\n\n# c\n"),
            "f.csv:2: header but no data rows (add data rows below the header)");
}

TEST(CsvTest, NonNumericCell) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1,1,abc\n"),
            "f.csv:3:7: field 3 ('y') is 'abc', not a finite number (fix or remove this row)");
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1,1,2x\n"),
            "f.csv:3:7: field 3 ('y') is '2x', not a finite number (fix or remove this row)");
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1,1 2,2\n"),
            "f.csv:3:5: field 2 ('u') is '1 2', not a finite number (fix or remove this row)");
}

TEST(CsvTest, NonNumericCellWithoutHeaderNamesTheRole) {
  EXPECT_EQ(ErrorOf("0 1 2\n1 1 y\n", Fs(1.0)),
            "f.csv:2:5: field 3 (output) is 'y', not a finite number (fix or remove this row)");
}

TEST(CsvTest, NonNumericTimeCell) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\nlater,1,2\n"),
            "f.csv:3:1: field 1 ('t') is 'later', not a finite number (fix or remove this row)");
}

TEST(CsvTest, EmptySelectedCell) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1, ,2\n"),
            "f.csv:3:6: field 2 ('u') is empty, not a finite number (fill in or remove this row)");
}

TEST(CsvTest, NanCell) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1,NaN,2\n"),
            "f.csv:3:5: field 2 ('u') is 'NaN', not a finite number (fix or remove this row)");
}

TEST(CsvTest, InfCell) {
  EXPECT_EQ(ErrorOf("t;u;y\n0;1;2\n0.1;1;-inf\n"),
            "f.csv:3:7: field 3 ('y') is '-inf', not a finite number (fix or remove this row)");
  EXPECT_EQ(ErrorOf("t;u;y\n0;1;2\n0.1;1;1e400\n"),
            "f.csv:3:7: field 3 ('y') is '1e400', not a finite number (fix or remove this row)");
}

TEST(CsvTest, ColumnCountsCharactersNotBytes) {
  // "é" is two bytes but one character.
  EXPECT_EQ(ErrorOf("t,note,u,y\n0,é,1,2\n1,é,1,zz\n"),
            "f.csv:3:7: field 4 ('y') is 'zz', not a finite number (fix or remove this row)");
}

TEST(CsvTest, ShortRow) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1,1\n"),
            "f.csv:3:6: row has 2 fields, column 3 ('y') is missing (every row needs 3 fields)");
  EXPECT_EQ(ErrorOf("t,u,y,z\n0,1,2\n"),
            "f.csv:2:6: row has 3 fields, column 4 ('z') is missing (every row needs 4 fields)");
  EXPECT_EQ(ErrorOf("1 2 3\n4\n", Fs(1.0)),
            "f.csv:2:2: row has 1 field, column 2 (input) is missing (every row needs 3 fields)");
}

TEST(CsvTest, LongRow) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n0.1,1,2,3\n"),
            "f.csv:3:9: row has 4 fields, the header has 3 (remove the extra fields or name them "
            "in the header)");
  EXPECT_EQ(ErrorOf("1 2\n3 4 5\n", Fs(1.0)),
            "f.csv:2:5: row has 3 fields, the first row has 2 (remove the extra fields)");
}

TEST(CsvTest, EmptyLineInsideTheData) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n\n0.1,1,2\n"),
            "f.csv:3: empty line inside the data (remove it, or start it with # to make it a "
            "comment)");
  EXPECT_EQ(ErrorOf("t,u,y\n  \n# c\n0,1,2\n"),
            "f.csv:2: empty line inside the data (remove it, or start it with # to make it a "
            "comment)");
}

TEST(CsvTest, UnknownColumnName) {
  CsvOptions options;
  options.output_column = "Y";
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n", options),
            "f.csv: no output column named 'Y' (available: t, u, y; names are case-sensitive, "
            "or give a 1-based index)");
  CsvOptions time;
  time.time_column = "clock";
  EXPECT_EQ(ErrorOf("0,1,2\n", time),
            "f.csv: no time column named 'clock': the file has no header (give a 1-based column "
            "index, 1 to 3)");
}

TEST(CsvTest, ColumnIndexOutOfRange) {
  CsvOptions options;
  options.input_column = "4";
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n", options),
            "f.csv: input column 4 does not exist: the file has 3 columns (give 1 to 3 or a "
            "column name)");
  options.input_column = "0";
  EXPECT_EQ(ErrorOf("0,1,2\n", options),
            "f.csv: input column 0 does not exist: the file has 3 columns (give 1 to 3)");
  options.input_column = "99999999999999999999999";
  EXPECT_EQ(ErrorOf("0,1,2\n", options),
            "f.csv: input column 99999999999999999999999 does not exist: the file has 3 columns "
            "(give 1 to 3)");
}

TEST(CsvTest, OneColumn) {
  EXPECT_EQ(ErrorOf("1\n2\n", Fs(1.0)),
            "f.csv: the file has 1 column: a record needs an input and an output column (check "
            "the delimiter)");
}

TEST(CsvTest, SameColumnTwice) {
  CsvOptions options;
  options.input_column = "y";
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,2\n", options),
            "f.csv: the input and the output are the same column 3 ('y') (choose different "
            "columns)");
  EXPECT_EQ(ErrorOf("t,y\n0,1\n"),
            "f.csv: the input and the time are the same column 1 ('t') (choose different "
            "columns, or give 'fs_hz' HZ)");
}

TEST(CsvTest, DuplicateHeaderName) {
  EXPECT_EQ(ErrorOf("t,u,u,y\n0,1,2,3\n"),
            "f.csv: the header names two columns 'u' (2 and 3); rename one or choose the column "
            "by its 1-based index");
}

TEST(CsvTest, NulByte) {
  EXPECT_EQ(ErrorOf(std::string("t,u,y\n0,1,2\n0.1,\0,2\n", 20)),
            "f.csv:3:5: NUL byte: this is a binary file, not CSV text (give a text file of "
            "numbers)");
}

TEST(CsvTest, JunkInTheFirstLine) {
  EXPECT_EQ(ErrorOf("t,\xFF,y\n0,1,2\n"),
            "f.csv:1:3: byte \\xff is not UTF-8 text: this does not look like a CSV file (save it "
            "as UTF-8 text)");
  EXPECT_EQ(ErrorOf("t,\x01,y\n0,1,2\n"),
            "f.csv:1:3: control character \\x01: this does not look like a CSV text file (give a "
            "text file of numbers)");
  EXPECT_EQ(ErrorOf("t,u,y\r0,1,2\r"),
            "f.csv:1:6: carriage return inside a line: lines must end with LF or CRLF (convert "
            "the line endings)");
}

TEST(CsvTest, JunkInACellIsQuotedPrintably) {
  EXPECT_EQ(ErrorOf("t,u,y\n0,1,\x02\xC3\x28"
                    "abcdefghijklmnopqrstuvwxyzabcdefghijklmnopqrstuvwxyz\n"),
            "f.csv:2:5: field 3 ('y') is '\\x02\\xc3(abcdefghijklmnopqrstuvwxyzabcdefghijk...', "
            "not a finite number (fix or remove this row)");
}

TEST(CsvTest, RandomBinaryBytes) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(byte(rng));
  EXPECT_THROW(ParseIoCsv(junk, kSource), InputError);
  EXPECT_THROW(ParseIoCsv(junk, kSource, Fs(1.0)), InputError);
  for (char& c : junk) {
    if (c == '\0') c = 'x';
  }
  EXPECT_THROW(ParseIoCsv(junk, kSource), InputError);
  EXPECT_THROW(ParseIoCsv("t,u,y\n0,1,2\n" + junk, kSource), InputError);
}

// Random text built from the characters that matter to the parser: only InputError may come out
// (run under ASan/UBSan, this also checks that no input reads out of bounds).
TEST(CsvTest, RandomTextNeverCrashes) {
  const std::string alphabet = "0123456789.-+eE,;\t \n\r#\"nainfxy\xC3\xA9\xFF";
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1);
  std::uniform_int_distribution<int> length(0, 200);
  int parsed = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::string text(static_cast<std::size_t>(length(rng)), ' ');
    for (char& c : text) c = alphabet[pick(rng)];
    if (trial % 2 == 0) text = "t,u,y\n0,1,2\n" + text;
    try {
      const IoRecord r = ParseIoCsv(text, kSource, trial % 3 == 0 ? Fs(1.0) : CsvOptions{});
      ASSERT_EQ(r.u.size(), r.y.size());
      ASSERT_GT(r.size(), 0);
      ++parsed;
    } catch (const InputError& e) {
      ASSERT_EQ(e.file(), kSource);
      ASSERT_GE(e.line(), 0);
      ASSERT_GE(e.column(), 0);
    }
  }
  EXPECT_GT(parsed, 0);
}

// ---------------------------------------------------------------------------------------------
// Files.

TEST(CsvTest, ReadsAFile) {
  const TempFile file("# a record\r\nt,u,y\r\n0,0.1,0.2\r\n0.001,0.3,0.4\r\n");
  const IoRecord r = ReadIoCsv(file.path());
  EXPECT_EQ(Values(r.u), (std::vector<double>{0.1, 0.3}));
  EXPECT_EQ(Values(r.y), (std::vector<double>{0.2, 0.4}));
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 1000.0);
  EXPECT_EQ(r.source, file.path());
}

TEST(CsvTest, FileErrorsNameTheFile) {
  const TempFile file("t,u,y\n0,1,2\n1,1,oops\n");
  try {
    ReadIoCsv(file.path());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.path());
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), 5);
    EXPECT_EQ(std::string(e.what()),
              file.path() +
                  ":3:5: field 3 ('y') is 'oops', not a finite number (fix or remove this row)");
  }
}

TEST(CsvTest, MissingFile) {
  const std::string path = "/nonexistent-folder/record.csv";
  try {
    ReadIoCsv(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.column(), 0);
    EXPECT_EQ(std::string(e.what()),
              path + ": cannot read file: No such file or directory (check the path)");
  }
}

}  // namespace
}  // namespace csv_test
}  // namespace sysid

// The CSV reader's path for large files (issue 15, loose end of item 8; csv.cc, LargeFileMap):
// above 64 MB a file is mapped and the pages each pass has left behind are released every 16 MB.
// Generating such a file would take too long under the sanitizers, so the thresholds are lowered
// here (internal/csv_large_file.h) to run the same code on a 0.6 MB file, with pages released
// every 8 kB: hundreds of releases, rows straddling every page boundary. The reference is the
// in-memory parser (ParseIoCsv) on the same bytes, and the numbers the text was written from:
// the two paths must give the same samples bit for bit, and the same error, line and column, for
// a bad cell or a non-uniform time step found after the pages before it were released.
namespace sysid {
namespace csv_test {
namespace large_file {
namespace {

constexpr long kRows = 20000;
constexpr double kFs = 1000.0;

double U(long k) {
  return std::sin(0.01 * static_cast<double>(k)) + 1e-3 * static_cast<double>(k % 7);
}
double Y(long k) { return 0.5 * std::cos(0.003 * static_cast<double>(k)) - 2.0; }

// "t,u,y" and kRows rows written with 17 significant digits (exact round trips); `bad_row`
// (0-based, -1: none) gets `bad_cell` as its u.
std::string Text(long bad_row = -1, const std::string& bad_cell = "") {
  std::string s = "t,u,y\n";
  char buf[96];
  for (long k = 0; k < kRows; ++k) {
    const std::string u = k == bad_row ? bad_cell : [&] {
      std::snprintf(buf, sizeof buf, "%.17g", U(k));
      return std::string(buf);
    }();
    std::snprintf(buf, sizeof buf, "%.17g,", static_cast<double>(k) / kFs);
    s += buf + u;
    std::snprintf(buf, sizeof buf, ",%.17g\n", Y(k));
    s += buf;
  }
  return s;
}

std::string Write(const flapkit_test::TempDir& dir, const std::string& text) {
  const std::string path = dir.File("large.csv");
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

const internal::CsvLargeFile kLowered{4096, 8192};

TEST(CsvLargeFileTest, MappedPathReadsTheSamplesOfTheInMemoryPath) {
  const flapkit_test::TempDir dir;
  const std::string text = Text();
  ASSERT_GT(text.size(), 100 * std::size_t{8192});  // many releases
  const std::string path = Write(dir, text);
  bool mapped = false;
  const IoRecord large = internal::ReadIoCsv(path, {}, kLowered, &mapped);
  EXPECT_TRUE(mapped);
  const IoRecord memory = ParseIoCsv(text, path);
  ASSERT_EQ(large.size(), kRows);
  EXPECT_EQ(large.u, memory.u);
  EXPECT_EQ(large.y, memory.y);
  EXPECT_EQ(large.sample_rate_hz, memory.sample_rate_hz);
  EXPECT_EQ(large.header, memory.header);
  // Against the numbers written (printed with 17 digits: exact).
  for (long k = 0; k < kRows; k += 997) {
    EXPECT_EQ(large.u(k), U(k)) << k;
    EXPECT_EQ(large.y(k), Y(k)) << k;
  }
  EXPECT_NEAR(large.sample_rate_hz, kFs, 1e-9 * kFs);
  // The default threshold (64 MB) keeps this file on the in-memory path.
  const IoRecord normal = internal::ReadIoCsv(path, {}, internal::CsvLargeFile(), &mapped);
  EXPECT_FALSE(mapped);
  EXPECT_EQ(normal.u, large.u);
}

TEST(CsvLargeFileTest, ErrorsAfterReleasedPagesNameTheSameLineAndColumn) {
  const flapkit_test::TempDir dir;
  // Row 15000 is on line 15002 (the header is line 1); its u starts after "15.000000000000002,"
  // or similar, so the column is taken from the in-memory path and checked to be > 1.
  const long row = 15000;
  const std::string text = Text(row, "1.5x");
  const std::string path = Write(dir, text);
  const std::string memory = flapkit_test::InputErrorOf([&] { ParseIoCsv(text, path); });
  const std::string large =
      flapkit_test::InputErrorOf([&] { internal::ReadIoCsv(path, {}, kLowered); });
  EXPECT_EQ(large, memory);
  EXPECT_NE(large.find(path + ":" + std::to_string(row + 2) + ":"), std::string::npos) << large;
  EXPECT_NE(large.find("1.5x"), std::string::npos) << large;

  // A time step that breaks the uniform grid late in the file.
  std::string jump = Text();
  const std::string at = "\n" + [] {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g,", 18000.0 / kFs);
    return std::string(buf);
  }();
  const std::size_t pos = jump.find(at);
  ASSERT_NE(pos, std::string::npos);
  jump.replace(pos, at.size(), "\n18.5,");
  const std::string path2 = Write(dir, jump);
  const std::string m2 = flapkit_test::InputErrorOf([&] { ParseIoCsv(jump, path2); });
  const std::string l2 =
      flapkit_test::InputErrorOf([&] { internal::ReadIoCsv(path2, {}, kLowered); });
  EXPECT_EQ(l2, m2);
  EXPECT_NE(l2.find(path2 + ":18002"), std::string::npos) << l2;
}

}  // namespace
}  // namespace large_file
}  // namespace csv_test
}  // namespace sysid

// The reader's scanning kernels (issue 15, item 8; internal/csv_scan.h) against independent
// references: ParsePlainDecimal against std::from_chars (correctly rounded, libstdc++), bit for
// bit and end pointer for end pointer, on generated decimals of every length around the 8-byte
// steps, with every kind of character after them; CountLines against std::count. Then the
// reader itself: rows that take the fast walk and rows that the general ParseRow parses (blanks,
// quotes, '+', long numbers, CRLF, no final line break) against from_chars on each cell's text.
namespace sysid {
namespace csv_test {
namespace scan {
namespace {

std::uint64_t Bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

std::string G17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Checks ParsePlainDecimal (and the terminated form, on the same text with a '\n' appended)
// against from_chars on `number` followed by `tail`; returns whether the fast path took it.
bool AgreesWithFromChars(const std::string& number, const std::string& tail) {
  const std::string text = number + tail;
  const char* begin = text.data();
  const char* end = begin + text.size();
  double fast = -12345.0;
  const char* fast_end = internal::ParsePlainDecimal(begin, end, &fast);
  const std::string terminated = text + "\n";
  double fast_t = -12345.0;
  const char* fast_t_end = internal::ParsePlainDecimalTerminated(
      terminated.data(), terminated.data() + terminated.size(), &fast_t);
  // Both forms accept the same text, with the same value and end.
  EXPECT_EQ(fast_end == nullptr, fast_t_end == nullptr) << "'" << text << "'";
  if (fast_end == nullptr || fast_t_end == nullptr) {
    EXPECT_EQ(fast, -12345.0) << "'" << text << "': value changed though refused";
    return false;
  }
  EXPECT_EQ(fast_t_end - terminated.data(), fast_end - begin) << "'" << text << "'";
  EXPECT_EQ(Bits(fast_t), Bits(fast)) << "'" << text << "'";
  double reference = 0.0;
  const auto r = std::from_chars(begin, end, reference, std::chars_format::general);
  EXPECT_EQ(r.ec, std::errc()) << "'" << text << "': from_chars refused what the fast path took";
  EXPECT_EQ(r.ptr - begin, fast_end - begin) << "'" << text << "'";
  EXPECT_EQ(Bits(fast), Bits(reference))
      << "'" << text << "': " << G17(fast) << " vs from_chars " << G17(reference);
  return true;
}

// What can follow a number: the first nine end it, the rest continue it or make it refused
// ("1.5e" is 1.5 for from_chars, left to it: an 'e' without exponent digits).
// The long one leaves 8 bytes to load after any digit (the 8-byte steps' other branch).
const char* const kTails[] = {"",  ",", "\n", "\r\n", ";",  "\t", " ", ",1.5,2\n", ",0.125,7,8,9\n",
                              "x", "-", ".",  "e",    "E+", "5"};
constexpr std::size_t kEndingTails = 9;

TEST(CsvScanTest, PlainDecimalsAreFromCharsBitForBit) {
  // The forms a logger writes are taken by the fast path (so that this test checks it).
  for (const char* number :
       {"0", "-0", "12", "0.0003428639236", "-0.4781800192", "1.5e-3", "-2.5E+7", "19.9999", ".5",
        "5.", "1.e5", "9007199254740992", "0.1234567890123456", "0.000000000000000001", "1e22",
        "1e-22", "-0.0", "123456789e20"}) {
    for (std::size_t t = 0; t < std::size(kTails); ++t) {
      const bool taken = AgreesWithFromChars(number, kTails[t]);
      if (t < kEndingTails) {
        EXPECT_TRUE(taken) << "'" << number << kTails[t] << "' refused";
      }
    }
  }
  // Left to from_chars: more than 19 digits, m > 2^53, |exponent| > 22, a '+', no digits,
  // inf/nan, an 'e' without exponent digits, six exponent digits.
  for (const char* number :
       {"12345678901234567890", "9007199254740993", "1e23", "1e-23", "123456789e30", "+1", "-", ".",
        "-.", "e5", "inf", "-nan", "1e", "1e+", "2E-", "1e000001", "0.00000000000000000001"}) {
    double v = -12345.0;
    const std::string text = number;
    EXPECT_EQ(internal::ParsePlainDecimal(text.data(), text.data() + text.size(), &v), nullptr)
        << number;
    for (const char* tail : kTails) AgreesWithFromChars(number, tail);
  }
  // Random decimals: 0..21 integer digits, 0..21 fraction digits (every count around the 8-digit
  // steps), an exponent of 0..3 digits; random digits, so the last bits (and ties) vary.
  std::mt19937_64 rng(20260415);
  auto digits = [&](int n) {
    std::string d;
    for (int k = 0; k < n; ++k) d += static_cast<char>('0' + rng() % 10);
    return d;
  };
  long taken = 0, tried = 0;
  for (int int_digits = 0; int_digits <= 21; ++int_digits) {
    for (int frac_digits = 0; frac_digits <= 21; ++frac_digits) {
      for (int k = 0; k < 12; ++k) {
        std::string number = (rng() % 3 == 0 ? "-" : "") + digits(int_digits);
        if (frac_digits > 0 || rng() % 4 == 0) number += "." + digits(frac_digits);
        if (rng() % 3 == 0) {
          number += (rng() % 2 == 0 ? "e" : "E");
          const int sign = static_cast<int>(rng() % 3);
          number += sign == 0 ? "" : (sign == 1 ? "-" : "+");
          number += digits(1 + static_cast<int>(rng() % 3));
        }
        ++tried;
        taken += AgreesWithFromChars(number, kTails[rng() % std::size(kTails)]);
      }
    }
  }
  EXPECT_GT(taken, tried / 5) << "the fast path took " << taken << " of " << tried;
}

TEST(CsvScanTest, CountLinesIsStdCount) {
  // Lengths around the 16-byte steps and past 255 steps (4,080 bytes), line breaks from none
  // to every byte (each byte lane then counts to 255 in one run), NUL bytes anywhere.
  std::mt19937_64 rng(7);
  for (const std::size_t size :
       {std::size_t{0}, std::size_t{1}, std::size_t{15}, std::size_t{16}, std::size_t{17},
        std::size_t{31}, std::size_t{4079}, std::size_t{4080}, std::size_t{4081}, std::size_t{8191},
        std::size_t{65537}}) {
    for (const int density : {0, 1, 4, 16, 100}) {
      for (const bool with_nul : {false, true}) {
        std::string text(size, 'a');
        for (char& c : text) {
          if (density == 100 || (density > 0 && static_cast<int>(rng() % 100) < density)) {
            c = '\n';
          }
        }
        if (with_nul && size > 0) text[rng() % size] = '\0';
        // Every start offset 0..3, so the 16-byte loads are not aligned alike.
        for (std::size_t offset = 0; offset < std::min<std::size_t>(4, size + 1); ++offset) {
          bool nul = !with_nul;
          const long n = internal::CountLines(text.data() + offset, text.data() + size, &nul);
          EXPECT_EQ(n, std::count(text.begin() + static_cast<long>(offset), text.end(), '\n'))
              << size << " " << density << " " << offset;
          EXPECT_EQ(nul, std::find(text.begin() + static_cast<long>(offset), text.end(), '\0') !=
                             text.end())
              << size << " " << density << " " << offset;
        }
      }
    }
  }
}

// Rows for the fast walk and for ParseRow, mixed; the reference for each value is from_chars (or
// strtod for the '+' and the quoted forms' inner text) on the cell's own text.
TEST(CsvScanTest, FastAndGeneralRowsGiveTheValuesOfTheirCells) {
  const std::vector<std::pair<std::string, std::string>> cells = {
      {"0.0003428639236", "0.0003428639236"},
      {"-0.4781800192", "-0.4781800192"},
      {" 1.25 ", "1.25"},                                    // blanks: ParseRow
      {"\"2.5\"", "2.5"},                                    // quoted: ParseRow
      {"+3.75", "3.75"},                                     // '+': ParseRow
      {"0.30000000000000004441", "0.30000000000000004441"},  // 20 digits: from_chars
      {"1e-300", "1e-300"},  // exponent out of the fast range: from_chars
      {"123456789012", "123456789012"},
      {"-7", "-7"}};
  std::mt19937_64 rng(99);
  for (const char* eol : {"\n", "\r\n"}) {
    for (const bool final_break : {true, false}) {
      std::string text = "t,u,y" + std::string(eol);
      std::vector<double> u, y;
      const long rows = 997;  // not a multiple of anything the reader steps by
      for (long k = 0; k < rows; ++k) {
        const auto& cu = cells[rng() % cells.size()];
        const auto& cy = cells[rng() % cells.size()];
        if (k % 101 == 50) text += "# a comment line" + std::string(eol);
        text += std::to_string(k) + "," + cu.first + "," + cy.first;
        if (k + 1 < rows || final_break) text += eol;
        double v = 0.0;
        std::from_chars(cu.second.data(), cu.second.data() + cu.second.size(), v);
        u.push_back(v);
        std::from_chars(cy.second.data(), cy.second.data() + cy.second.size(), v);
        y.push_back(v);
      }
      const IoRecord r = ParseIoCsv(text, kSource);
      ASSERT_EQ(r.size(), rows);
      for (long k = 0; k < rows; ++k) {
        ASSERT_EQ(Bits(r.u(k)), Bits(u[static_cast<std::size_t>(k)])) << "row " << k;
        ASSERT_EQ(Bits(r.y(k)), Bits(y[static_cast<std::size_t>(k)])) << "row " << k;
      }
      EXPECT_EQ(r.sample_rate_hz, 1.0);
    }
  }
}

// A bad cell after many fast rows, in every column and at the last line without a line break:
// the message of the general path, with the line and the character column.
TEST(CsvScanTest, ErrorsAfterFastRowsNameTheLineAndColumn) {
  std::string text = "t,u,y\n";
  for (int k = 0; k < 300; ++k) text += std::to_string(k) + ",0.5,-0.25\n";
  EXPECT_EQ(ErrorOf(text + "300,0.5,1.5x\n"),
            "f.csv:302:9: field 3 ('y') is '1.5x', not a finite number (fix or remove this row)");
  EXPECT_EQ(ErrorOf(text + "300,,1"),
            "f.csv:302:5: field 2 ('u') is empty, not a finite number (fill in or remove this "
            "row)");
  EXPECT_EQ(ErrorOf(text + "300,1,2,3\n"),
            "f.csv:302:9: row has 4 fields, the header has 3 (remove the extra fields or name "
            "them in the header)");
  EXPECT_EQ(ErrorOf(text + "300,1\n"),
            "f.csv:302:6: row has 2 fields, column 3 ('y') is missing (every row needs 3 fields)");
  // A trailing delimiter (an empty last field) is accepted there too.
  EXPECT_EQ(ParseIoCsv(text + "300,1,2,\n", kSource).size(), 301);
  EXPECT_EQ(ParseIoCsv(text + "300,1,2,", kSource).y(300), 2.0);
  // A NUL byte in an unselected column, after the fast rows.
  CsvOptions options = Fs(10.0);
  options.input_column = "u";
  options.output_column = "y";
  EXPECT_EQ(ErrorOf(text + "30" + std::string(1, '\0') + ",1,2\n", options),
            "f.csv:302:3: NUL byte: this is a binary file, not CSV text (give a text file of "
            "numbers)");
}

}  // namespace
}  // namespace scan
}  // namespace csv_test
}  // namespace sysid
