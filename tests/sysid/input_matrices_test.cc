// Tests of the B, D least squares, the modal fit and pole reflection (sysid/input_matrices.h).
#include "sysid/input_matrices.h"

#include <gtest/gtest.h>

#include "internal/hankel_gram.h"
#include "util/test_util.h"

namespace sysid {
namespace input_matrices_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::MaxRelativeResponseError;
using flapkit_test::WhiteNoise;

TEST(InputMatricesTest, RecoversBAndDExactlyFromNoiseFreeData) {
  StateSpace p = AppendixPlant();
  p.D = 0.3;
  const auto [u, y] = flapkit_test::WhiteNoiseResponse(p, 5000, 1);
  InputMatricesOptions opt;
  opt.burn_in = 0;  // data start from rest
  const InputMatricesResult r = EstimateInputMatrices(p.A, p.C, u, y, opt);
  EXPECT_LT((r.B - p.B).norm() / p.B.norm(), 1e-10);
  EXPECT_NEAR(r.D, 0.3, 1e-10);
  StateSpace q = p;
  q.B = r.B;
  q.D = r.D;
  EXPECT_LT((Simulate(q, u) - y).cwiseAbs().maxCoeff(), 1e-10 * y.cwiseAbs().maxCoeff());
}

TEST(InputMatricesTest, ModalFitSpansTheSameModels) {
  // With the plant's own poles the modal fit reproduces the plant's response exactly.
  const StateSpace p = AppendixPlant();
  const auto [u, y] = flapkit_test::WhiteNoiseResponse(p, 5000, 2);
  InputMatricesOptions opt;
  opt.burn_in = 0;
  ModalFitResult r = FitWithFixedPoles(p.Poles(), u, y, opt);
  r.model.sample_rate_hz = p.sample_rate_hz;
  EXPECT_LT(MaxRelativeResponseError(r.model, p, 1.0, 4999.0), 1e-9);
  // Real modal form: tridiagonal A with the same eigenvalues.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (std::abs(i - j) > 1) {
        EXPECT_EQ(r.model.A(i, j), 0.0);
      }
}

TEST(InputMatricesTest, BurnInRemovesAnUnknownInitialState) {
  const StateSpace p = AppendixPlant();
  const Eigen::VectorXd u = WhiteNoise(20000, 1.0, 3);
  Eigen::VectorXd x0(4);
  x0 << 3.0, -2.0, 1.0, 4.0;
  const Eigen::VectorXd y = Simulate(p, u, x0);
  ModalFitResult r = FitWithFixedPoles(p.Poles(), u, y);  // default burn-in
  r.model.sample_rate_hz = p.sample_rate_hz;
  EXPECT_GT(r.burn_in, 0);
  // The initial state has decayed to 1e-6 of its size by the end of the burn-in.
  EXPECT_LT(MaxRelativeResponseError(r.model, p, 1.0, 4999.0), 1e-5);
}

TEST(InputMatricesTest, ReflectionMovesPolesInsideAndKeepsMagnitudeShape) {
  Eigen::VectorXcd poles(3);
  poles << std::complex<double>(1.1, 0.2), std::complex<double>(1.1, -0.2), 0.5;
  Eigen::VectorXcd moved = poles;
  EXPECT_EQ(ReflectPoles(moved, 1.0 - 1e-6), 2);
  EXPECT_NEAR(std::abs(moved(0) - 1.0 / std::conj(poles(0))), 0.0, 1e-15);
  EXPECT_EQ(moved(2), poles(2));
  // |e^{jw} - p| / |e^{jw} - 1/conj(p)| = |p| at every frequency.
  for (double w : {0.1, 1.0, 2.5}) {
    const std::complex<double> z = std::polar(1.0, w);
    EXPECT_NEAR(std::abs(z - poles(0)) / std::abs(z - moved(0)), std::abs(poles(0)), 1e-12);
  }
  Eigen::VectorXcd on_circle(1);
  on_circle << std::polar(1.0, 0.3);
  ReflectPoles(on_circle, 0.999);
  EXPECT_NEAR(std::abs(on_circle(0)), 0.999, 1e-15);
}

TEST(InputMatricesTest, SchurReflectionHasTheReflectedEigenvalues) {
  Eigen::MatrixXd A(3, 3);
  A << 1.0, 0.5, 0.0, -0.5, 1.0, 0.1, 0.0, 0.0, -1.2;  // eigenvalues 1 +- 0.5j, -1.2
  const StabilizeResult r = StabilizeByReflection(A, 1.0 - 1e-6);
  EXPECT_EQ(r.reflected, 3);
  Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(r.A, false).eigenvalues();
  std::vector<double> radii;
  for (int i = 0; i < 3; ++i) radii.push_back(std::abs(ev(i)));
  std::sort(radii.begin(), radii.end());
  EXPECT_NEAR(radii[0], 1.0 / 1.2, 1e-12);
  EXPECT_NEAR(radii[1], 1.0 / std::sqrt(1.25), 1e-12);
  EXPECT_NEAR(radii[2], 1.0 / std::sqrt(1.25), 1e-12);
  EXPECT_LT((r.U.transpose() * r.U - Eigen::MatrixXd::Identity(3, 3)).norm(), 1e-14);
}

TEST(HankelGramTest, MatchesTheDefinition) {
  const Eigen::VectorXd x = WhiteNoise(5000, 1.0, 8), y = WhiteNoise(5000, 1.0, 9);
  const int rows = 7;
  const Eigen::Index cols = 5000 - rows + 1;
  const Eigen::MatrixXd G = internal::HankelGram(x, y, rows, cols);
  const Eigen::MatrixXd S = internal::HankelGram(x, x, rows, cols, true);
  Eigen::MatrixXd X(rows, cols), Y(rows, cols);
  for (int a = 0; a < rows; ++a) {
    X.row(a) = x.segment(a, cols).transpose();
    Y.row(a) = y.segment(a, cols).transpose();
  }
  EXPECT_LT((G - X * Y.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((S - X * X.transpose()).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace input_matrices_test
}  // namespace sysid
