// FrequencyEvaluator (frequency_response.h): the modal path, the Hessenberg path and
// StateSpace::Evaluate (a dense LU of zI - A per point) must agree, and the evaluator must pick
// the Hessenberg path when the eigenvectors are ill-conditioned (a Jordan block).
//
// How each path is reached: the evaluator chooses by itself (cond(V) <= 1e6 -> modal). The
// Hessenberg path of a well-conditioned model is reached by appending an uncontrollable and
// unobservable 2 x 2 Jordan block to A (B and C zero there): the transfer function is the same,
// the eigenvector matrix is singular, so the modal path is refused.
#include "sysid/frequency_response.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace frequency_response_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;

// Agreement of two backward-stable evaluations of a well-conditioned G: measured below 1e-13 on
// these systems (the errors are eps times the condition of G(z), which stays below ~1e3 here).
constexpr double kRelTol = 1e-12;

// WithHiddenJordanBlock (util/plants.h) forces FrequencyEvaluator onto its Hessenberg path.

// A random orthogonal matrix (QR of a Gaussian matrix), fixed seed.
Eigen::MatrixXd RandomOrthogonal(int n, std::mt19937_64& rng) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(flapkit_test::GaussianMatrix(n, rng));
  return qr.householderQ();
}

// A stable random system of even order n in a random orthogonal basis (util/plants.h): n/2
// complex pole pairs with radii in [0.6, 0.995] and angles in (0.01, 3.1) rad; B and C Gaussian.
sysid::StateSpace RandomStableSystem(int n, uint64_t seed) {
  return flapkit_test::RandomStableSystem(n, seed, 10000.0, RandomOrthogonal);
}

// A defective A: a 3 x 3 Jordan block at 0.6, a pole pair 0.95 e^{+-0.3j} and a real pole at
// -0.2, in a random orthogonal basis. Its eigenvectors are (numerically) dependent.
sysid::StateSpace JordanSystem() {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 6);
  J(0, 0) = J(1, 1) = J(2, 2) = 0.6;
  J(0, 1) = J(1, 2) = 1.0;
  J(3, 3) = J(4, 4) = 0.95 * std::cos(0.3);
  J(3, 4) = -0.95 * std::sin(0.3);
  J(4, 3) = 0.95 * std::sin(0.3);
  J(5, 5) = -0.2;
  std::mt19937_64 rng(2024);
  const Eigen::MatrixXd Q = RandomOrthogonal(6, rng);
  sysid::StateSpace s;
  s.A = Q * J * Q.transpose();
  s.B.resize(6);
  s.B << 1.0, -0.5, 0.25, 0.3, -0.7, 0.2;
  s.C.resize(6);
  s.C << 0.4, 0.1, -0.9, 0.6, 0.2, -0.3;
  s.D = 0.0;
  s.sample_rate_hz = 10000.0;
  return s;
}

// The grid: log-spaced from 0.1 Hz to Nyquist, plus every pole frequency (the points where G
// is largest and the paths are most likely to differ).
std::vector<double> TestGrid(const sysid::StateSpace& s) {
  std::vector<double> hz = sysid::LogGrid(0.1, 0.5 * s.sample_rate_hz, 2000);
  const Eigen::VectorXcd p = s.Poles();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (p(i).imag() > 0) hz.push_back(std::arg(p(i)) * s.sample_rate_hz / (2 * M_PI));
  }
  return hz;
}

double MaxRelDiff(const Eigen::VectorXcd& a, const Eigen::VectorXcd& ref) {
  double worst = 0.0;
  for (Eigen::Index k = 0; k < ref.size(); ++k) {
    worst = std::max(worst, std::abs(a(k) - ref(k)) / std::abs(ref(k)));
  }
  return worst;
}

Eigen::VectorXcd DenseLu(const sysid::StateSpace& s, const std::vector<double>& hz) {
  Eigen::VectorXcd g(static_cast<Eigen::Index>(hz.size()));
  for (size_t k = 0; k < hz.size(); ++k) g(static_cast<Eigen::Index>(k)) = s.Evaluate(hz[k]);
  return g;
}

// Modal path, Hessenberg path and dense LU on one well-conditioned system.
void ExpectThreeWayAgreement(const sysid::StateSpace& s) {
  const std::vector<double> hz = TestGrid(s);
  const sysid::FrequencyEvaluator modal(s);
  const sysid::FrequencyEvaluator hessenberg(WithHiddenJordanBlock(s));
  ASSERT_TRUE(modal.modal());
  ASSERT_FALSE(hessenberg.modal());
  const Eigen::VectorXcd lu = DenseLu(s, hz);
  const Eigen::VectorXcd gm = modal.AtHz(hz), gh = hessenberg.AtHz(hz);
  EXPECT_LT(MaxRelDiff(gm, lu), kRelTol);
  EXPECT_LT(MaxRelDiff(gh, lu), kRelTol);
  EXPECT_LT(MaxRelDiff(gm, gh), kRelTol);
  // The vector form is the scalar form point by point.
  for (size_t k = 0; k < hz.size(); k += 97) {
    EXPECT_EQ(gm(static_cast<Eigen::Index>(k)), modal.AtHz(hz[k]));
    EXPECT_EQ(gh(static_cast<Eigen::Index>(k)), hessenberg.AtHz(hz[k]));
  }
}

TEST(FrequencyEvaluatorTest, AppendixPlantModalHessenbergAndDenseLuAgree) {
  ExpectThreeWayAgreement(AppendixPlant());
}

TEST(FrequencyEvaluatorTest, RandomStable48StateSystemModalHessenbergAndDenseLuAgree) {
  // Slow only under the sanitizers (8.8 s there, 0.5 s in Release; docs/build.md): the Release
  // suite runs it, and the same three evaluators and comparison run under the sanitizers in
  // AppendixPlantModalHessenbergAndDenseLuAgree.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const sysid::StateSpace s = RandomStableSystem(48, 48);
  ASSERT_LT(s.MaxPoleRadius(), 1.0);
  ExpectThreeWayAgreement(s);
}

TEST(FrequencyEvaluatorTest, JordanBlockRejectsTheModalPath) {
  const sysid::StateSpace s = JordanSystem();
  const sysid::FrequencyEvaluator ev(s);
  EXPECT_FALSE(ev.modal()) << "a defective A must not use the modal form";
  const std::vector<double> hz = TestGrid(s);
  EXPECT_LT(MaxRelDiff(ev.AtHz(hz), DenseLu(s, hz)), kRelTol);
  // The defining equation at a point off the unit circle too: G(z) (zI - A) x = B, y = C x.
  const Complex z(0.3, 1.2);
  Eigen::MatrixXcd M = -s.A.cast<Complex>();
  M.diagonal().array() += z;
  const Eigen::VectorXcd x = M.fullPivLu().solve(s.B.cast<Complex>());
  const Complex ref = (s.C.cast<Complex>() * x)(0);
  EXPECT_LT(std::abs(ev.AtZ(z) - ref) / std::abs(ref), kRelTol);
}

TEST(FrequencyEvaluatorTest, FirstOrderClosedForm) {
  // G(z) = D + c b / (z - a).
  const sysid::StateSpace s =
      MakeStateSpace(Eigen::MatrixXd::Constant(1, 1, 0.9), Eigen::VectorXd::Constant(1, 2.0),
                     Eigen::RowVectorXd::Constant(1, 0.5), 0.25, 1000.0);
  const sysid::FrequencyEvaluator ev(s);
  EXPECT_TRUE(ev.modal());
  for (double hz : {0.0, 1.0, 37.5, 250.0, 499.0, 500.0}) {
    const Complex z = std::polar(1.0, 2 * M_PI * hz / 1000.0);
    const Complex ref = 0.25 + 1.0 / (z - 0.9);
    EXPECT_LT(std::abs(ev.AtHz(hz) - ref) / std::abs(ref), kRelTol) << hz;
    EXPECT_LT(std::abs(s.Evaluate(hz) - ref) / std::abs(ref), kRelTol) << hz;
  }
}

TEST(FrequencyEvaluatorTest, SecondOrderBothPaths) {
  const sysid::StateSpace s = RandomStableSystem(2, 7);
  ExpectThreeWayAgreement(s);
}

TEST(FrequencyEvaluatorTest, StaticGain) {
  const sysid::StateSpace s = StaticGain(-3.0, 100.0);
  const sysid::FrequencyEvaluator ev(s);
  EXPECT_EQ(ev.AtHz(10.0), Complex(-3.0));
  EXPECT_EQ(s.Evaluate(10.0), Complex(-3.0));
}

TEST(FrequencyEvaluatorTest, RejectsAnInvalidModel) {
  sysid::StateSpace s = AppendixPlant();
  s.sample_rate_hz = 0.0;
  EXPECT_THROW(sysid::FrequencyEvaluator{s}, std::invalid_argument);
  s = AppendixPlant();
  s.A(1, 2) = NAN;
  EXPECT_THROW(sysid::FrequencyEvaluator{s}, std::invalid_argument);
}

TEST(LogGridTest, EndpointsExactAndRatiosConstant) {
  const std::vector<double> f = sysid::LogGrid(1.0, 5000.0, 1000);
  ASSERT_EQ(f.size(), 1000u);
  EXPECT_EQ(f.front(), 1.0);
  EXPECT_EQ(f.back(), 5000.0);
  const double ratio = std::pow(5000.0, 1.0 / 999.0);
  for (size_t k = 1; k < f.size(); ++k) EXPECT_NEAR(f[k] / f[k - 1], ratio, 1e-12);
  EXPECT_THROW(sysid::LogGrid(0.0, 1.0, 10), std::invalid_argument);
  EXPECT_THROW(sysid::LogGrid(2.0, 1.0, 10), std::invalid_argument);
  EXPECT_THROW(sysid::LogGrid(1.0, 2.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace frequency_response_test
}  // namespace flapkit_test
