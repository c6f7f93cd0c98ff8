// Tests of the validation measures (sysid/validation.h).
#include "sysid/validation.h"

#include <gtest/gtest.h>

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
  EXPECT_NEAR(white.bound, 2.5758293035489 / std::sqrt(20000.0), 1e-12);
  // Each lag is outside the 99% band with probability 0.01; for this seed none is.
  EXPECT_LE(white.outside, 1);
  Eigen::VectorXd c(e.size());  // MA(1): r(1) = 0.5 / 1.25 = 0.4
  c(0) = e(0);
  for (Eigen::Index k = 1; k < e.size(); ++k) c(k) = e(k) + 0.5 * e(k - 1);
  const CorrelationTest coloured = WhitenessTest(c);
  EXPECT_FALSE(coloured.passed());
  EXPECT_NEAR(coloured.correlation[0], 0.4, 0.02);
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
