// Tests of the Gramian factors, Hankel singular values and model reduction
// (sysid/balanced_truncation.h).
#include "sysid/balanced_truncation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "sysid/csv.h"
#include "sysid/frequency_response.h"
#include "sysid/subspace.h"
#include "util/test_util.h"

namespace sysid {
namespace balanced_truncation_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// A random stable n-state system: real modal blocks with pole radii in [0.3, 0.995] and angles in
// (0, pi), B and C entries scaled by `decay`^k so that the Hankel singular values spread over
// many decades, made dense by a random orthogonal similarity. Fixed seed.
StateSpace RandomStable(int n, uint64_t seed, double decay = 0.7) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  StateSpace s;
  s.sample_rate_hz = 10000.0;
  s.A = MatrixXd::Zero(n, n);
  s.B.resize(n);
  s.C.resize(n);
  for (int i = 0; i < n; i += 2) {
    const double r = 0.3 + 0.695 * U(gen), th = M_PI * (0.01 + 0.98 * U(gen));
    if (i + 1 < n) {
      s.A(i, i) = s.A(i + 1, i + 1) = r * std::cos(th);
      s.A(i, i + 1) = -r * std::sin(th);
      s.A(i + 1, i) = r * std::sin(th);
    } else {
      s.A(i, i) = r * (U(gen) < 0.5 ? 1 : -1);
    }
  }
  for (int i = 0; i < n; ++i) {
    s.B(i) = N(gen) * std::pow(decay, i / 2);
    s.C(i) = N(gen) * std::pow(decay, i / 2);
  }
  s.D = N(gen);
  MatrixXd R(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) R(i, j) = N(gen);
  const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(R).householderQ();
  s.A = Q.transpose() * s.A * Q;
  s.B = Q.transpose() * s.B;
  s.C = s.C * Q;
  return s;
}

// Independent reference: the Gramians in 80-bit long double by the (unfactored) squared Smith
// iteration P <- P + A_k P A_k^T, then long-double Cholesky factors and a long-double SVD.
// Long double carries 3 more digits than double, and the method shares no code with the
// factored iteration under test.
VectorXd ReferenceHankelSingularValues(const StateSpace& s) {
  using ML = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const int n = s.order();
  auto gramian = [n](ML A, ML b) {
    ML P = b * b.transpose();
    for (int k = 0; k < 64; ++k) {
      const ML add = A * P * A.transpose();
      P += add;
      A = A * A;
      if (add.norm() < 1e-30L * P.norm()) break;
    }
    (void)n;
    return P;
  };
  const ML A = s.A.cast<long double>();
  const ML P = gramian(A, s.B.cast<long double>());
  const ML Q = gramian(A.transpose(), s.C.transpose().cast<long double>());
  const ML Lp = Eigen::LLT<ML>(P).matrixL();
  const ML Lq = Eigen::LLT<ML>(Q).matrixL();
  Eigen::JacobiSVD<ML> svd(Lq.transpose() * Lp);
  return svd.singularValues().cast<double>();
}

double MaxAbsError(const StateSpace& a, const StateSpace& b, int points = 20000) {
  const FrequencyEvaluator ea(a), eb(b);
  double worst = 0;
  for (int k = 0; k < points; ++k) {
    const double f = 0.5 * a.sample_rate_hz * (k + 0.5) / points;
    worst = std::max(worst, std::abs(ea.AtHz(f) - eb.AtHz(f)));
  }
  return worst;
}

TEST(GramianTest, FactorSolvesTheLyapunovEquation) {
  const StateSpace s = RandomStable(20, 1);
  const MatrixXd L = ControllabilityGramianFactor(s.A, s.B);
  const MatrixXd P = L * L.transpose();
  const MatrixXd residual = s.A * P * s.A.transpose() + s.B * s.B.transpose() - P;
  EXPECT_LT(residual.norm() / P.norm(), 1e-14);
}

TEST(GramianTest, UnstableModelHasNoGramian) {
  MatrixXd A = MatrixXd::Identity(2, 2) * 1.01;
  EXPECT_THROW(ControllabilityGramianFactor(A, MatrixXd::Ones(2, 1)), std::invalid_argument);
}

TEST(HankelSingularValuesTest, AgreeWithLongDoubleReferenceFor48States) {
  // Issue: "agree with an independent accurate computation to 1e-9 relative for every value
  // above 1e-8 of the largest".
  for (uint64_t seed : {11u, 12u, 13u}) {
    const StateSpace s = RandomStable(48, seed);
    const VectorXd h = HankelSingularValues(s);
    const VectorXd ref = ReferenceHankelSingularValues(s);
    int checked = 0;
    for (int i = 0; i < 48; ++i) {
      if (ref(i) < 1e-8 * ref(0)) break;
      EXPECT_NEAR(h(i) / ref(i), 1.0, 1e-9) << "seed " << seed << ", value " << i;
      ++checked;
    }
    EXPECT_GT(checked, 20) << "the test system should spread its values over decades";
    EXPECT_LT(ref(47), 1e-6 * ref(0));
  }
}

// HankelSingularValues runs both Gramian iterations in one loop with shared powers of A, and
// multiplies by the triangular factor once it is square (balanced_truncation.cc). The Lyapunov
// residuals of the factors it would form are checked above; here the loop's ends: a model
// whose observability iteration converges much later than its controllability one (C excites
// only the slowest mode) still agrees with the long-double reference, an unstable model is
// refused like ControllabilityGramianFactor refuses it, and C = 0 gives zeros.
TEST(HankelSingularValuesTest, IterationsOfDifferentLengthsAndTheEdges) {
  StateSpace s;
  s.A = MatrixXd::Zero(3, 3);
  s.A.diagonal() << 0.999, 0.5, 0.1;
  s.B.resize(3);
  s.B << 0.0, 1.0, 1.0;  // the slow mode is not controllable
  s.C.resize(3);
  s.C << 1.0, 0.0, 0.0;  // and only the slow mode is observed
  s.D = 0.0;
  s.sample_rate_hz = 1000.0;
  // A diagonal: the Gramians are P_ij = b_i b_j / (1 - a_i a_j), Q likewise; here P has no
  // entry in the slow state and Q only there, so P Q = 0 and every value is 0.
  VectorXd h = HankelSingularValues(s);
  ASSERT_EQ(h.size(), 3);
  EXPECT_LT(h.maxCoeff(), 1e-12);
  s.B << 1.0, 1.0, 1.0;
  h = HankelSingularValues(s);
  const VectorXd ref = ReferenceHankelSingularValues(s);
  // Q has one entry, Q_11 = 1 / (1 - 0.999^2): P Q has rank one, sigma_1^2 = P_11 Q_11 with
  // P_11 = 1 / (1 - 0.999^2) too, so sigma_1 = 1 / (1 - 0.999^2).
  EXPECT_NEAR(h(0) / ref(0), 1.0, 1e-9);
  EXPECT_NEAR(h(0), 1.0 / (1.0 - 0.999 * 0.999), 1e-9 * h(0));
  EXPECT_LT(h(1), 1e-9 * h(0));
  // C on the fast modes only: the observability iteration converges in a few doublings, the
  // controllability one (B on the slow mode) needs about ten more; stopping both at the first
  // would truncate P.
  // Q is singular here (the slow mode is unobservable), which the Cholesky-based reference
  // cannot factor: the closed form instead, with A diagonal, P_ij = b_i b_j / (1 - a_i a_j),
  // Q_ij = c_i c_j / (1 - a_i a_j), sigma = sqrt(eig(P Q)).
  s.C << 0.0, 1.0, 1.0;
  h = HankelSingularValues(s);
  MatrixXd P(3, 3), Q(3, 3);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double den = 1.0 - s.A(i, i) * s.A(j, j);
      P(i, j) = s.B(i) * s.B(j) / den;
      Q(i, j) = s.C(i) * s.C(j) / den;
    }
  }
  Eigen::VectorXd closed = Eigen::EigenSolver<MatrixXd>(P * Q).eigenvalues().real();
  std::sort(closed.data(), closed.data() + 3, std::greater<double>());
  EXPECT_NEAR(h(0), std::sqrt(closed(0)), 1e-12 * h(0));
  EXPECT_NEAR(h(1), std::sqrt(closed(1)), 1e-9 * h(0));
  s.C.setZero();
  EXPECT_EQ(HankelSingularValues(s), VectorXd::Zero(3));
  s.A(0, 0) = 1.01;
  s.C << 1.0, 1.0, 1.0;
  EXPECT_THROW(HankelSingularValues(s), std::invalid_argument);
}

TEST(BalancedTruncationTest, ErrorBoundHoldsOnADenseGrid) {
  for (uint64_t seed : {21u, 22u, 23u, 24u}) {
    const StateSpace s = RandomStable(30, seed);
    for (int r : {2, 6, 12}) {
      ReduceOptions opt;
      opt.order = r;
      const ReduceResult red = ReduceModel(s, opt);
      ASSERT_EQ(red.status, ReduceStatus::kSuccess) << red.message;
      EXPECT_EQ(red.model.order(), r);
      EXPECT_LT(red.model.MaxPoleRadius(), 1.0);
      const double err = MaxAbsError(s, red.model);
      EXPECT_LE(err, red.error_bound * (1 + 1e-9)) << "seed " << seed << " order " << r;
      // The error is at least the first discarded value (a lower bound for any reduction).
      EXPECT_GE(err, red.hankel_singular_values(r) * (1 - 1e-6));
    }
  }
}

TEST(BalancedTruncationTest, MatchDcKeepsTheDcGain) {
  const StateSpace s = RandomStable(24, 31);
  ReduceOptions opt;
  opt.order = 5;
  opt.method = ReductionMethod::kMatchDc;
  const ReduceResult red = ReduceModel(s, opt);
  ASSERT_EQ(red.status, ReduceStatus::kSuccess);
  EXPECT_NEAR(red.model.DcGain(), s.DcGain(), 1e-10 * std::abs(s.DcGain()));
  EXPECT_LE(MaxAbsError(s, red.model), red.error_bound * (1 + 1e-9));
  opt.method = ReductionMethod::kBalanced;
  const ReduceResult plain = ReduceModel(s, opt);
  EXPECT_GT(std::abs(plain.model.DcGain() - s.DcGain()), 1e-8);
}

// Issue 16: a model with no stable part ran a JacobiSVD on an empty block (RealBasis of the
// stable part's zero columns) and crashed. With every pole unstable, any --order below the
// model's order is below the unstable part: bad input, for each method and with --band.
TEST(BalancedTruncationTest, ModelWithNoStablePartIsRejectedNotCrashed) {
  StateSpace diag;
  diag.sample_rate_hz = 1000;
  diag.A = Eigen::MatrixXd::Zero(3, 3);
  diag.A.diagonal() << 2.0, 3.0, 1.5;
  diag.B = Eigen::VectorXd::Ones(3);
  diag.C.resize(3);
  diag.C << 1.0, -0.5, 0.25;
  diag.D = 0.0;
  StateSpace osc;  // |p| = 2 at +-0.7 rad/sample
  osc.sample_rate_hz = 1000;
  osc.A.resize(2, 2);
  osc.A << 2 * std::cos(0.7), -2 * std::sin(0.7), 2 * std::sin(0.7), 2 * std::cos(0.7);
  osc.B.resize(2);
  osc.B << 1.0, 0.0;
  osc.C.resize(2);
  osc.C << 0.3, 0.2;
  osc.D = 0.1;
  for (const auto& [model, order] : {std::make_pair(diag, 2), std::make_pair(diag, 1),
                                     std::make_pair(osc, 1)}) {
    for (int variant = 0; variant < 3; ++variant) {
      ReduceOptions opt;
      opt.order = order;
      if (variant == 1) opt.method = ReductionMethod::kMatchDc;
      if (variant == 2) {
        opt.band_lo_hz = 10;
        opt.band_hi_hz = 100;
      }
      try {
        ReduceModel(model, opt);
        ADD_FAILURE() << "order " << order << " variant " << variant << " accepted";
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("unstable part"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("cannot be reduced"), std::string::npos)
            << e.what();
      }
    }
  }
  // The split itself: everything in the unstable part, an empty stable part with D.
  const AdditiveSplit split = SplitStableUnstable(osc, 1.0);
  EXPECT_EQ(split.stable.order(), 0);
  EXPECT_EQ(split.unstable.order(), 2);
  EXPECT_EQ(split.stable.D, 0.1);
}

TEST(BalancedTruncationTest, UnstablePartIsKeptExactly) {
  StateSpace stable = RandomStable(12, 41);
  StateSpace unstable;
  unstable.sample_rate_hz = stable.sample_rate_hz;
  unstable.A.resize(2, 2);
  unstable.A << 1.05 * std::cos(0.3), -1.05 * std::sin(0.3), 1.05 * std::sin(0.3),
      1.05 * std::cos(0.3);
  unstable.B.resize(2);
  unstable.B << 1.0, 0.5;
  unstable.C.resize(2);
  unstable.C << 0.2, -0.1;
  unstable.D = 0.0;
  const StateSpace g = Parallel(stable, unstable);
  ReduceOptions opt;
  opt.order = 6;
  const ReduceResult red = ReduceModel(g, opt);
  ASSERT_EQ(red.status, ReduceStatus::kSuccess);
  EXPECT_EQ(red.unstable_states, 2);
  EXPECT_EQ(red.model.order(), 6);
  EXPECT_NEAR(red.model.MaxPoleRadius(), 1.05, 1e-12);
  // The stable part obeys its bound; the unstable part cancels in the difference.
  opt.order = 4;
  const ReduceResult stable_only = ReduceModel(stable, opt);
  EXPECT_NEAR(red.error_bound, stable_only.error_bound, 1e-9 * stable_only.error_bound);
  EXPECT_LE(MaxAbsError(g, red.model), red.error_bound * (1 + 1e-6));
  opt.order = 1;
  EXPECT_THROW(ReduceModel(g, opt), std::invalid_argument);
}

TEST(BalancedTruncationTest, SplitReproducesTheModel) {
  // A stable part plus poles at 1.2 and 1.1 e^{+-0.5j}, mixed by an orthogonal similarity.
  StateSpace u = RandomStable(3, 52);
  u.A = Eigen::MatrixXd::Zero(3, 3);
  u.A(0, 0) = 1.2;
  u.A(1, 1) = u.A(2, 2) = 1.1 * std::cos(0.5);
  u.A(1, 2) = -1.1 * std::sin(0.5);
  u.A(2, 1) = 1.1 * std::sin(0.5);
  u.D = 0.0;
  StateSpace g = Parallel(RandomStable(10, 51), u);
  const Eigen::MatrixXd Q =
      Eigen::HouseholderQR<Eigen::MatrixXd>(Eigen::MatrixXd::Random(13, 13)).householderQ();
  g.A = Q.transpose() * g.A * Q;
  g.B = Q.transpose() * g.B;
  g.C = g.C * Q;
  const AdditiveSplit split = SplitStableUnstable(g);
  EXPECT_EQ(split.unstable.order(), 3);
  EXPECT_EQ(split.stable.order(), 10);
  EXPECT_LT(split.stable.MaxPoleRadius(), 1.0);
  const StateSpace sum = Parallel(split.stable, split.unstable);
  for (double f : {10.0, 300.0, 2000.0, 4500.0}) {
    EXPECT_NEAR(std::abs(sum.Evaluate(f) - g.Evaluate(f)), 0.0, 1e-10 * std::abs(g.Evaluate(f)));
  }
}

TEST(BalancedTruncationTest, BandWeightingBeatsPlainTruncationInTheBand) {
  // Slow only under the sanitizers (5.7 s there, 0.6 s in Release; docs/build.md): the Release
  // suite runs it; the band-weighted reduction runs under the sanitizers in
  // ModelWithNoStablePartIsRejectedNotCrashed (with a band) and ReduceCliTest (--band 50:500).
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  // The paper's 48 -> 4 reduction, with the AFC band (about 50-500 Hz) kept accurate.
  const IoRecord rec = ReadIoCsv(flapkit_test::SourcePath("data/ident.csv"));
  SubspaceOptions so;
  so.order = 48;
  const StateSpace m48 = IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, so).model;
  ReduceOptions opt;
  opt.order = 4;
  const ReduceResult plain = ReduceModel(m48, opt);
  opt.band_lo_hz = 50.0;
  opt.band_hi_hz = 500.0;
  const ReduceResult band = ReduceModel(m48, opt);
  ASSERT_EQ(band.status, ReduceStatus::kSuccess) << band.message;
  EXPECT_LT(band.model.MaxPoleRadius(), 1.0);
  auto band_error = [&](const StateSpace& r) {
    double worst = 0;
    for (double f : LogGrid(50.0, 500.0, 400)) {
      const auto g = m48.Evaluate(f);
      worst = std::max(worst, std::abs(r.Evaluate(f) - g) / std::abs(g));
    }
    return worst;
  };
  const double e_plain = band_error(plain.model), e_band = band_error(band.model);
  EXPECT_LT(e_band, 0.5 * e_plain) << "band " << e_band << " plain " << e_plain;
}

TEST(BalancedTruncationTest, RejectsBadOptions) {
  const StateSpace s = RandomStable(8, 61);
  ReduceOptions opt;
  opt.order = 8;
  EXPECT_THROW(ReduceModel(s, opt), std::invalid_argument);
  opt.order = 0;
  EXPECT_THROW(ReduceModel(s, opt), std::invalid_argument);
  opt.order = 3;
  opt.band_lo_hz = 500;
  opt.band_hi_hz = 50;
  EXPECT_THROW(ReduceModel(s, opt), std::invalid_argument);
  opt.band_lo_hz = 50;
  opt.band_hi_hz = 6000;  // above Nyquist (5 kHz)
  EXPECT_THROW(ReduceModel(s, opt), std::invalid_argument);
}

}  // namespace
}  // namespace balanced_truncation_test
}  // namespace sysid
