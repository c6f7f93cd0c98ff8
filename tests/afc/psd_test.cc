// Tests of the Welch PSD (afc/psd.h) against independent references:
//  - the header's definition transcribed with a plain O(L^2) DFT (DirectWelch below);
//  - Parseval's identity: the integral of the one-sided density over [0, f_s/2] is the
//    windowed mean square, A^2 / 2 for a sinusoid on a bin (exactly, derivation below) and s^2
//    for white noise of variance s^2, whose level is 2 s^2 / f_s;
//  - the CSV form written out by hand.
#include "afc/psd.h"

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
namespace psd_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

constexpr double kFs = 10000.0;

// Direct Welch estimate: the same definition as the header, with a plain O(L^2) DFT.
std::vector<double> DirectWelch(const Eigen::VectorXd& x, double fs, int L, double overlap) {
  const int hop = L - static_cast<int>(std::floor(overlap * L));
  const int segs = 1 + (static_cast<int>(x.size()) - L) / hop;
  std::vector<double> w(L), p(L / 2 + 1, 0.0);
  double w2 = 0.0;
  for (int j = 0; j < L; ++j) {
    w[j] = 0.5 - 0.5 * std::cos(2 * M_PI * j / L);
    w2 += w[j] * w[j];
  }
  for (int s = 0; s < segs; ++s) {
    double mean = 0.0;
    for (int j = 0; j < L; ++j) mean += x(s * hop + j) / L;
    for (int m = 0; m <= L / 2; ++m) {
      std::complex<double> X = 0.0;
      for (int j = 0; j < L; ++j) {
        X += (x(s * hop + j) - mean) * w[j] * std::polar(1.0, -2 * M_PI * m * j / L);
      }
      const double c = (m == 0 || 2 * m == L) ? 1.0 : 2.0;
      p[m] += c * std::norm(X) / (fs * w2 * segs);
    }
  }
  return p;
}

TEST(WelchPsd, MatchesDirectDefinition) {
  const Eigen::VectorXd x = WhiteNoise(100, 1.0, 3) + Eigen::VectorXd::LinSpaced(100, 0.0, 2.0);
  for (const auto& [L, overlap] :
       std::vector<std::pair<int, double>>{{16, 0.5}, {15, 0.3}, {100, 0.0}}) {
    const afc::Psd psd = afc::WelchPsd(x, 50.0, L, overlap);
    const std::vector<double> ref = DirectWelch(x, 50.0, L, overlap);
    ASSERT_EQ(psd.density.size(), ref.size());
    for (size_t m = 0; m < ref.size(); ++m) {
      EXPECT_NEAR(psd.density[m], ref[m], 1e-12 * *std::max_element(ref.begin(), ref.end()));
      EXPECT_DOUBLE_EQ(psd.hz[m], 50.0 * static_cast<double>(m) / L);
    }
  }
}

TEST(WelchPsd, SinusoidPlusNoiseIntegratesToVarianceWithPeakAtItsFrequency) {
  // x = A sin(2 pi f0 k / fs) + n, n white with variance s^2; f0 on bin 86 of L = 8192 at
  // fs = 10 kHz (104.98 Hz). Variance A^2 / 2 + s^2 = 0.5 + 0.01.
  // Integral: sum_m P_m fs / L is, per segment, sum (w x)^2 / sum w^2 (Parseval; the doubling
  // restores the negative frequencies) = the windowed mean square, which for the sinusoid is
  // exactly A^2 / 2 (w^2 only has harmonics 0..4 of the segment, sin^2 only 0 and 2 x 86) and
  // for the noise s^2 to sampling error ~s^2 sqrt(2 / 8192) per segment. Mean removal takes
  // off <1e-6 here.
  // White-noise floor: s^2 spread over [0, fs/2], so 2 s^2 / fs = 2e-6 per Hz.
  const double fs = 10000.0, A = 1.0, s = 0.1;
  const int L = 8192;
  const double f0 = 86.0 * fs / L;
  const long n = 100000;
  Eigen::VectorXd x = WhiteNoise(n, s, 5);
  for (long k = 0; k < n; ++k) x(k) += A * std::sin(2 * M_PI * f0 * static_cast<double>(k) / fs);
  const afc::Psd psd = afc::WelchPsd(x, fs, L, 0.5);
  ASSERT_EQ(psd.hz.size(), static_cast<size_t>(L / 2 + 1));
  double integral = 0.0;
  for (const double d : psd.density) integral += d * fs / L;
  EXPECT_NEAR(integral, A * A / 2 + s * s, 0.01 * (A * A / 2 + s * s));
  const size_t peak =
      std::max_element(psd.density.begin(), psd.density.end()) - psd.density.begin();
  EXPECT_EQ(peak, 86u);
  EXPECT_DOUBLE_EQ(psd.hz[peak], f0);
  // The floor, averaged over the bins away from DC and from the peak's Hann main lobe (+-2
  // bins): 4000 bins of ~23 averaged periodograms, so the mean is known to well under 1 %.
  double level = 0.0;
  int count = 0;
  for (size_t m = 10; m < psd.density.size(); ++m) {
    if (m >= 80 && m <= 92) continue;
    level += psd.density[m];
    ++count;
  }
  level /= count;
  EXPECT_NEAR(level, 2 * s * s / fs, 0.03 * 2 * s * s / fs);
}

TEST(WelchPsd, RejectsBadArguments) {
  const Eigen::VectorXd x = WhiteNoise(100, 1.0, 1);
  try {
    afc::WelchPsd(x, kFs, 128);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fewer than one segment"), std::string::npos) << e.what();
  }
  EXPECT_THROW(afc::WelchPsd(x, kFs, 64, 1.0), std::invalid_argument);
  EXPECT_THROW(afc::WelchPsd(x, kFs, 64, -0.1), std::invalid_argument);
  EXPECT_THROW(afc::WelchPsd(x, 0.0, 64), std::invalid_argument);
  EXPECT_THROW(afc::WelchPsd(x, kFs, 1), std::invalid_argument);
}

// A sinusoid alone, on bin 10 of L = 256, with a hop of 128 samples (20 cycles per segment, so
// every segment starts at a whole number of cycles and has zero mean to rounding). By Parseval
// the integral sum_m P(f_m) f_s / L is, per segment, sum_j (w x)^2 / sum_j w^2. With
// w^2 = 3/8 - cos(t)/2 + cos(2t)/8 (t = 2 pi j / L: harmonics 0..2 of the segment) and
// sin^2 = 1/2 - cos(20 t)/2, sum_j w^2 cos(20 t) = 0 (no harmonic of w^2 is 20 or L - 20),
// so the windowed mean square is exactly A^2 / 2: the integral equals A^2 / 2 to rounding. The
// peak bin is f0 and no power lies beyond the Hann main lobe (bins 9..11).
TEST(WelchPsd, SinusoidOnABinHasExactlyItsPowerByParseval) {
  const double fs = 1000.0, A = 1.7;
  const int L = 256;
  const double f0 = 10.0 * fs / L;
  Eigen::VectorXd x(4 * L);
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    x(k) = A * std::sin(2 * M_PI * f0 * static_cast<double>(k) / fs + 0.3);
  }
  const afc::Psd psd = afc::WelchPsd(x, fs, L, 0.5);
  ASSERT_EQ(psd.density.size(), static_cast<size_t>(L / 2 + 1));
  double integral = 0.0, outside = 0.0;
  for (size_t m = 0; m < psd.density.size(); ++m) {
    integral += psd.density[m] * fs / L;
    if (m < 9 || m > 11) outside += psd.density[m] * fs / L;
  }
  constexpr double kRoundingTol = 1e-12;  // a sum of ~1000 products of order one
  EXPECT_NEAR(integral, A * A / 2, kRoundingTol);
  EXPECT_LT(outside, kRoundingTol);
  // The Hann window's main lobe: |W(m)|^2 in the ratio 1/16 : 1/4 : 1/16 (W = L (1/2 delta(m)
  // - 1/4 delta(m +- 1))), so the peak bin holds 4/6 of the power.
  EXPECT_NEAR(psd.density[10] * fs / L, A * A / 2 * (4.0 / 6.0), kRoundingTol);
  EXPECT_NEAR(psd.density[9] / psd.density[10], 0.25, kRoundingTol);
  EXPECT_NEAR(psd.density[11] / psd.density[10], 0.25, kRoundingTol);
}

TEST(PsdCsv, WritesRoundTripNumbersAndRejectsRaggedInput) {
  afc::Psd psd;
  psd.hz = {0.0, 0.5};
  psd.density = {1.0, 0.25};
  EXPECT_EQ(afc::PsdCsv(psd), "hz,density\n0,1\n0.5,0.25\n");
  psd.density.push_back(0.1);
  EXPECT_THROW(afc::PsdCsv(psd), std::invalid_argument);
}

}  // namespace
}  // namespace psd_test
}  // namespace flapkit_test
