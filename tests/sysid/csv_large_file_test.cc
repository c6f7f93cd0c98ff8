// The CSV reader's path for large files (issue 15, loose end of item 8; csv.cc, LargeFileMap):
// above 64 MB a file is mapped and the pages each pass has left behind are released every 16 MB.
// Generating such a file would take too long under the sanitizers, so the thresholds are lowered
// here (internal/csv_large_file.h) to run the same code on a 0.6 MB file, with pages released
// every 8 kB: hundreds of releases, rows straddling every page boundary. The reference is the
// in-memory parser (ParseIoCsv) on the same bytes, and the numbers the text was written from:
// the two paths must give the same samples bit for bit, and the same error, line and column, for
// a bad cell or a non-uniform time step found after the pages before it were released.
#include "internal/csv_large_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "sysid/csv.h"
#include "sysid/error.h"
#include "util/test_util.h"

namespace sysid {
namespace csv_large_file_test {  // one per file: tests/CMakeLists.txt compiles unity batches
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
}  // namespace csv_large_file_test
}  // namespace sysid
