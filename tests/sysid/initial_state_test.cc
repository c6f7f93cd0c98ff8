// The initial state (issue 15, item 4): the B, D fits estimate x0 instead of wasting a burn-in
// (sysid/input_matrices.h), and validation reports the fit from the least-squares initial state
// next to the zero-state one (sysid/validation.h).
#include <gtest/gtest.h>

#include <cmath>

#include "sysid/input_matrices.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace sysid {
namespace initial_state_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::MaxRelativeResponseError;
using flapkit_test::WhiteNoise;

Eigen::VectorXd X0() {
  Eigen::VectorXd x0(4);
  x0 << 3.0, -2.0, 1.0, 4.0;
  return x0;
}

// 600 samples of a record that does not start from rest: with a burn-in the fit is biased by
// the transient (the slowest pole, 0.9835, needs 830 samples to decay to 1e-6, more than the
// record, so the burn-in is capped at 5 %); with x0 estimated it is exact.
TEST(InitialStateTest, ModalFitEstimatesTheInitialStateOfAShortRecord) {
  const StateSpace p = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(600, 1.0, 3);
  const Eigen::VectorXd y = Simulate(p, u, X0());
  InputMatricesOptions opt;
  ModalFitResult burn = FitWithFixedPoles(p.Poles(), u, y, opt);
  burn.model.sample_rate_hz = p.sample_rate_hz;
  EXPECT_GT(MaxRelativeResponseError(burn.model, p, 1.0, 4999.0), 1e-3);
  opt.estimate_x0 = true;
  ModalFitResult r = FitWithFixedPoles(p.Poles(), u, y, opt);
  r.model.sample_rate_hz = p.sample_rate_hz;
  EXPECT_EQ(r.burn_in, 0);
  EXPECT_LT(MaxRelativeResponseError(r.model, p, 1.0, 4999.0), 1e-9);
  // x0 in the modal model's coordinates reproduces the record.
  EXPECT_LT((Simulate(r.model, u, r.x0) - y).cwiseAbs().maxCoeff(), 1e-9 * y.cwiseAbs().maxCoeff());
}

TEST(InitialStateTest, GeneralFitEstimatesTheInitialState) {
  const StateSpace p = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(600, 1.0, 4);
  const Eigen::VectorXd y = Simulate(p, u, X0());
  InputMatricesOptions opt;
  opt.estimate_x0 = true;
  const InputMatricesResult r = EstimateInputMatrices(p.A, p.C, u, y, opt);
  EXPECT_LT((r.B - p.B).norm() / p.B.norm(), 1e-9);
  EXPECT_LT((r.x0 - X0()).norm() / X0().norm(), 1e-9);
}

// A slow real pole next to fast ones: each x0 regressor enters the fit only while it is alive,
// and the answer is the same as with all of them everywhere.
TEST(InitialStateTest, ModalFitWithModesOfVeryDifferentLifetimes) {
  Eigen::VectorXcd poles(5);
  poles << 0.999, 0.2, std::complex<double>(0.5, 0.3), std::complex<double>(0.5, -0.3), -0.1;
  StateSpace p;
  p.A = Eigen::MatrixXd::Zero(5, 5);
  p.A(0, 0) = 0.999;
  p.A(1, 1) = 0.2;
  p.A.block(2, 2, 2, 2) << 0.5, -0.3, 0.3, 0.5;
  p.A(4, 4) = -0.1;
  p.B = Eigen::VectorXd::Ones(5);
  p.C = Eigen::RowVectorXd::LinSpaced(5, 1.0, 2.0);
  p.D = 0.1;
  Eigen::VectorXd x0(5);
  x0 << 1, 2, 3, 4, 5;
  const Eigen::VectorXd u = WhiteNoise(20000, 1.0, 5);  // several chunks: fast modes drop out
  const Eigen::VectorXd y = Simulate(p, u, x0);
  InputMatricesOptions opt;
  opt.estimate_x0 = true;
  ModalFitResult r = FitWithFixedPoles(poles, u, y, opt);
  EXPECT_LT((Simulate(r.model, u, r.x0) - y).cwiseAbs().maxCoeff(), 1e-9 * y.cwiseAbs().maxCoeff());
  EXPECT_NEAR(r.model.D, 0.1, 1e-10);
}

TEST(InitialStateTest, LeastSquaresInitialStateRecoversAFreeResponse) {
  const StateSpace p = AppendixPlant();
  StateSpace free = p;
  free.B.setZero();
  const Eigen::VectorXd e = Simulate(free, Eigen::VectorXd::Zero(3000), X0());
  Eigen::VectorXd response;
  const Eigen::VectorXd x0 = LeastSquaresInitialState(p, e, &response);
  EXPECT_LT((x0 - X0()).norm() / X0().norm(), 1e-10);
  EXPECT_LT((response - e).cwiseAbs().maxCoeff(), 1e-10 * e.cwiseAbs().maxCoeff());
}

// Validation: the zero-state fit charges the model with the record's transient, the x0 fit
// does not (MATLAB compare's 'estimate').
TEST(InitialStateTest, ValidationReportsTheFitFromTheEstimatedInitialState) {
  const StateSpace p = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(2000, 1.0, 6);
  const Eigen::VectorXd y = Simulate(p, u, 5.0 * X0()) + WhiteNoise(2000, 0.01, 7);
  const ValidationReport r = ValidateModel(p, u, y, /*detrend=*/false);
  EXPECT_LT(r.fit_percent, 90.0);
  EXPECT_GT(r.fit_percent_x0, 98.0);
  EXPECT_LT((r.x0 - 5.0 * X0()).norm() / (5.0 * X0()).norm(), 0.02);
  // From rest the two agree to the noise.
  const ValidationReport rest = ValidateModel(p, u, Simulate(p, u), false);
  EXPECT_NEAR(rest.fit_percent, 100.0, 1e-8);
  EXPECT_NEAR(rest.fit_percent_x0, 100.0, 1e-8);
}

// The subspace identification of a short record that starts away from rest: its model now
// matches the truth (B, D with x0), and it reports the record's initial state.
TEST(InitialStateTest, SubspaceOnAShortRecordAwayFromRest) {
  const StateSpace p = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(800, 1.0, 8);
  const Eigen::VectorXd y = Simulate(p, u, X0());
  SubspaceOptions opt;
  opt.order = 4;
  opt.detrend = false;
  const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
  ASSERT_EQ(r.status, IdentifyStatus::kSuccess) << r.message;
  EXPECT_LT(MaxRelativeResponseError(r.model, p, 1.0, 4999.0), 1e-6);
  EXPECT_LT((Simulate(r.model, u, r.x0) - y).cwiseAbs().maxCoeff(), 1e-6 * y.cwiseAbs().maxCoeff());
  opt.estimate_x0 = false;  // the burn-in of before
  const IdentifyResult b = IdentifySubspace(u, y, 10000.0, opt);
  EXPECT_GT(MaxRelativeResponseError(b.model, p, 1.0, 4999.0), 1e-4);
}

}  // namespace
}  // namespace initial_state_test
}  // namespace sysid
