// The AFC designs and the independent references that the tests of the LTI equivalent
// (lti_equivalent_test.cc) and of the analyzer (analyze_test.cc) share: the paper's cases,
// Q(z) of eq. (25) of [PerezArancibia2011] evaluated as printed in long double, G(z) by a direct
// complex solve, eigenvalues by Eigen. None of it calls the code under test but ConfigOf, which
// only fills an afc::AfcConfig.
#ifndef FLAPKIT_TESTS_AFC_LTI_REFERENCES_H_
#define FLAPKIT_TESTS_AFC_LTI_REFERENCES_H_

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <vector>

#include "afc/config.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace lti_references {

using afc::AfcConfig;
using afc::Scheme;
using sysid::StateSpace;
using Complex = std::complex<double>;

inline constexpr double kPi = M_PI;
inline constexpr double kFs = 10000.0;
inline constexpr double kN = 95.238;  // f_r = 105 Hz, Section IV-A

// Tolerances (measured worst values in brackets: Release build, gcc, x86-64).

// Transfer functions of Q against eq. (25) evaluated in long double (Eq25 below). The
// realisation's poles are cos w +- j sin w rounded, i.e. e^{+-jw} moved by ~1e-16; a pole moved
// by eps changes G by ~eps / |z - p| relative, and the LU solve adds ~eps cond(zI - A); near a
// zero of Q, where the harmonics' terms cancel, every relative error grows by the cancellation.
// EquivalentQAt evaluates the printed form in double, which loses ~eps / |z^2 - 2 z cos w + 1|
// near its roots. Test points stay >= 1e-3 rad from every pole on the circle.
// [state space 1.2e-13 (at |Q| = 4e-6, a near-zero of Q); EquivalentQAt 7.0e-13 (1.6e-3 rad from
// the 105 Hz pole); the partial fractions in double 2.2e-13]
inline constexpr double kTfRelTol = 1e-12;
// L, S_e and the model-based map against products and quotients of the references (up to 14
// states; cond(zI - A) up to ~1e3 near the plant's lightly damped poles). [6.1e-14]
inline constexpr double kLoopRelTol = 1e-12;
// ---------------------------------------------------------------------------------------------
// Designs and their references.

struct Design {
  double N = kN;
  std::vector<int> index;
  std::vector<double> gamma, phi;
  double w(size_t i) const { return 2 * kPi * index[i] / N; }
};

inline AfcConfig ConfigOf(const Design& d, Scheme scheme = Scheme::kHrs) {
  AfcConfig c;
  c.sample_rate_hz = kFs;
  c.samples_per_cycle = d.N;
  c.scheme = scheme;
  for (size_t i = 0; i < d.index.size(); ++i)
    c.harmonics.push_back({d.index[i], d.gamma[i], d.phi[i]});
  return c;
}

// The paper's case 2 (AFC, eq. (22)) and case 3 as printed (HRS, eq. (25)); paper_facts.md.
inline const Design kCase2{kN, {1}, {-0.001}, {0.4}};
inline const Design kCase3{
    kN, {1, 2, 3, 4}, {0.001, 0.001, 0.0005, 0.00001}, {0.4, 0.0, -0.1, -0.8}};
// Four harmonics, indices not 1..n, non-integer N, gammas of both signs, phases in all
// quadrants.
inline const Design kMixed{
    37.3, {1, 2, 4, 7}, {-0.001, 0.002, 0.0005, -0.00003}, {0.4, -1.2, 2.5, -3.0}};

// Eq. (25) as printed: Q(z) = -sum_i gamma_i (z cos phi_i - cos(w_i + phi_i)) /
// (z^2 - 2 z cos w_i + 1), evaluated in long double. In double this form loses ~eps / |den| in
// the denominator near its roots, which for a low harmonic (roots e^{+-jw} only 2 sin w apart)
// is ~eps / (2 sin w |z - e^{jw}|): 7e-13 relative at 1.6e-3 rad from the 105 Hz pole
// (measured). Long double (64-bit mantissa) keeps the reference ~2000 times below that. w_i is
// the double 2 pi i / N the controller uses.
inline Complex Eq25(const Design& d, Complex z_in) {
  using LComplex = std::complex<long double>;
  const LComplex z(z_in.real(), z_in.imag());
  LComplex q = 0;
  for (size_t i = 0; i < d.index.size(); ++i) {
    const long double w = d.w(i), phi = d.phi[i], gamma = d.gamma[i];
    q += -gamma * (z * std::cos(phi) - std::cos(w + phi)) / (z * z - 2.0L * z * std::cos(w) + 1.0L);
  }
  return Complex(static_cast<double>(q.real()), static_cast<double>(q.imag()));
}

// G(z) = C (zI - A)^{-1} B + D by a direct complex solve.
inline Complex Solve(const StateSpace& s, Complex z) {
  Eigen::MatrixXcd M = -s.A.cast<Complex>();
  M.diagonal().array() += z;
  const Eigen::VectorXcd x = M.partialPivLu().solve(s.B.cast<Complex>());
  return (s.C.cast<Complex>() * x)(0) + s.D;
}

inline Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  EXPECT_EQ(es.info(), Eigen::Success);
  return es.eigenvalues();
}

inline Complex NearestTo(const Eigen::VectorXcd& poles, Complex target) {
  Eigen::Index k = 0;
  (poles.array() - target).abs().minCoeff(&k);
  return poles(k);
}

inline double RelErr(Complex a, Complex b) { return std::abs(a - b) / std::abs(b); }

// A mismatched model P_hat: the Appendix plant with its dynamics and gain perturbed.
inline StateSpace MismatchedModel() {
  StateSpace m = AppendixPlant();
  m.A *= 0.9995;
  m.A(0, 1) += 0.002;
  m.C *= 1.08;
  EXPECT_LT(m.MaxPoleRadius(), 1.0);
  return m;
}

}  // namespace lti_references
}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_AFC_LTI_REFERENCES_H_
