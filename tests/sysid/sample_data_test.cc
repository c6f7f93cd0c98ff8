// The issue's accuracy requirement on the shipped sample record (data/ident.csv, synthetic,
// generated from data/truth_plant.json; see data/PROVENANCE.md): the 48th-order model is
// stable and its frequency response is within 1% of the truth plant's at every frequency from
// 10 Hz to 2 kHz.
#include <gtest/gtest.h>

#include <cmath>

#include "sysid/csv.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace sysid {
namespace sample_data_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::MaxRelativeResponseError;
using flapkit_test::SourcePath;

constexpr double kIssueTolerance = 0.01;  // "within 1% ... from 10 Hz to 2 kHz"

class SampleDataTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    record_ = new IoRecord(ReadIoCsv(SourcePath("data/ident.csv")));
    truth_ = new StateSpace(ReadStateSpace(SourcePath("data/truth_plant.json")));
  }
  static void TearDownTestSuite() {
    delete record_;
    delete truth_;
  }
  static IoRecord* record_;
  static StateSpace* truth_;
};
IoRecord* SampleDataTest::record_ = nullptr;
StateSpace* SampleDataTest::truth_ = nullptr;

TEST_F(SampleDataTest, RecordMatchesItsDocumentedTruthPlantAndNoiseLevel) {
  // PROVENANCE: y = truth(u) from rest + coloured noise at 30 dB SNR.
  ASSERT_EQ(record_->size(), 200000);
  EXPECT_DOUBLE_EQ(record_->sample_rate_hz, 10000.0);
  const Eigen::VectorXd clean = Simulate(*truth_, record_->u);
  const Eigen::VectorXd noise = record_->y - clean;
  const double snr_db = 10 * std::log10(clean.squaredNorm() / noise.squaredNorm());
  EXPECT_NEAR(snr_db, 30.0, 0.05);
}

class SampleDataWeightingTest : public SampleDataTest,
                                public ::testing::WithParamInterface<SubspaceWeighting> {};

TEST_P(SampleDataWeightingTest, Order48ModelIsStableAndWithinOnePercentFrom10HzTo2kHz) {
  // Slow only under the sanitizers (9.5-10.9 s there, 0.8-0.9 s in Release; docs/build.md): the
  // Release suite runs it; each weighting runs under the sanitizers in subspace_test.cc, and
  // order 48 on this record in IdentifyCliTest (the program's identify).
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  SubspaceOptions opt;
  opt.order = 48;
  opt.weighting = GetParam();
  const IdentifyResult r = IdentifySubspace(record_->u, record_->y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
  EXPECT_EQ(r.model.order(), 48);
  EXPECT_LT(r.model.MaxPoleRadius(), 1.0);
  const double err = MaxRelativeResponseError(r.model, *truth_, 10.0, 2000.0, 2000);
  EXPECT_LT(err, kIssueTolerance) << ToString(GetParam()) << ": worst error " << err;
}

INSTANTIATE_TEST_SUITE_P(AllWeightings, SampleDataWeightingTest,
                         ::testing::Values(SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp,
                                           SubspaceWeighting::kCva),
                         [](const auto& p) { return std::string(ToString(p.param)); });

TEST_F(SampleDataTest, UnstableEstimateIsKeptOnlyWhenAsked) {
  // At order 48 with horizon 72 the raw estimate on this record has poles outside the unit
  // circle (states fitted to noise); the default reflects them, --allow-unstable keeps them.
  SubspaceOptions opt;
  opt.order = 48;
  opt.weighting = SubspaceWeighting::kMoesp;
  const IdentifyResult stab = IdentifySubspace(record_->u, record_->y, 10000.0, opt);
  ASSERT_GT(stab.max_pole_radius_before, 1.0);
  EXPECT_TRUE(stab.stabilized);
  EXPECT_GT(stab.reflected_poles, 0);
  EXPECT_LT(stab.model.MaxPoleRadius(), 1.0);
  EXPECT_FALSE(stab.warnings.empty());
  opt.stabilize = false;
  const IdentifyResult raw = IdentifySubspace(record_->u, record_->y, 10000.0, opt);
  EXPECT_FALSE(raw.stabilized);
  EXPECT_NEAR(raw.model.MaxPoleRadius(), stab.max_pole_radius_before, 1e-9);
}

TEST_F(SampleDataTest, ValidationFitAndResidualTests) {
  // Slow only under the sanitizers (3.7 s there, 0.4 s in Release; docs/build.md): the Release
  // suite runs it; ValidateModel runs under the sanitizers in validation_test.cc.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  SubspaceOptions opt;
  opt.order = 48;
  const IdentifyResult r = IdentifySubspace(record_->u, record_->y, 10000.0, opt);
  const IoRecord val = ReadIoCsv(SourcePath("data/validate.csv"));
  const ValidationReport v = ValidateModel(r.model, val.u, val.y);
  // At 30 dB SNR the best possible fit is 100 (1 - 10^(-30/20)) = 96.84 %.
  EXPECT_GT(v.fit_percent, 96.0);
  EXPECT_LT(v.fit_percent, 96.9);
  // The output noise is coloured (PROVENANCE): residuals are not white, but independent of u.
  EXPECT_FALSE(v.whiteness.passed());
  EXPECT_LE(v.input_correlation.outside, 2);
}

}  // namespace
}  // namespace sample_data_test
}  // namespace sysid
