// Tests of the validation measures (sysid/validation.h).
#include "sysid/validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "util/test_util.h"

namespace sysid {
namespace validation_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

TEST(ValidationTest, FitPercentDefinition) {
  Eigen::VectorXd y(4), yh(4);
  y << 1, -1, 1, -1;  // mean 0, norm 2
  yh << 1, -1, 1, -1;
  EXPECT_DOUBLE_EQ(FitPercent(y, yh), 100.0);
  yh.setZero();  // ||y - 0|| = ||y - mean||: fit 0
  EXPECT_DOUBLE_EQ(FitPercent(y, yh), 0.0);
  yh << 0.5, -0.5, 0.5, -0.5;  // error norm 1: fit 50
  EXPECT_DOUBLE_EQ(FitPercent(y, yh), 50.0);
}

TEST(ValidationTest, NormalQuantile) {
  // Tabulated two-sided quantiles of the standard normal distribution.
  EXPECT_NEAR(NormalQuantileTwoSided(0.99), 2.5758293035489, 1e-10);
  EXPECT_NEAR(NormalQuantileTwoSided(0.95), 1.9599639845401, 1e-10);
}

TEST(ValidationTest, WhiteNoisePassesAndColouredNoiseFails) {
  const Eigen::VectorXd e = flapkit_test::WhiteNoise(20000, 1.0, 99);
  const CorrelationTest white = WhitenessTest(e);
  EXPECT_EQ(white.lags.size(), 25u);
  // The Bonferroni band over 25 lags at 99 %: each lag two-sided at 1 - 0.01 / 25, i.e. the
  // upper-tail probability 0.0002, z = 3.5400838 (standard normal table: Phi(3.54) = 0.99980,
  // Phi^-1(0.9998) = 3.540084).
  EXPECT_NEAR(white.bound * std::sqrt(20000.0), 3.540083799, 1e-6);
  EXPECT_NEAR(white.false_alarm_rate, 0.01, 1e-15);
  EXPECT_EQ(white.outside, 0);
  Eigen::VectorXd c(e.size());  // MA(1): r(1) = 0.5 / 1.25 = 0.4
  c(0) = e(0);
  for (Eigen::Index k = 1; k < e.size(); ++k) c(k) = e(k) + 0.5 * e(k - 1);
  const CorrelationTest coloured = WhitenessTest(c);
  EXPECT_FALSE(coloured.passed());
  EXPECT_NEAR(coloured.correlation[0], 0.4, 0.02);
}

TEST(ValidationTest, BonferroniBandsHoldTheirFalseAlarmRateOverAllLags) {
  // The defining equation of the band: erfc(z / sqrt 2) = (1 - confidence) / m, the two-sided
  // tail of each of the m lags.
  const long n = 1000;
  const Eigen::VectorXd probe = flapkit_test::WhiteNoise(n, 1.0, 1);
  const double z25 = WhitenessTest(probe).bound * std::sqrt(double(n));
  const double z51 = InputCorrelationTest(probe, probe).bound * std::sqrt(double(n));
  EXPECT_NEAR(std::erfc(z25 / std::sqrt(2.0)), 0.01 / 25, 1e-12);
  EXPECT_NEAR(std::erfc(z51 / std::sqrt(2.0)), 0.01 / 51, 1e-12);
  // Monte Carlo: 400 white residual records of 1000 samples, independent of a white input. At
  // most 1 % should fail each test (the union bound; in fact a little less). With the per-lag
  // 99 % band the input test failed 1 - 0.99^51 = 40 % of them.
  int whiteness_failures = 0, input_failures = 0, per_lag_failures = 0;
  const double per_lag = 2.5758293035489 / std::sqrt(double(n));
  for (int r = 0; r < 400; ++r) {
    const Eigen::VectorXd e = flapkit_test::WhiteNoise(n, 1.0, 1000 + 2 * r);
    const Eigen::VectorXd u = flapkit_test::WhiteNoise(n, 1.0, 1001 + 2 * r);
    whiteness_failures += WhitenessTest(e).passed() ? 0 : 1;
    const CorrelationTest c = InputCorrelationTest(e, u);
    input_failures += c.passed() ? 0 : 1;
    bool outside = false;
    for (double v : c.correlation) outside = outside || std::abs(v) > per_lag;
    per_lag_failures += outside ? 1 : 0;
  }
  // Binomial(400, 0.01): mean 4, P(X >= 13) < 1e-3.
  EXPECT_LE(whiteness_failures, 12);
  EXPECT_LE(input_failures, 12);
  // Binomial(400, 0.40): mean 160, sd 10.
  EXPECT_GE(per_lag_failures, 100);
}

TEST(ValidationTest, InputCorrelationDetectsAMissedDelay) {
  const Eigen::VectorXd u = flapkit_test::WhiteNoise(20000, 1.0, 5);
  Eigen::VectorXd e = flapkit_test::WhiteNoise(20000, 1.0, 6);
  EXPECT_LE(InputCorrelationTest(e, u).outside, 2);
  for (Eigen::Index k = 3; k < e.size(); ++k) e(k) += 0.3 * u(k - 3);  // e depends on u(k-3)
  const CorrelationTest t = InputCorrelationTest(e, u);
  EXPECT_FALSE(t.passed());
  EXPECT_EQ(t.lags[25 + 3], 3);
  EXPECT_NEAR(t.correlation[25 + 3], 0.3 / std::sqrt(1.09), 0.02);
}

}  // namespace
}  // namespace validation_test
}  // namespace sysid
