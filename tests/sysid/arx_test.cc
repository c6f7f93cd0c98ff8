// Tests of IdentifyArx (sysid/arx.h).
#include "sysid/arx.h"

#include <gtest/gtest.h>

#include "util/test_util.h"

namespace sysid {
namespace arx_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::MaxRelativeResponseError;
using flapkit_test::WhiteNoise;

// Noise-free data from an ARX system satisfy the ARX equation exactly, so least squares
// recovers the coefficients up to rounding (measured ~1e-13); the issue asks for 1e-8.
constexpr double kExactTol = 1e-8;

// y(k) = 1.5 y(k-1) - 0.7 y(k-2) + 0.4 u(k-1) + 0.25 u(k-2): a = (-1.5, 0.7), b = (0.4, 0.25).
Eigen::VectorXd SimulateArx(const Eigen::VectorXd& u) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(u.size());
  for (Eigen::Index k = 2; k < u.size(); ++k) {
    y(k) = 1.5 * y(k - 1) - 0.7 * y(k - 2) + 0.4 * u(k - 1) + 0.25 * u(k - 2);
  }
  return y;
}

// Orders na, nb and delay nk, no detrending (the records here have no offsets to remove).
ArxOptions Orders(int na, int nb, int nk) {
  ArxOptions opt;
  opt.na = na;
  opt.nb = nb;
  opt.nk = nk;
  opt.detrend = false;
  return opt;
}

TEST(ArxTest, RecoversCoefficientsAndResponseFromNoiseFreeData) {
  const Eigen::VectorXd u = WhiteNoise(5000, 1.0, 11);
  const Eigen::VectorXd y = SimulateArx(u);
  const ArxResult r = IdentifyArx(u, y, 1000.0, Orders(2, 2, 1));
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_NEAR(r.a(0), -1.5, kExactTol);
  EXPECT_NEAR(r.a(1), 0.7, kExactTol);
  EXPECT_NEAR(r.b(0), 0.4, kExactTol);
  EXPECT_NEAR(r.b(1), 0.25, kExactTol);
  // Independent reference: the transfer function (0.4 z + 0.25) / (z^2 - 1.5 z + 0.7).
  StateSpace ref;
  ref.A.resize(2, 2);
  ref.A << 1.5, -0.7, 1.0, 0.0;
  ref.B.resize(2);
  ref.B << 1.0, 0.0;
  ref.C.resize(2);
  ref.C << 0.4, 0.25;
  ref.D = 0.0;
  ref.sample_rate_hz = 1000.0;
  EXPECT_LT(MaxRelativeResponseError(r.model, ref, 0.5, 499.0), kExactTol);
  EXPECT_FALSE(r.stabilized);
}

TEST(ArxTest, DirectFeedthroughWithZeroDelay) {
  // y(k) = 0.5 y(k-1) + 2 u(k) - 0.3 u(k-1): nk = 0 gives D = 2. (Regression: the first version
  // used -u(k-1), whose zero cancels the pole, y = 2 u, so the regressors were dependent and
  // only rounding let the Release build pass.)
  const Eigen::VectorXd u = WhiteNoise(3000, 1.0, 5);
  Eigen::VectorXd y(u.size());
  y(0) = 2 * u(0);
  for (Eigen::Index k = 1; k < u.size(); ++k) y(k) = 0.5 * y(k - 1) + 2 * u(k) - 0.3 * u(k - 1);
  const ArxResult r = IdentifyArx(u, y, 1.0, Orders(1, 2, 0));
  EXPECT_NEAR(r.model.D, 2.0, kExactTol);
  EXPECT_NEAR(r.model.DcGain(), (2.0 - 0.3) / (1.0 - 0.5), kExactTol);
}

TEST(ArxTest, UnstableEstimateIsStabilisedUnlessAllowed) {
  // An unstable ARX system y(k) = 1.02 y(k-1) + u(k-1) over a short record.
  const Eigen::VectorXd u = WhiteNoise(400, 1.0, 2);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(u.size());
  for (Eigen::Index k = 1; k < u.size(); ++k) y(k) = 1.02 * y(k - 1) + u(k - 1);
  ArxOptions opt = Orders(1, 1, 1);  // nk = 1, the default
  const ArxResult st = IdentifyArx(u, y, 1.0, opt);
  EXPECT_TRUE(st.stabilized);
  EXPECT_NEAR(st.max_pole_radius_before, 1.02, 1e-9);
  EXPECT_LT(st.model.MaxPoleRadius(), 1.0);
  // Reflection: 1.02 -> 1/1.02.
  EXPECT_NEAR(st.model.MaxPoleRadius(), 1.0 / 1.02, 1e-9);
  opt.stabilize = false;
  const ArxResult raw = IdentifyArx(u, y, 1.0, opt);
  EXPECT_FALSE(raw.stabilized);
  EXPECT_NEAR(raw.model.MaxPoleRadius(), 1.02, 1e-9);
}

TEST(ArxTest, RejectsBadOptionsAndData) {
  const Eigen::VectorXd u = WhiteNoise(100, 1.0, 1);
  ArxOptions opt;
  opt.na = 2;
  opt.nb = 0;
  EXPECT_THROW(IdentifyArx(u, u, 1.0, opt), std::invalid_argument);
  opt.nb = 60;
  EXPECT_THROW(IdentifyArx(u, u, 1.0, opt), std::invalid_argument);  // too short
  opt.nb = 2;
  EXPECT_THROW(IdentifyArx(Eigen::VectorXd::Constant(100, 3.0), u, 1.0, opt),
               std::invalid_argument);  // constant input
}

TEST(ArxTest, TransferFunctionRealisation) {
  // (1 + 2 z^-1) / (1 - 0.5 z^-1) = 1 + 2.5 z^-1 / (1 - 0.5 z^-1): D = 1, pole 0.5.
  Eigen::VectorXd num(2), den(2);
  num << 1.0, 2.0;
  den << 1.0, -0.5;
  const StateSpace s = TransferFunctionToStateSpace(num, den, 1.0);
  EXPECT_DOUBLE_EQ(s.D, 1.0);
  const std::complex<double> z = std::polar(1.0, 0.3);
  const std::complex<double> expect = (1.0 + 2.0 / z) / (1.0 - 0.5 / z);
  EXPECT_NEAR(std::abs(s.Evaluate(0.3 / (2 * M_PI)) - expect), 0.0, 1e-14);
}

}  // namespace
}  // namespace arx_test
}  // namespace sysid
