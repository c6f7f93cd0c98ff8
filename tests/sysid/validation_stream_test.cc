// ValidateModel makes one pass over the record in chunks, with shifted sums for the correlation
// tests and the initial state's fit from the normal equations (issue 15, item 8). The
// reference here is the definition computed the direct way on the whole residual: simulate,
// subtract, WhitenessTest, InputCorrelationTest, LeastSquaresInitialState with its explicit
// free response, FitPercent.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "sysid/state_space.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace sysid {
namespace validation_stream_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::WhiteNoise;

// Both ways compute the same sums in other orders: rounding only (1e-16 per term, summed over
// 10,000 samples); the fit from the initial state goes through the normal equations
// (||e||^2 - 2 x0'h + x0'S x0), whose cancellation costs about 1e-15 ||e||^2.
constexpr double kCorrelationTol = 1e-12;
constexpr double kFitTol = 1e-8;  // percentage points
constexpr double kStateTol = 1e-8;

void ExpectSameTest(const CorrelationTest& got, const CorrelationTest& want) {
  ASSERT_EQ(got.lags, want.lags);
  ASSERT_EQ(got.correlation.size(), want.correlation.size());
  for (size_t k = 0; k < want.correlation.size(); ++k) {
    EXPECT_NEAR(got.correlation[k], want.correlation[k], kCorrelationTol) << "lag " << want.lags[k];
  }
  EXPECT_DOUBLE_EQ(got.bound, want.bound);
  EXPECT_EQ(got.outside, want.outside);
  EXPECT_NEAR(got.max_abs, want.max_abs, kCorrelationTol);
}

// A real modal form (2 x 2 blocks [[a, -b], [b, a]] and a 1 x 1 block), as identification
// returns: the validation follows each block's part of the initial state only while its mode
// is above 1e-13 of its start (50, 290 and 3,000 samples here).
StateSpace ModalModel() {
  StateSpace m;
  m.A = Eigen::MatrixXd::Zero(5, 5);
  const double r1 = 0.99, t1 = 0.1, r2 = 0.9, t2 = 0.5;
  m.A.block(0, 0, 2, 2) << r1 * std::cos(t1), -r1 * std::sin(t1), r1 * std::sin(t1),
      r1 * std::cos(t1);
  m.A.block(2, 2, 2, 2) << r2 * std::cos(t2), -r2 * std::sin(t2), r2 * std::sin(t2),
      r2 * std::cos(t2);
  m.A(4, 4) = 0.5;
  m.B = Eigen::VectorXd(5);
  m.B << 0.3, -0.2, 0.5, 0.1, 1.0;
  m.C = Eigen::RowVectorXd(5);
  m.C << 0.4, 0.25, -0.3, 0.6, 0.2;
  m.D = 0.05;
  m.sample_rate_hz = 1000.0;
  return m;
}

// A record that starts away from rest, with coloured output noise and an offset of 3 in y: the
// residual's mean (about 3) is far from zero, which the shifted sums must remove exactly.
TEST(ValidationStreamTest, OnePassEqualsTheDirectDefinitions) {
  for (const StateSpace& p : {AppendixPlant(), ModalModel()}) {
    for (long N : {30L, 4096L, 10007L}) {
      SCOPED_TRACE(N);
      SCOPED_TRACE(p.order());
      const Eigen::VectorXd u = WhiteNoise(N, 1.0, 21);
      Eigen::VectorXd x0 = Eigen::VectorXd::Zero(p.order());
      x0(0) = 0.5;
      x0(2) = -0.3;
      x0(3) = 0.2;
      Eigen::VectorXd noise = WhiteNoise(N, 0.05, 22);
      for (long k = N - 1; k > 0; --k) noise(k) += 0.8 * noise(k - 1);
      const Eigen::VectorXd y = Simulate(p, u, x0) + noise + Eigen::VectorXd::Constant(N, 3.0);
      // Without detrending the validation sees u and y as they are (scaled by powers of two,
      // which change no correlation and no fit).
      const ValidationReport r = ValidateModel(p, u, y, /*detrend=*/false);

      const Eigen::VectorXd y_hat = Simulate(p, u);
      const Eigen::VectorXd e = y - y_hat;
      Eigen::VectorXd free;
      const Eigen::VectorXd x0_ls = LeastSquaresInitialState(p, e, &free);
      EXPECT_NEAR(r.fit_percent, FitPercent(y, y_hat), kFitTol);
      EXPECT_NEAR(r.fit_percent_x0, FitPercent(y, y_hat + free), kFitTol);
      EXPECT_LT((r.x0 - x0_ls).norm(), kStateTol * x0_ls.norm());
      EXPECT_NEAR(r.rms_error, std::sqrt(e.squaredNorm() / static_cast<double>(N)),
                  1e-12 * r.rms_error);
      ExpectSameTest(r.whiteness, WhitenessTest(e, 25));
      ExpectSameTest(r.input_correlation, InputCorrelationTest(e, u, 25));
    }
  }
}

// With detrending both signals lose their means first, as identification does.
TEST(ValidationStreamTest, DetrendedRecordEqualsTheDirectDefinitions) {
  const StateSpace p = AppendixPlant();
  const long N = 9000;
  const Eigen::VectorXd u = WhiteNoise(N, 1.0, 31) + Eigen::VectorXd::Constant(N, 0.7);
  const Eigen::VectorXd y = Simulate(p, u) + WhiteNoise(N, 0.1, 32);
  const ValidationReport r = ValidateModel(p, u, y, /*detrend=*/true);
  const Eigen::VectorXd ud = u.array() - u.mean(), yd = y.array() - y.mean();
  const Eigen::VectorXd y_hat = Simulate(p, ud);
  const Eigen::VectorXd e = yd - y_hat;
  Eigen::VectorXd free;
  LeastSquaresInitialState(p, e, &free);
  EXPECT_NEAR(r.fit_percent, FitPercent(yd, y_hat), kFitTol);
  EXPECT_NEAR(r.fit_percent_x0, FitPercent(yd, y_hat + free), kFitTol);
  ExpectSameTest(r.whiteness, WhitenessTest(e, 25));
  ExpectSameTest(r.input_correlation, InputCorrelationTest(e, ud, 25));
}

TEST(ValidationStreamTest, TooShortARecordIsRefused) {
  const StateSpace p = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(25, 1.0, 41);
  EXPECT_THROW(ValidateModel(p, u, u), std::invalid_argument);
  EXPECT_THROW(ValidateModel(p, u, Eigen::VectorXd(24)), std::invalid_argument);
}

}  // namespace
}  // namespace validation_stream_test
}  // namespace sysid
