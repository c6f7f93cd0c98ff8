// Tests of the register-blocked lagged dot products (libsysid/src/internal/lagged_products.h)
// and of the Hankel Gram matrix built on them (internal/hankel_gram.h).
#include "internal/lagged_products.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "internal/hankel_gram.h"
#include "util/test_util.h"

namespace sysid {
namespace lagged_products_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::WhiteNoise;
using internal::LaggedProducts;
using internal::SimdVariant;

constexpr double kU = 0x1p-53;  // unit roundoff of double
// Unit roundoff of the reference's long double (64-bit significand on x86; 2^-53 where long
// double is double, which only loosens the bound below).
const double kULong = 0.5L * std::numeric_limits<long double>::epsilon();

double Gamma(double m) { return m * kU / (1 - m * kU); }

// The reference: sum_k x[k] y[k + b] accumulated in long double, with the magnitude
// sum_k |x[k] y[k + b]| the error bounds are relative to.
struct Reference {
  std::vector<long double> sum;
  std::vector<double> magnitude;
};
Reference Direct(const double* x, const double* y, long len, int lags) {
  Reference r{std::vector<long double>(static_cast<size_t>(lags), 0.0L),
              std::vector<double>(static_cast<size_t>(lags), 0.0)};
  for (int b = 0; b < lags; ++b) {
    for (long k = 0; k < len; ++k) {
      r.sum[static_cast<size_t>(b)] += static_cast<long double>(x[k]) * y[k + b];
      r.magnitude[static_cast<size_t>(b)] += std::abs(x[k] * y[k + b]);
    }
  }
  return r;
}

// a * b rounded to double: never fused with a following addition into an FMA (which the
// compilers would do under -march=native, FLAPKIT_NATIVE), as in the kernels.
double Mul(double a, double b) {
  volatile double p = a * b;
  return p;
}

// The summation order lagged_products.h documents, written out plainly: four partial sums per
// lag over k = j mod 4 in increasing k, then out += (s0 + s2) + (s1 + s3).
void DocumentedOrder(const double* x, const double* y, long len, int lags, double* out) {
  for (int b = 0; b < lags; ++b) {
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    for (long k = 0; k < len; ++k) s[k % 4] += Mul(x[k], y[k + b]);
    out[b] += (s[0] + s[2]) + (s[1] + s[3]);
  }
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Lag counts and lengths that are not multiples of the blocks (4 and 8 lags, 4 samples), with
// the edge cases 0 and 1.
const int kLags[] = {0, 1, 3, 4, 7, 8, 13, 25, 120};
const long kLens[] = {0, 1, 3, 4, 5, 4099};

// Error bound (derived in lagged_products.h after [Higham2002] 3.1): each product reaches out[b]
// through at most m = ceil(len / 4) + 3 roundings (the product, ceil(len / 4) - 1 additions in
// its partial sum, counted as ceil(len / 4), two in the reduction) and the final addition to
// out[b], so |computed - exact| <= gamma_{m+1} sum |p| + u |exact|; the long double reference
// is within (len + 1) u_ld sum |p| of the exact sum. Relative to sum |p|, for len = 4099:
// (1025 + 4) u = 1.1e-13. A missed, doubled or misplaced product errs by about sum|p| / len
// (2e-4 of it here), a billion times more.
TEST(LaggedProductsTest, MatchesALongDoubleSumWithinTheDerivedBound) {
  const long len = 4099;
  const int lags = 13;
  const Eigen::VectorXd x = WhiteNoise(len + lags, 1.0, 31), y = WhiteNoise(len + lags, 2.0, 32);
  const Reference ref = Direct(x.data(), y.data(), len, lags);
  std::vector<double> out(static_cast<size_t>(lags), 0.0);
  LaggedProducts(x.data(), y.data(), len, lags, out.data());
  const double m = std::ceil(len / 4.0) + 3;
  for (int b = 0; b < lags; ++b) {
    const size_t i = static_cast<size_t>(b);
    const double bound = Gamma(m + 1) * ref.magnitude[i] +
                         kU * std::abs(static_cast<double>(ref.sum[i])) +
                         (len + 1) * kULong * ref.magnitude[i];
    EXPECT_LE(std::abs(static_cast<long double>(out[i]) - ref.sum[i]), bound) << "lag " << b;
  }
}

// out is accumulated into (the Hankel Gram adds block after block): an out of 1 + the sum.
TEST(LaggedProductsTest, AddsToTheOutput) {
  const Eigen::VectorXd x = WhiteNoise(64, 1.0, 33);
  std::vector<double> out(5, 1.0), want(5, 1.0);
  LaggedProducts(x.data(), x.data(), 60, 5, out.data());
  DocumentedOrder(x.data(), x.data(), 60, 5, want.data());
  for (size_t b = 0; b < 5; ++b) EXPECT_TRUE(SameBits(out[b], want[b])) << "lag " << b;
}

// Both variants follow the documented order exactly: equal bit for bit to it and so to each
// other (the AVX2 one only where the CPU has AVX2; this machine's has).
TEST(LaggedProductsTest, VariantsFollowTheDocumentedOrderBitForBit) {
  const Eigen::VectorXd x = WhiteNoise(4099 + 120, 1.0, 34), y = WhiteNoise(4099 + 120, 3.0, 35);
  for (const int lags : kLags) {
    for (const long len : kLens) {
      std::vector<double> want(static_cast<size_t>(lags), 0.25), sse2 = want, avx2 = want;
      DocumentedOrder(x.data(), y.data(), len, lags, want.data());
      LaggedProducts(SimdVariant::kSse2, x.data(), y.data(), len, lags, sse2.data());
      if (internal::CpuHasAvx2()) {
        LaggedProducts(SimdVariant::kAvx2, x.data(), y.data(), len, lags, avx2.data());
      }
      for (size_t b = 0; b < want.size(); ++b) {
        EXPECT_TRUE(SameBits(sse2[b], want[b])) << lags << " lags, len " << len << ", lag " << b;
        if (internal::CpuHasAvx2()) {
          EXPECT_TRUE(SameBits(avx2[b], want[b])) << lags << " lags, len " << len << ", lag " << b;
        }
      }
    }
  }
}

TEST(LaggedProductsTest, TheAvx2VariantIsRefusedWithoutAvx2) {
  if (internal::CpuHasAvx2()) GTEST_SKIP() << "the CPU has AVX2";
  double x = 1, out = 0;
  EXPECT_EQ(flapkit_test::InvalidArgumentOf(
                [&] { LaggedProducts(SimdVariant::kAvx2, &x, &x, 1, 1, &out); }),
            "LaggedProducts: the AVX2 variant needs a CPU with AVX2 (use kSse2)");
}

// The Hankel Gram G(a, b) = sum_{k < cols} x(a + k) y(b + k) against the long double sums of its
// definition, symmetric and not, on 5,000 samples (three of HankelGram's 2,048-sample blocks,
// the last one partial) and 13 rows (not a multiple of the kernel's 4 or 8 lags).
// Bound: the first row and column are the kernel's sums block by block, plus one addition per
// block: gamma_{m} sum |p| with m = ceil(2048 / 4) + 4 + blocks. Every other entry follows by
// the recursion G(a+1, b+1) = (G(a, b) - x(a) y(b)) + x(a+cols) y(b+cols), whose four roundings
// per step are each at most u T, T = ||x|| ||y|| (Cauchy-Schwarz bounds every |G| and product),
// so after at most rows - 1 steps: |error| <= (gamma_m + 4 (rows - 1) (1 + 2 gamma_m) u) T,
// about 570 u T = 6e-14 T (T = 1e4 here; an entry is a few times 1e2 off the diagonal).
TEST(HankelGramTest, MatchesLongDoubleSumsWithinTheDerivedBound) {
  const long N = 5000;
  const int rows = 13;
  const long cols = N - rows + 1;
  const Eigen::VectorXd x = WhiteNoise(N, 1.0, 41), y = WhiteNoise(N, 2.0, 42);
  for (const bool symmetric : {true, false}) {
    const Eigen::VectorXd& yy = symmetric ? x : y;
    const Eigen::MatrixXd G = internal::HankelGram(x, yy, rows, cols, symmetric);
    ASSERT_EQ(G.rows(), rows);
    ASSERT_EQ(G.cols(), rows);
    const double blocks = std::ceil(cols / 2048.0);
    const double gm = Gamma(std::ceil(2048 / 4.0) + 4 + blocks);
    const double T = x.norm() * yy.norm();
    const double recursion_bound =
        (gm + 4.0 * (rows - 1) * (1 + 2 * gm) * kU) * T + (cols + 1) * kULong * T;
    for (int a = 0; a < rows; ++a) {
      for (int b = 0; b < rows; ++b) {
        const Reference ref = Direct(x.data() + a, yy.data() + b, cols, 1);
        const double err = static_cast<double>(std::abs(G(a, b) - ref.sum[0]));
        EXPECT_LE(err, recursion_bound) << "G(" << a << ", " << b << ")";
        if (a == 0 || b == 0) {  // the kernel's own sums: the tighter bound
          EXPECT_LE(err, gm * ref.magnitude[0] + (cols + 1) * kULong * ref.magnitude[0])
              << "G(" << a << ", " << b << ")";
        }
      }
    }
    if (symmetric) {
      EXPECT_EQ(G, G.transpose());
    }
  }
}

}  // namespace
}  // namespace lagged_products_test
}  // namespace sysid
