// Tests of the Matrix Market reader and writer (sysid/matrix_market.h) against matrices and
// files written out by hand here from the format's definition (NIST IR 5935: coordinate and
// array forms, real/integer/pattern fields, general/symmetric/skew-symmetric storage), and of
// its errors (file, line, column and the fix).
#include "sysid/matrix_market.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <string>

#include "sysid/error.h"
#include "util/test_util.h"

namespace sysid {
namespace matrix_market_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Eigen::MatrixXd;

TEST(SparseMatrixMarket, RoundTripKeepsEveryBit) {
  flapkit_test::TempDir dir;
  SparseMatrixD m(3, 4);
  m.insert(0, 0) = 1.0 / 3.0;
  m.insert(2, 1) = -1e-300;
  m.insert(1, 3) = 6.02214076e23;
  m.makeCompressed();
  WriteMatrixMarket(m, dir.File("m.mtx"));
  const SparseMatrixD r = ReadMatrixMarket(dir.File("m.mtx"));
  ASSERT_EQ(r.rows(), 3);
  ASSERT_EQ(r.cols(), 4);
  EXPECT_EQ(r.nonZeros(), 3);
  EXPECT_EQ(MatrixXd(r), MatrixXd(m));  // exact: %.17g round trip
}

TEST(SparseMatrixMarket, ReadsEveryFormatFieldAndSymmetry) {
  flapkit_test::TempDir dir;
  auto read = [&](const std::string& text) {
    flapkit_test::WriteText(dir.File("x.mtx"), text);
    return MatrixXd(ReadMatrixMarket(dir.File("x.mtx")));
  };
  MatrixXd want(2, 2);
  // coordinate general with a duplicate (summed), comments and a blank line.
  want << 3, 0, -1, 4;
  EXPECT_EQ(read("%%MatrixMarket matrix coordinate real general\n% c\n\n2 2 4\n1 1 1\n"
                 "2 1 -1\n1 1 2\n2 2 4e0\n"),
            want);
  // symmetric lower triangle.
  want << 2, 5, 5, 1;
  EXPECT_EQ(read("%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 2\n2 1 5\n2 2 1\n"),
            want);
  // skew-symmetric.
  want << 0, -7, 7, 0;
  EXPECT_EQ(read("%%MatrixMarket matrix coordinate integer skew-symmetric\n2 2 1\n2 1 7\n"), want);
  // pattern.
  want << 1, 0, 0, 1;
  EXPECT_EQ(read("%%MATRIXMARKET Matrix Coordinate Pattern General\n2 2 2\n1 1\n2 2\n"), want);
  // array general (column-major) and array symmetric (lower triangle by columns).
  want << 1, 3, 2, 4;
  EXPECT_EQ(read("%%MatrixMarket matrix array real general\n2 2\n1\n2\n3\n4\n"), want);
  want << 1, 2, 2, 3;
  EXPECT_EQ(read("%%MatrixMarket matrix array real symmetric\n2 2\n1\n2\n3\n"), want);
  want << 0, -2, 2, 0;
  EXPECT_EQ(read("%%MatrixMarket matrix array real skew-symmetric\n2 2\n2\n"), want);
}

TEST(SparseMatrixMarket, BadInputNamesFileLineAndFix) {
  flapkit_test::TempDir dir;
  const std::string f = dir.File("bad.mtx");
  auto err = [&](const std::string& text) {
    flapkit_test::WriteText(f, text);
    return flapkit_test::InputErrorOf([&] { ReadMatrixMarket(f); });
  };
  // The message for `text` contains `needle`.
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    const std::string e = err(text);
    EXPECT_NE(e.find(needle), std::string::npos) << e;
  };
  EXPECT_NE(flapkit_test::InputErrorOf([&] {
              ReadMatrixMarket(dir.File("missing.mtx"));
            }).find("missing.mtx"),
            std::string::npos);
  expect_error("%%MatrixMerket matrix coordinate real general\n1 1 1\n1 1 1\n",
               f + ":1:1: not a Matrix Market file");
  const std::string e = err("%%MatrixMarket matrix coordinate complex general\n1 1 1\n1 1 1 0\n");
  EXPECT_NE(e.find(f + ":1:"), std::string::npos) << e;
  EXPECT_NE(e.find("complex"), std::string::npos) << e;
  expect_error("%%MatrixMarket matrix coordinate real general\n% c\n2 x 1\n1 1 1\n",
               f + ":3:3: bad size line");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2\n", f + ":2:1: bad size line");
  // Malformed entry: file, line and column.
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 1.5\n2 2 1.5x\n",
               f + ":4:5: value '1.5x' is not a finite number");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 nan\n",
               f + ":3:5: value 'nan' is not a finite number");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1\n",
               f + ":3:1: malformed entry");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 3 1\n",
               f + ":3:3: column index 3 is out of range 1..2");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 1\n0 1 1\n",
               f + ":3:1: row index 0 is out of range");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 1\n",
               "too few entries: found 1");
  expect_error("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 1\n2 2 1\n",
               f + ":4:1: too many entries");
  expect_error("%%MatrixMarket matrix array real general\n2 2\n1\n2\n3\n",
               "too few values: found 3");
  expect_error("%%MatrixMarket matrix coordinate real skew-symmetric\n2 2 1\n1 1 1\n",
               f + ":3:1: a skew-symmetric matrix has a zero diagonal");
}

}  // namespace
}  // namespace matrix_market_test
}  // namespace sysid
