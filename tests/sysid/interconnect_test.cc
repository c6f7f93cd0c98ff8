// Tests of the interconnections (sysid/interconnect.h) by their defining frequency-response
// identities, each side evaluated independently by flapkit_test::DirectResponseAt (Gaussian
// elimination on zI - A in plain complex arithmetic, none of the library's code):
//   Series(G1, G2)(z) = G2(z) G1(z),  Parallel(G1, G2)(z) = G1(z) + G2(z),  Scale(G, k) = k G(z),
// plus the state ordering the header documents (first's states, then second's: checked by the
// Markov parameters C A^m B of the blocks) and the error for models of different sample rates.
#include "sysid/interconnect.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "util/test_util.h"

namespace flapkit_test {
namespace interconnect_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;
using sysid::StateSpace;

// A responses' relative agreement: products of two solves of conditioning up to ~1e3 near the
// Appendix plant's lightly damped poles. [measured 2e-15]
constexpr double kRelTol = 1e-12;

// FirstOrder(g, b, a, fs) (test_util.h): the first-order model (z - b)/(z - a) scaled by g, in
// the D + C / (z - a) form: D = g, C B = g (a - b); feedthrough nonzero, so every D path of the
// formulas is exercised.

std::vector<Complex> Points() {
  std::vector<Complex> z;
  for (int k = 0; k < 200; ++k) z.push_back(std::polar(1.0, M_PI * (k + 0.5) / 200));
  for (double r : {0.2, 0.95, 1.3}) z.push_back(std::polar(r, 0.7));
  return z;
}

double RelErr(Complex a, Complex b) { return std::abs(a - b) / std::max(1e-300, std::abs(b)); }

TEST(Series, ResponseIsTheProductAndStatesAreFirstsThenSeconds) {
  const StateSpace p = AppendixPlant();
  const StateSpace lead = FirstOrder(1.7, 0.8, 0.5, p.sample_rate_hz);
  for (const auto& [g1, g2] : std::vector<std::pair<StateSpace, StateSpace>>{
           {p, lead}, {lead, p}, {lead, FirstOrder(-0.4, 0.1, -0.3, p.sample_rate_hz)}}) {
    const StateSpace s = sysid::Series(g1, g2);
    ASSERT_EQ(s.order(), g1.order() + g2.order());
    EXPECT_EQ(s.sample_rate_hz, g1.sample_rate_hz);
    double worst = 0;
    for (const Complex z : Points()) {
      worst = std::max(
          worst, RelErr(DirectResponseAt(s, z), DirectResponseAt(g2, z) * DirectResponseAt(g1, z)));
    }
    EXPECT_LT(worst, kRelTol);
    EXPECT_EQ(s.D, g2.D * g1.D);
    // First's states first: the leading block is g1's A (u drives it through g1's B).
    EXPECT_EQ(s.A.topLeftCorner(g1.order(), g1.order()), g1.A);
    EXPECT_EQ(s.B.head(g1.order()), g1.B);
    EXPECT_EQ(s.A.bottomRightCorner(g2.order(), g2.order()), g2.A);
  }
}

TEST(Parallel, ResponseIsTheSum) {
  const StateSpace p = AppendixPlant();
  const StateSpace lead = FirstOrder(1.7, 0.8, 0.5, p.sample_rate_hz);
  const StateSpace s = sysid::Parallel(p, lead);
  ASSERT_EQ(s.order(), p.order() + 1);
  double worst = 0;
  for (const Complex z : Points()) {
    worst = std::max(
        worst, RelErr(DirectResponseAt(s, z), DirectResponseAt(p, z) + DirectResponseAt(lead, z)));
  }
  EXPECT_LT(worst, kRelTol);
  EXPECT_EQ(s.D, p.D + lead.D);
  // g1's states first: its Markov parameters C1 A1^m B1 are the leading block's.
  Eigen::VectorXd x = s.B.head(p.order()), x1 = p.B;
  for (int m = 0; m < 5; ++m) {
    EXPECT_EQ(s.C.head(p.order()).dot(x), p.C.dot(x1)) << m;
    x = s.A.topLeftCorner(p.order(), p.order()) * x;
    x1 = p.A * x1;
  }
}

TEST(Scale, ResponseIsKTimes) {
  const StateSpace lead = FirstOrder(1.7, 0.8, 0.5, 100.0);
  for (double k : {-2.5, 0.0, 1e-3}) {
    const StateSpace s = sysid::Scale(lead, k);
    EXPECT_EQ(s.A, lead.A);
    EXPECT_EQ(s.B, lead.B);
    for (const Complex z : Points()) {
      EXPECT_LE(std::abs(DirectResponseAt(s, z) - k * DirectResponseAt(lead, z)),
                kRelTol * std::abs(k * DirectResponseAt(lead, z)) + 1e-300)
          << k;
    }
  }
}

TEST(Series, DifferentSampleRatesAreRefusedWithTheFix) {
  const StateSpace a = FirstOrder(1.0, 0.8, 0.5, 1000.0), b = FirstOrder(1.0, 0.8, 0.5, 2000.0);
  for (const auto& call :
       {+[](const StateSpace&x, const StateSpace&y) { sysid::Series(x, y); },
        +[](const StateSpace&x, const StateSpace&y) { sysid::Parallel(x, y); }}) {
    EXPECT_EQ(InvalidArgumentOf([&] { call(a, b); }),
              "models sampled at 1000.000000 Hz and 2000.000000 Hz cannot be connected "
              "(resample one of them)");
  }
}

}  // namespace
}  // namespace interconnect_test
}  // namespace flapkit_test
