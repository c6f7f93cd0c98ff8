// Tests of the CSV data-record reader against the contract (docs/cli.md, "Data records: CSV").
// Error messages are asserted in full: `FILE:LINE:COLUMN: what (what to do)`.
#include "sysid/csv.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "internal/csv_large_file.h"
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
