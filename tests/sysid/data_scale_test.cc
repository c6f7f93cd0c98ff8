// Tests of sysid/data_scale.h and of the identifiers on records whose scale overflows sums of
// squares (issue 16's huge-sample item, moved to issue 15): a record scaled by 1e154 is
// identified as the same record unscaled; one huge sample is named, not misdiagnosed.
#include "sysid/data_scale.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "sysid/arx.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace sysid {
namespace data_scale_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::MaxRelativeResponseError;
using flapkit_test::WhiteNoise;

// Scaling by a power of two is exact, so the identifications of u, y and of 2^e u, 2^e y
// differ only where the model is scaled back; 1e154 is not a power of two, so its record
// differs from the unscaled one by one rounding per sample: the two models then agree to
// rounding amplified by the identification (measured ~1e-12).
constexpr double kSameModelTol = 1e-9;

using Noisy = flapkit_test::IoSignals;

// The Appendix plant's response to white noise, with white output noise (std 0.01).
Noisy NoisyRecord() {
  Noisy r = flapkit_test::WhiteNoiseResponse(AppendixPlant(), 4000, 5);
  r.y += WhiteNoise(4000, 0.01, 6);
  return r;
}

TEST(DataScaleTest, PowerOfTwoScaleBracketsTheLargestMagnitude) {
  Eigen::VectorXd x(3);
  x << 0.1, -3.0, 2.0;
  EXPECT_EQ(PowerOfTwoScale(x), 2.0);  // 3 / 2 in [1, 2)
  x << 0.0, 0.0, 0.0;
  EXPECT_EQ(PowerOfTwoScale(x), 1.0);
  x << 1e300, -1.7e308, 0.0;  // near DBL_MAX: 2^1024 would overflow, 2^1023 does not
  const double s = PowerOfTwoScale(x);
  EXPECT_TRUE(std::isfinite(s));
  EXPECT_GE(1.7e308 / s, 1.0);
  EXPECT_LT(1.7e308 / s, 2.0);
  x << 4e-320, 0.0, -1e-321;  // subnormal
  EXPECT_GE(4e-320 / PowerOfTwoScale(x), 1.0);
  EXPECT_LT(4e-320 / PowerOfTwoScale(x), 2.0);
}

TEST(DataScaleTest, ScaledMeanDoesNotOverflow) {
  Eigen::VectorXd x = Eigen::VectorXd::Constant(1000, 1.5e308);
  EXPECT_FALSE(std::isfinite(x.mean()));  // the plain sum overflows
  EXPECT_NEAR(ScaledMean(x), 1.5e308, 1e-13 * 1.5e308);
}

TEST(DataScaleTest, MaxDynamicRangeIsOneOverSqrtDblMin) {
  EXPECT_DOUBLE_EQ(MaxDynamicRange(), 1.0 / std::sqrt(DBL_MIN));  // 6.7e153
}

TEST(DataScaleTest, FindsOneHugeSampleAndNothingInAScaledRecord) {
  Eigen::VectorXd u = WhiteNoise(1000, 1.0, 3);
  EXPECT_FALSE(FindDynamicRangeViolation(u).found());
  EXPECT_FALSE(FindDynamicRangeViolation(u * 1e154).found());
  EXPECT_FALSE(FindDynamicRangeViolation(u * 1e-300).found());
  u(417) = 1e300;
  const DynamicRangeViolation v = FindDynamicRangeViolation(u);
  ASSERT_TRUE(v.found());
  EXPECT_EQ(v.index, 417);
  EXPECT_EQ(v.value, 1e300);
  EXPECT_GT(v.ratio, 1e299);
  const std::string text = DescribeDynamicRangeViolation(v, "u");
  EXPECT_NE(text.find("u = 1e+300 in data row 418"), std::string::npos) << text;
  EXPECT_NE(text.find("overflow"), std::string::npos) << text;
}

TEST(DataScaleTest, ZerosDoNotCountAsTheMedian) {
  // A sparse input (mostly zeros, one pulse) has a dynamic range of 1, not infinity.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1000);
  u(10) = 1e300;
  EXPECT_FALSE(FindDynamicRangeViolation(u).found());
}

// FindDynamicRangeViolation's vectorised pass (issue 15, item 8: two lanes, two accumulators, a
// scalar tail) against the header's definition computed plainly: the largest magnitude (NaN
// ignored; its first sample), the median nonzero magnitude from a full sort (the upper median,
// element n/2), a violation when max > MaxDynamicRange() * median. Every length 0..13 (the tail
// after the steps of 4), every position of the outlier, with zeros, NaN, infinities, subnormals
// and ties of the largest magnitude.
DynamicRangeViolation ByDefinition(const Eigen::VectorXd& x) {
  DynamicRangeViolation v;
  double max_abs = 0;
  long arg = -1;
  std::vector<double> mags;
  for (long k = 0; k < x.size(); ++k) {
    const double a = std::abs(x(k));
    if (std::isnan(a)) continue;
    if (a > max_abs) {
      max_abs = a;
      arg = k;
    }
    if (a > 0) mags.push_back(a);
  }
  if (arg < 0) return v;
  std::sort(mags.begin(), mags.end());
  const double median = mags[mags.size() / 2];
  if (!(max_abs > MaxDynamicRange() * median)) return v;
  v.index = arg;
  v.value = x(arg);
  v.median = median;
  v.ratio = max_abs / median;
  return v;
}

void ExpectSameViolation(const Eigen::VectorXd& x, const std::string& what) {
  const DynamicRangeViolation got = FindDynamicRangeViolation(x);
  const DynamicRangeViolation want = ByDefinition(x);
  ASSERT_EQ(got.index, want.index) << what;
  if (!want.found()) return;
  EXPECT_EQ(got.value, want.value) << what;
  EXPECT_EQ(got.median, want.median) << what;
  EXPECT_EQ(got.ratio, want.ratio) << what;
  EXPECT_EQ(DescribeDynamicRangeViolation(got, "u"), DescribeDynamicRangeViolation(want, "u"));
}

TEST(DataScaleTest, VectorisedRangePassMatchesTheDefinitionAtEveryLengthAndPosition) {
  const double nan = std::nan("");
  const double inf = INFINITY;
  const double specials[] = {0.0, -0.0, nan, inf, -inf, 1e300, -1e300, 4.9e-324, 1e-310, 2.0};
  long found = 0;
  for (long n = 0; n <= 13; ++n) {
    const Eigen::VectorXd base = WhiteNoise(n, 1.0, static_cast<unsigned>(n + 1));
    ExpectSameViolation(base, "noise n=" + std::to_string(n));
    for (long at = 0; at < n; ++at) {
      for (const double special : specials) {
        Eigen::VectorXd x = base;
        x(at) = special;
        ExpectSameViolation(x, "n=" + std::to_string(n) + " at=" + std::to_string(at));
        found += FindDynamicRangeViolation(x).found();
        // The same special twice, and its negative later: the first one is named.
        if (at + 2 < n) {
          x(at + 2) = -special;
          ExpectSameViolation(x, "pair n=" + std::to_string(n) + " at=" + std::to_string(at));
        }
      }
      // A huge sample with NaN after it in the same lane and in the other: NaN must not
      // replace the running maximum (maxpd's operand order), nor count in the median.
      if (at + 4 < n) {
        Eigen::VectorXd x = base;
        x(at) = 1e300;
        x(at + 4) = nan;
        x(at + 1) = nan;
        ExpectSameViolation(x, "nan after n=" + std::to_string(n) + " at=" + std::to_string(at));
        EXPECT_TRUE(FindDynamicRangeViolation(x).found());
      }
      // Tiny samples everywhere else: 1e-300 around one 1e-150 (ratio 1e150: fits) and one
      // 1e+300 (ratio 1e600 / overflow to inf: violates).
      Eigen::VectorXd tiny = Eigen::VectorXd::Constant(n, 1e-300);
      tiny(at) = 1e-150;
      ExpectSameViolation(tiny, "tiny n=" + std::to_string(n));
      tiny(at) = -1e300;
      ExpectSameViolation(tiny, "tiny huge n=" + std::to_string(n));
    }
  }
  EXPECT_GT(found, 100);  // the violating cases were reached
  // All NaN, all zero: nothing to name.
  EXPECT_FALSE(FindDynamicRangeViolation(Eigen::VectorXd::Constant(9, nan)).found());
  EXPECT_FALSE(FindDynamicRangeViolation(Eigen::VectorXd::Zero(9)).found());
}

// Regression: a record scaled by 1e154 gave "the input is not persistently exciting of order 20
// (its covariance matrix has condition nan)".
TEST(DataScaleTest, SubspaceOnARecordScaledBy1e154IsTheSameModel) {
  const Noisy r = NoisyRecord();
  SubspaceOptions opt;
  opt.order = 4;
  const IdentifyResult plain = IdentifySubspace(r.u, r.y, 10000.0, opt);
  ASSERT_EQ(plain.status, IdentifyStatus::kSuccess) << plain.message;
  const IdentifyResult huge = IdentifySubspace(r.u * 1e154, r.y * 1e154, 10000.0, opt);
  ASSERT_EQ(huge.status, IdentifyStatus::kSuccess) << huge.message;
  EXPECT_LT(MaxRelativeResponseError(huge.model, plain.model, 1.0, 4999.0), kSameModelTol);
  // Scaled down so far that the squares underflow: the same model too.
  const IdentifyResult tiny = IdentifySubspace(r.u * 1e-160, r.y * 1e-160, 10000.0, opt);
  ASSERT_EQ(tiny.status, IdentifyStatus::kSuccess) << tiny.message;
  EXPECT_LT(MaxRelativeResponseError(tiny.model, plain.model, 1.0, 4999.0), kSameModelTol);
  // Only y scaled: the model's gain is 1e154 times larger.
  const IdentifyResult gain = IdentifySubspace(r.u, r.y * 1e154, 10000.0, opt);
  ASSERT_EQ(gain.status, IdentifyStatus::kSuccess) << gain.message;
  StateSpace scaled = plain.model;
  scaled.C *= 1e154;
  scaled.D *= 1e154;
  EXPECT_LT(MaxRelativeResponseError(gain.model, scaled, 1.0, 4999.0), kSameModelTol);
}

TEST(DataScaleTest, ArxOnARecordScaledBy1e154IsTheSameModel) {
  const Noisy r = NoisyRecord();
  ArxOptions opt;
  opt.na = 4;
  opt.nb = 4;
  const ArxResult plain = IdentifyArx(r.u, r.y, 10000.0, opt);
  const ArxResult huge = IdentifyArx(r.u * 1e154, r.y * 1e154, 10000.0, opt);
  EXPECT_LT(MaxRelativeResponseError(huge.model, plain.model, 1.0, 4999.0), kSameModelTol);
}

TEST(DataScaleTest, ValidationOfAHugeRecordGivesTheSameFit) {
  const Noisy r = NoisyRecord();
  const ValidationReport plain = ValidateModel(AppendixPlant(), r.u, r.y);
  const ValidationReport huge = ValidateModel(AppendixPlant(), r.u * 1e154, r.y * 1e154);
  EXPECT_TRUE(std::isfinite(huge.fit_percent));
  EXPECT_NEAR(huge.fit_percent, plain.fit_percent, 1e-9);
  EXPECT_NEAR(huge.rms_error / 1e154, plain.rms_error, 1e-9 * plain.rms_error);
  EXPECT_EQ(huge.whiteness.outside, plain.whiteness.outside);
}

// Regressions: one u of 1e300 gave "the input is constant"; one y of 1e300 gave
// "eigen-decomposition of the past-data covariance did not converge".
TEST(DataScaleTest, OneHugeSampleIsNamedByTheIdentifiers) {
  SubspaceOptions opt;
  opt.order = 4;
  for (int which = 0; which < 2; ++which) {
    Noisy bad = NoisyRecord();
    (which == 0 ? bad.u : bad.y)(1000) = 1e300;
    const std::string name = which == 0 ? "u = " : "y = ";
    try {
      IdentifySubspace(bad.u, bad.y, 10000.0, opt);
      ADD_FAILURE() << "no error for a huge " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name + "1e+300 in data row 1001"), std::string::npos)
          << e.what();
    }
    ArxOptions ao;
    ao.na = 4;
    ao.nb = 4;
    EXPECT_THROW(IdentifyArx(bad.u, bad.y, 10000.0, ao), std::invalid_argument);
    try {
      ValidateModel(AppendixPlant(), bad.u, bad.y);
      ADD_FAILURE() << "ValidateModel: no error for a huge " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name + "1e+300 in data row 1001"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace data_scale_test
}  // namespace sysid
