// Tests of IdentifySubspace (sysid/subspace.h).
#include "sysid/subspace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "util/test_util.h"

namespace sysid {
namespace subspace_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::MaxRelativeResponseError;
using flapkit_test::WhiteNoise;

// Noise-free data from a 4th-order system determine it exactly; what is left is rounding in
// the Gram matrix (about 1e-16 relative per product, summed over 20,000 samples) amplified by
// the subspace steps. Measured: ~1e-11; the issue asks for 1e-8.
constexpr double kExactTol = 1e-8;

class SubspaceExactTest : public ::testing::TestWithParam<SubspaceWeighting> {};

TEST_P(SubspaceExactTest, RecoversAppendixPlantFromNoiseFreeData) {
  const StateSpace truth = AppendixPlant();
  const auto [u, y] = flapkit_test::WhiteNoiseResponse(truth, 20000, 42);
  SubspaceOptions opt;
  opt.order = 4;
  opt.weighting = GetParam();
  opt.detrend = false;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
  EXPECT_EQ(r.order, 4);
  EXPECT_FALSE(r.stabilized);
  EXPECT_LT(r.model.MaxPoleRadius(), 1.0);
  EXPECT_LT(MaxRelativeResponseError(r.model, truth, 1.0, 4999.0), kExactTol);
  // The noise-free singular values drop by many orders after the true order.
  EXPECT_GT(r.singular_values(3) / r.singular_values(4), 1e6);
}

INSTANTIATE_TEST_SUITE_P(AllWeightings, SubspaceExactTest,
                         ::testing::Values(SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp,
                                           SubspaceWeighting::kCva),
                         [](const auto& p) { return std::string(ToString(p.param)); });

TEST(SubspaceTest, AutoOrderFindsTheTrueOrderOfNoiseFreeData) {
  const StateSpace truth = AppendixPlant();
  const auto [u, y] = flapkit_test::WhiteNoiseResponse(truth, 20000, 7);
  SubspaceOptions opt;  // order 0: auto
  // No mean removal: the sample means of a finite record from rest are not exactly related by
  // the DC gain, so subtracting them adds a constant (a fifth, integrating "state").
  opt.detrend = false;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess);
  EXPECT_EQ(r.order, 4) << r.singular_values.transpose();
}

// Regression: noise-free data from rest, means removed (the default). Removing the sample
// means adds an exact constant, a fifth "state"; CVA's canonical correlations are then five
// exact 1s and the order-4 cut picked an arbitrary subspace (38.6% fit, no warning). Now CVA
// falls back to MOESP weighting at such a tie and says so.
TEST(SubspaceTest, CvaTieAtTheCutOnNoiseFreeDetrendedDataFallsBackToMoesp) {
  const StateSpace truth = flapkit_test::AppendixPlant();
  const Eigen::VectorXd u = flapkit_test::WhiteNoise(20000, 1.0, 7);
  const Eigen::VectorXd y = Simulate(truth, u);
  SubspaceOptions opt;
  opt.order = 4;
  opt.horizon = 20;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess);
  ASSERT_FALSE(r.warnings.empty()) << r.singular_values.head(8).transpose();
  EXPECT_NE(r.warnings.front().find("MOESP"), std::string::npos);
  // The offset is not part of the model, so the fit is not exact, but close (n4sid: 99.3%).
  EXPECT_LT(flapkit_test::MaxRelativeResponseError(r.model, truth, 10.0, 4000.0), 0.05);
}

bool Contains(const std::vector<std::string>& v, const std::string& needle) {
  for (const std::string& s : v)
    if (s.find(needle) != std::string::npos) return true;
  return false;
}

// Regression (issue 15, item 1): an input through a DAQ-like anti-aliasing filter (6th-order
// Butterworth at 10 % of Nyquist) was refused at every order: "the input is not persistently
// exciting of order 20 (its covariance matrix has condition 2.6e300)". Its Hankel matrix is
// numerically rank-deficient but not saturated: the identification goes on, on the
// significant directions, says so once, and is exact in the band the input excites.
TEST(SubspaceTest, BandLimitedInputIsIdentifiedOnItsSignificantDirections) {
  const StateSpace truth = flapkit_test::AppendixPlant();
  const Eigen::VectorXd u = flapkit_test::LowPassNoise(5000, 0.1, 6, 3);
  const Eigen::VectorXd y = Simulate(truth, u);
  for (SubspaceWeighting w :
       {SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp, SubspaceWeighting::kCva}) {
    SCOPED_TRACE(ToString(w));
    SubspaceOptions opt;
    opt.order = 4;
    opt.weighting = w;
    opt.detrend = false;
    const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
    ASSERT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
    EXPECT_LT(r.input_rank, 2 * r.horizon);
    EXPECT_EQ(r.input_pe_order, 0);  // not a line spectrum
    EXPECT_TRUE(Contains(r.warnings, "band-limited or coloured input")) << r.warnings.size();
    EXPECT_TRUE(Contains(r.warnings, "numerical rank " + std::to_string(r.input_rank)));
    // Noise-free: the response in the band the input carries (its corner is 500 Hz).
    EXPECT_LT(flapkit_test::MaxNormalizedResponseError(r.model, truth, 10.0, 500.0), 1e-4);
  }
}

// An input of three sinusoids determines six numbers of the response: a model of order n has
// 2n + 1 parameters, so order 2 is the most it supports, whatever the horizon. That is the one
// refusal left, and it names the largest order; order 2 goes on with a warning.
TEST(SubspaceTest, ThreeSinusoidsSupportOrderTwoAtMost) {
  const long n = 4000;
  Eigen::VectorXd u(n);
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / 10000.0;
    u(k) = std::sin(2 * M_PI * 100 * t) + 0.7 * std::sin(2 * M_PI * 350 * t + 1) +
           0.5 * std::sin(2 * M_PI * 1200 * t + 2);
  }
  const Eigen::VectorXd y = Simulate(flapkit_test::AppendixPlant(), u);
  SubspaceOptions opt;
  opt.detrend = false;
  for (int order : {3, 4, 12}) {
    opt.order = order;
    try {
      IdentifySubspace(u, y, 10000.0, opt);
      ADD_FAILURE() << "order " << order << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("not persistently exciting enough for order " + std::to_string(order)),
                std::string::npos)
          << what;
      // The option field, not the program's flag (issue 17, item 6; the CLI says --order).
      EXPECT_NE(what.find("supports order 2 at most (give 'order' 2 or less"), std::string::npos)
          << what;
      EXPECT_EQ(what.find("--order"), std::string::npos) << what;
      EXPECT_NE(what.find("numerical rank 6"), std::string::npos) << what;
    }
  }
  opt.order = 2;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
  EXPECT_EQ(r.input_pe_order, 6);
  EXPECT_TRUE(Contains(r.warnings, "persistently exciting of order 6 only"));
  // Without D a model of order 3 has 6 parameters: supported.
  opt.order = 3;
  opt.estimate_d = false;
  EXPECT_EQ(IdentifySubspace(u, y, 10000.0, opt).status, IdentifyStatus::kSuccess);
}

// A white input has full rank: no warning, nothing dropped.
TEST(SubspaceTest, WhiteInputHasFullRankAndNoWarning) {
  const Eigen::VectorXd u = flapkit_test::WhiteNoise(4000, 1.0, 9);
  const Eigen::VectorXd y = Simulate(flapkit_test::AppendixPlant(), u);
  SubspaceOptions opt;
  opt.order = 4;
  opt.detrend = false;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  EXPECT_EQ(r.input_rank, 2 * r.horizon);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

}  // namespace
}  // namespace subspace_test
}  // namespace sysid
