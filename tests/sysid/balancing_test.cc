// Tests of the diagonal similarity scaling (sysid/balancing.h) and of the judgements that rest on
// it: DC gain, poles, frequency response and margins of a badly scaled realisation (issue 16).
#include "sysid/balancing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "sysid/bode.h"
#include "sysid/frequency_response.h"
#include "sysid/margins.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace sysid {
namespace balancing_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;
constexpr double kPi = M_PI;

using flapkit_test::DirectResponseAt;
using flapkit_test::TwoModePlant;
using flapkit_test::TwoModePlantAt;

const std::vector<double> kRates = {1000, 2000, 10000, 50000};

TEST(BalancingTest, ScaleIsPowersOfTwoAndBalancesRowsAndColumns) {
  // A well-scaled matrix spoiled by the diagonal similarity S^-1 A0 S, S = diag(1, 2^20, 2^-30):
  // balancing finds (up to a common factor) the inverse scaling, so the off-diagonal row and
  // column norms of the result agree to within the radix (a factor 2 each way).
  Eigen::MatrixXd A0(3, 3);
  A0 << 0.5, 0.3, -0.2, 0.4, 0.1, 0.6, -0.7, 0.2, 0.3;
  Eigen::VectorXd s(3);
  s << 1.0, std::ldexp(1.0, 20), std::ldexp(1.0, -30);
  const Eigen::MatrixXd A = s.cwiseInverse().asDiagonal() * A0 * s.asDiagonal();
  const Eigen::VectorXd t = BalancingScale(A, Eigen::VectorXd(), Eigen::RowVectorXd());
  for (int i = 0; i < 3; ++i) {
    int e = 0;
    EXPECT_EQ(std::frexp(t(i), &e), 0.5) << "t(" << i << ") = " << t(i) << " is not a power of 2";
  }
  const Eigen::MatrixXd Ab = BalanceMatrix(A);
  for (int i = 0; i < 3; ++i) {
    const double row = Ab.row(i).cwiseAbs().sum() - std::abs(Ab(i, i));
    const double col = Ab.col(i).cwiseAbs().sum() - std::abs(Ab(i, i));
    EXPECT_LT(row / col, 4.0) << i;
    EXPECT_GT(row / col, 0.25) << i;
  }
  // Same diagonal, exactly (powers of 2), same eigenvalues.
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Ab(i, i), A(i, i));
  EXPECT_LT(Ab.cwiseAbs().maxCoeff(), 2.0);
}

TEST(BalancingTest, BalancePreservesTheTransferFunctionExactly) {
  const StateSpace c = TwoModePlantAt(2000).companion;
  const StateSpace b = Balance(c);
  // Power-of-2 scaling: products C_i B_i and A_ij C_i ... are unchanged bit for bit.
  for (int i = 0; i < 4; ++i) EXPECT_EQ(b.C(i) * b.B(i), c.C(i) * c.B(i));
  EXPECT_EQ(b.D, c.D);
  EXPECT_EQ(b.sample_rate_hz, c.sample_rate_hz);
  // The companion form spans ~20 decades; balanced, the entries of A span a few.
  EXPECT_GT(c.A.cwiseAbs().maxCoeff(), 1e8);
  EXPECT_LT(b.A.cwiseAbs().maxCoeff(), 1e3);
}

TEST(BalancingTest, CompanionFormDcGainIsOneNotAnIntegrator) {
  // The ZOH keeps P's DC gain, exactly 1 (issue 16: "reported as a pole at z = 1 (an
  // integrator): the DC gain is infinite").
  for (double fs : kRates) {
    const TwoModePlant p = TwoModePlantAt(fs);
    EXPECT_NEAR(p.reference.DcGain(), 1.0, 1e-12) << fs;  // the test's own construction
    EXPECT_NEAR(p.companion.DcGain(), 1.0, 1e-9) << fs;
    const BodeSummary s = SummarizeResponse(p.companion, BodeSummaryOptions());
    EXPECT_NEAR(s.dc_gain, 1.0, 1e-9) << fs;
    EXPECT_TRUE(s.stable) << fs;
    EXPECT_NEAR(NormalizeDcGain(p.companion).DcGain(), 1.0, 1e-9) << fs;
  }
}

TEST(BalancingTest, CompanionFormPolesAndResponseMatchTheWellScaledForm) {
  for (double fs : kRates) {
    const TwoModePlant p = TwoModePlantAt(fs);
    EXPECT_NEAR(p.companion.MaxPoleRadius(), p.largest_radius, 1e-9) << fs;
    const FrequencyEvaluator ev(p.companion);
    double worst = 0, worst_direct = 0;
    for (double hz = 0.5; hz < 0.5 * fs; hz *= 1.07) {
      const Complex z = std::polar(1.0, 2 * kPi * hz / fs);
      const Complex ref = DirectResponseAt(p.reference, z);
      worst = std::max(worst, std::abs(ev.AtZ(z) - ref) / std::abs(ref));
      worst_direct = std::max(worst_direct, std::abs(p.companion.Evaluate(hz) - ref) / std::abs(ref));
    }
    EXPECT_LT(worst, 1e-8) << fs;
    EXPECT_LT(worst_direct, 1e-8) << fs;
  }
}

TEST(BalancingTest, CompanionFormMarginsMatchTheWellScaledForm) {
  // A proportional loop L = k P with k = 3: the same loop gain in both realisations, so the same
  // margins, each certified.
  for (double fs : kRates) {
    const TwoModePlant p = TwoModePlantAt(fs);
    StateSpace lc = p.companion, lr = p.reference;
    lc.C *= 3.0;
    lr.C *= 3.0;
    const Margins mc = ComputeMargins(lc), mr = ComputeMargins(lr);
    ASSERT_EQ(mr.status, MarginsStatus::kSuccess) << fs << ": " << mr.message;
    EXPECT_EQ(mc.status, MarginsStatus::kSuccess) << fs << ": " << mc.message;
    ASSERT_EQ(mc.gain_margin_db.has_value(), mr.gain_margin_db.has_value()) << fs;
    if (mr.gain_margin_db) {
      EXPECT_NEAR(*mc.gain_margin_db, *mr.gain_margin_db, 1e-7) << fs;
    }
    ASSERT_EQ(mc.phase_margin_deg.has_value(), mr.phase_margin_deg.has_value()) << fs;
    if (mr.phase_margin_deg) {
      EXPECT_NEAR(*mc.phase_margin_deg, *mr.phase_margin_deg, 1e-7) << fs;
    }
    EXPECT_NEAR(mc.modulus_margin, mr.modulus_margin, 1e-9) << fs;
    EXPECT_EQ(mc.closed_loop_stable, mr.closed_loop_stable) << fs;
    EXPECT_NEAR(mc.max_pole_radius, mr.max_pole_radius, 1e-9) << fs;
  }
}

}  // namespace
}  // namespace balancing_test
}  // namespace sysid
