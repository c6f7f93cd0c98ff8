// Tests of IdentifySubspace (sysid/subspace.h).
#include "sysid/subspace.h"

#include <gtest/gtest.h>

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
  const Eigen::VectorXd u = WhiteNoise(20000, 1.0, 42);
  const Eigen::VectorXd y = Simulate(truth, u);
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
  const Eigen::VectorXd u = WhiteNoise(20000, 1.0, 7);
  const Eigen::VectorXd y = Simulate(truth, u);
  SubspaceOptions opt;  // order 0: auto
  // No mean removal: the sample means of a finite record from rest are not exactly related by
  // the DC gain, so subtracting them adds a constant (a fifth, integrating "state").
  opt.detrend = false;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess);
  EXPECT_EQ(r.order, 4) << r.singular_values.transpose();
}

}  // namespace
}  // namespace subspace_test
}  // namespace sysid

namespace sysid {
namespace subspace_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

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

}  // namespace
}  // namespace subspace_test
}  // namespace sysid
