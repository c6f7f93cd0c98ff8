// Reference systems and signal steps shared by the tests and the benchmarks (bench/ includes
// this header: bench/CMakeLists.txt puts tests/ on flapkit_bench_util's include path). Header
// only, small inline code, no GoogleTest and no Eigen decomposition: a benchmark links neither
// GoogleTest nor tests/util's library, and the heavy decompositions stay with their callers
// (an orthogonal factor comes in as a function).
#ifndef FLAPKIT_TESTS_UTIL_PLANTS_H_
#define FLAPKIT_TESTS_UTIL_PLANTS_H_

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <random>

#include "sysid/state_space.h"

namespace flapkit_test {

/// The model x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k), sampled at `fs`.
inline sysid::StateSpace MakeStateSpace(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                                        const Eigen::RowVectorXd& C, double D, double fs) {
  sysid::StateSpace s;
  s.A = A;
  s.B = B;
  s.C = C;
  s.D = D;
  s.sample_rate_hz = fs;
  return s;
}

/// u -> first -> second -> y, i.e. second(z) first(z), at first's sample rate. States: first's,
/// then second's: A = [A1 0; B2 C1 A2], B = [B1; B2 D1], C = [D2 C1, C2], D = D2 D1.
inline sysid::StateSpace SeriesOf(const sysid::StateSpace& first, const sysid::StateSpace& second) {
  const int n1 = first.order(), n2 = second.order();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = first.A;
  A.bottomRightCorner(n2, n2) = second.A;
  A.bottomLeftCorner(n2, n1) = second.B * first.C;
  Eigen::VectorXd B(n1 + n2);
  B << first.B, second.B * first.D;
  Eigen::RowVectorXd C(n1 + n2);
  C << second.D * first.C, second.C;
  return MakeStateSpace(A, B, C, second.D * first.D, first.sample_rate_hz);
}

/// `sys` with a 2 x 2 Jordan block (eigenvalue 0.5) appended to A, neither controllable nor
/// observable (B and C zero there): the same transfer function, but FrequencyEvaluator refuses
/// the modal form (singular eigenvector matrix) and uses its Hessenberg path.
inline sysid::StateSpace WithHiddenJordanBlock(const sysid::StateSpace& sys) {
  const int n = sys.order();
  sysid::StateSpace out = sys;
  out.A = Eigen::MatrixXd::Zero(n + 2, n + 2);
  out.A.topLeftCorner(n, n) = sys.A;
  out.A.bottomRightCorner(2, 2) << 0.5, 1.0, 0.0, 0.5;
  out.B = Eigen::VectorXd::Zero(n + 2);
  out.B.head(n) = sys.B;
  out.C = Eigen::RowVectorXd::Zero(n + 2);
  out.C.head(n) = sys.C;
  return out;
}

/// An n x n matrix of standard Gaussian entries (row by row) from `rng`, through a distribution
/// of its own.
inline Eigen::MatrixXd GaussianMatrix(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = g(rng);
  return M;
}

/// A stable random system of even order n in a random orthogonal basis, from a fixed seed:
/// n/2 complex pole pairs with radii in [0.6, 0.995] and angles in (0.01, 3.1) rad, A = Q M Q'
/// with Q = random_orthogonal(n, rng) (the caller's QR of GaussianMatrix(n, rng)); B and C
/// Gaussian, D = 0.1, sampled at `fs`.
template <typename RandomOrthogonal>
sysid::StateSpace RandomStableSystem(int n, uint64_t seed, double fs,
                                     RandomOrthogonal&& random_orthogonal) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> radius(0.6, 0.995), angle(0.01, 3.1);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k + 1 < n; k += 2) {
    const double r = radius(rng), t = angle(rng);
    M(k, k) = M(k + 1, k + 1) = r * std::cos(t);
    M(k, k + 1) = -r * std::sin(t);
    M(k + 1, k) = r * std::sin(t);
  }
  const Eigen::MatrixXd Q = random_orthogonal(n, rng);
  sysid::StateSpace s;
  s.A = Q * M * Q.transpose();
  s.B.resize(n);
  s.C.resize(n);
  for (int i = 0; i < n; ++i) {
    s.B(i) = g(rng);
    s.C(i) = g(rng);
  }
  s.D = 0.1;
  s.sample_rate_hz = fs;
  return s;
}

/// `x` through the biquad y(k) = b0 x(k) + b1 x(k-1) + b2 x(k-2) - a1 y(k-1) - a2 y(k-2)
/// (direct form I, a0 = 1, zero initial state), in place.
inline void BiquadInPlace(Eigen::VectorXd& x, double b0, double b1, double b2, double a1,
                          double a2) {
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  for (Eigen::Index t = 0; t < x.size(); ++t) {
    const double y = b0 * x(t) + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1;
    x1 = x(t);
    y2 = y1;
    y1 = y;
    x(t) = y;
  }
}

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_UTIL_PLANTS_H_
