// The two ways IdentifySubspace computes its projections (sysid/subspace.h): the Gram matrix of
// the data (long records) and the LQ factorisation of the data matrix (short records), and the
// automatic choice between them.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "util/test_util.h"

namespace sysid {
namespace subspace_projection_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::MaxNormalizedResponseError;
using flapkit_test::WhiteNoise;

IdentifyResult Identify(const Eigen::VectorXd& u, const Eigen::VectorXd& y, int order,
                        SubspaceWeighting w, SubspaceProjection p, double rank_tol = 1e-11) {
  SubspaceOptions opt;
  opt.rank_tolerance = rank_tol;
  opt.order = order;
  opt.weighting = w;
  opt.projection = p;
  opt.detrend = false;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  EXPECT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
  EXPECT_EQ(r.projection, p);
  return r;
}

// The threshold as documented: N (4i)^2 <= kLqAutoMaxWork = 3e8 takes the LQ path. The
// boundaries by hand: 3e8 / 120^2 = 20833.3 samples at horizon 30, 3e8 / 240^2 = 5208.3 at 60.
TEST(SubspaceProjectionTest, AutoTakesLqOnShortRecordsAndGramOnLongOnes) {
  EXPECT_EQ(AutoProjection(20833, 30), SubspaceProjection::kLq);
  EXPECT_EQ(AutoProjection(20834, 30), SubspaceProjection::kGram);
  EXPECT_EQ(AutoProjection(5208, 60), SubspaceProjection::kLq);
  EXPECT_EQ(AutoProjection(5209, 60), SubspaceProjection::kGram);
  EXPECT_EQ(AutoProjection(200000, 60), SubspaceProjection::kGram);  // the sample record
  EXPECT_STREQ(ToString(SubspaceProjection::kLq), "lq");
  EXPECT_STREQ(ToString(SubspaceProjection::kGram), "gram");

  const Eigen::VectorXd u = WhiteNoise(1000, 1.0, 5);
  const Eigen::VectorXd y = Simulate(AppendixPlant(), u) + WhiteNoise(1000, 0.01, 6);
  SubspaceOptions opt;
  opt.order = 4;  // horizon 30: 1000 x 120^2 = 1.4e7
  EXPECT_EQ(IdentifySubspace(u, y, 10000.0, opt).projection, SubspaceProjection::kLq);
}

// Well-conditioned data (white input, white output noise at about 1 % of the output's RMS):
// the two paths compute the same projections up to rounding, so the singular values and the
// models agree. Measured (2026-12-17): singular values 6.3e-15 (N4SID, MOESP) and 2.5e-12
// (CVA, whose weight inverts the future outputs' covariance) of the largest apart, responses
// 8.5e-15 and 2e-14 of the peak; the tolerances leave 40x and 500x.
TEST(SubspaceProjectionTest, GramAndLqAgreeOnWellConditionedData) {
  constexpr double kSingularValueTol = 1e-10;  // relative to the largest
  constexpr double kResponseTol = 1e-11;       // relative to the peak response
  const StateSpace truth = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(4000, 1.0, 11);
  const Eigen::VectorXd y0 = Simulate(truth, u);
  const Eigen::VectorXd y = y0 + WhiteNoise(4000, 0.01 * std::sqrt(y0.squaredNorm() / 4000), 12);
  for (SubspaceWeighting w :
       {SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp, SubspaceWeighting::kCva}) {
    SCOPED_TRACE(ToString(w));
    const IdentifyResult g = Identify(u, y, 4, w, SubspaceProjection::kGram);
    const IdentifyResult q = Identify(u, y, 4, w, SubspaceProjection::kLq);
    ASSERT_EQ(g.singular_values.size(), q.singular_values.size());
    EXPECT_LT((g.singular_values - q.singular_values).cwiseAbs().maxCoeff(),
              kSingularValueTol * g.singular_values(0));
    EXPECT_LT(MaxNormalizedResponseError(q.model, g.model, 1.0, 4999.0), kResponseTol);
    // And both are the plant (1 % noise on 4,000 samples).
    EXPECT_LT(MaxNormalizedResponseError(q.model, truth, 1.0, 4999.0), 0.02);
  }
}

// Ill-conditioned data: noise-free, through a 6th-order Butterworth low-pass at 10 % of Nyquist
// (a DAQ's anti-aliasing filter). The input's Hankel matrix is numerically rank-deficient, U_f
// too (so the LQ path re-triangularises its complement); the data determine the plant exactly
// in the band the input carries (10-500 Hz). The Gram path knows a direction of relative
// singular value s to about 1e-16 / s^2, the LQ path to 1e-16 / s. At the default rank
// tolerance (1e-11 on variances) both keep the same directions and the truncation decides:
// the two are equally exact. Below the Gram matrix's rounding floor (1e-20 on variances, 1e-10
// on amplitudes) only the LQ path's directions are accurate. Measured (max |G - G_truth| /
// max |G_truth| over the band, 2026-12-17; N4SID, MOESP, CVA):
//   tolerance 1e-11: Gram 9.5e-6, 1.4e-9, 1.4e-9;  LQ 9.4e-6, 1.4e-9, 1.4e-9
//   tolerance 1e-20: Gram 0.061, 1.8e-8, 1.8e-8;   LQ 5.5e-11, 9.1e-15, 1.4e-14
TEST(SubspaceProjectionTest, LqIsAtLeastAsExactOnNoiseFreeBandLimitedData) {
  constexpr double kDefaultTol = 2e-5;    // at rank_tolerance 1e-11 (the default)
  constexpr double kFineRankTol = 1e-20;  // below the Gram matrix's rounding floor
  constexpr double kFineTol = 1e-9;       // the LQ path's error there
  const StateSpace truth = AppendixPlant();
  const Eigen::VectorXd u = flapkit_test::LowPassNoise(5000, 0.1, 6, 3);
  const Eigen::VectorXd y = Simulate(truth, u);
  for (SubspaceWeighting w :
       {SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp, SubspaceWeighting::kCva}) {
    SCOPED_TRACE(ToString(w));
    for (double rank_tol : {1e-11, kFineRankTol}) {
      SCOPED_TRACE(rank_tol);
      const IdentifyResult g = Identify(u, y, 4, w, SubspaceProjection::kGram, rank_tol);
      const IdentifyResult q = Identify(u, y, 4, w, SubspaceProjection::kLq, rank_tol);
      EXPECT_LT(q.input_rank, 2 * q.horizon);  // the rank-deficient case
      const double eg = MaxNormalizedResponseError(g.model, truth, 10.0, 500.0);
      const double eq = MaxNormalizedResponseError(q.model, truth, 10.0, 500.0);
      EXPECT_LT(eq, rank_tol == kFineRankTol ? kFineTol : kDefaultTol) << "gram " << eg;
      EXPECT_LE(eq, 1.02 * eg) << "gram " << eg;  // 2 %: rounding at the default tolerance
    }
  }
}

// Long records are unchanged by the option: the default path of a 200,000-sample record is the
// Gram matrix (its benchmark is bench/identify_bench.cc), and the LQ path, when asked for,
// accumulates its factor over blocks of 4,096 columns: here 5 blocks, the last a short one.
TEST(SubspaceProjectionTest, LqAccumulatesOverBlocksOfColumns) {
  const StateSpace truth = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(4096 * 4 + 700, 1.0, 21);
  const Eigen::VectorXd y = Simulate(truth, u);
  SubspaceOptions opt;
  opt.order = 4;
  opt.horizon = 10;
  opt.detrend = false;
  opt.projection = SubspaceProjection::kLq;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
  // Noise-free: exact to rounding (the tolerance of tests/sysid/subspace_test.cc).
  EXPECT_LT(flapkit_test::MaxRelativeResponseError(r.model, truth, 1.0, 4999.0), 1e-8);
}

}  // namespace
}  // namespace subspace_projection_test
}  // namespace sysid
