// Tests of the LTI equivalent (afc/lti_equivalent.h) against references built here, never
// through the code under test:
//  - transfer functions evaluated by plain complex arithmetic (lti_references.h): a
//    realisation's G(z) by a direct solve of (zI - A) x = B, Q(z) of eq. (25) of
//    [PerezArancibia2011] both as printed (in long double) and in the partial fractions derived
//    below;
//  - the time-domain law of eqs. (16)-(18) transcribed here: its impulse response derived by
//    hand, and its output for an arbitrary error sequence sample by sample (the LTI equivalence
//    of eq. (22)/(25) itself);
//  - products and quotients of those references for L = -P Q (eq. (24)), S_e = 1 / (1 + L)
//    (eq. (23)) and the model-based map of Fig. 6, derived below.
// The plant is the paper's Appendix 4th-order model (tests/util AppendixPlant()).
#include "afc/lti_equivalent.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include "afc/config.h"
#include "lti_references.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace lti_equivalent_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using namespace lti_references;  // NOLINT(build/namespaces): the shared designs and references

// Tolerances (measured worst values in brackets: Release build, gcc, x86-64); kTfRelTol and
// kLoopRelTol are in lti_references.h.
// Impulse response: the rotation recurrence accumulates ~n eps over n steps (n <= 1000).
// [3.2e-14 relative to sum |gamma_i|]
constexpr double kImpulseTol = 1e-12;
// Poles of the rotation blocks: |cos w + j sin w| = 1 to rounding. [0: Eigen returns each
// block's c +- j s exactly]
constexpr double kPoleTol = 1e-14;
// The same Q from its impulse response (ImpulseResponseMatchesTheAdaptiveLaw below):
// q(n) = -gamma cos(w (n - 1) - phi) for n >= 1, so
//   Q(z) = sum_{n>=1} q(n) z^-n
//        = -gamma/2 [e^{-j phi} sum_{n>=1} e^{j w (n-1)} z^-n + e^{j phi} sum e^{-j w (n-1)} z^-n]
//        = -gamma/2 [e^{-j phi} / (z - e^{j w}) + e^{j phi} / (z - e^{-j w})].
// Over the common denominator (z - e^{jw})(z - e^{-jw}) = z^2 - 2 z cos w + 1 the numerator is
// e^{-j phi} (z - e^{-j w}) + e^{j phi} (z - e^{j w}) = 2 z cos phi - 2 cos(w + phi): eq. (25).
Complex PartialFractions(const Design& d, Complex z) {
  Complex q = 0;
  for (size_t i = 0; i < d.index.size(); ++i) {
    const Complex p = std::polar(1.0, d.w(i));
    q += -d.gamma[i] / 2 *
         (std::polar(1.0, -d.phi[i]) / (z - p) + std::polar(1.0, d.phi[i]) / (z - std::conj(p)));
  }
  return q;
}

// Points on and off the unit circle, at least `keep_out` rad from the angles in `poles_w` when
// on the circle.
std::vector<Complex> TestPoints(const std::vector<double>& poles_w, double keep_out = 1e-3) {
  std::vector<Complex> z;
  for (int k = 0; k <= 2000; ++k) {
    const double w = kPi * k / 2000 * (1 - 1e-9) + 1e-9 * (k % 7);
    bool near = false;
    for (double p : poles_w) near = near || std::abs(std::abs(w) - p) < keep_out;
    if (!near) z.push_back(std::polar(1.0, w));
  }
  for (double r : {0.0, 0.3, 0.9, 0.999, 1.001, 1.1, 2.5}) {
    for (int k = 0; k < 64; ++k) z.push_back(std::polar(r, -kPi + 2 * kPi * (k + 0.37) / 64));
  }
  z.push_back(Complex(-3.0, 0.0));
  z.push_back(Complex(0.0, 1e3));
  return z;
}

std::vector<double> AnglesOf(const Design& d) {
  std::vector<double> w;
  for (size_t i = 0; i < d.index.size(); ++i) w.push_back(d.w(i));
  return w;
}

// ---------------------------------------------------------------------------------------------
// Q(z), eq. (25).

TEST(EquivalentQTest, TransferFunctionMatchesEquation25) {
  for (const Design& d : {kMixed, kCase3, kCase2}) {
    SCOPED_TRACE("N = " + std::to_string(d.N));
    const AfcConfig c = ConfigOf(d);
    const StateSpace q = afc::EquivalentQ(c);
    ASSERT_EQ(q.order(), 2 * static_cast<int>(d.index.size()));
    EXPECT_EQ(q.D, 0.0);
    EXPECT_EQ(q.sample_rate_hz, kFs);
    double worst_ss = 0, worst_at = 0, worst_pf = 0;
    for (const Complex z : TestPoints(AnglesOf(d))) {
      const Complex ref = Eq25(d, z);
      worst_ss = std::max(worst_ss, RelErr(Solve(q, z), ref));
      worst_at = std::max(worst_at, RelErr(afc::EquivalentQAt(c, z), ref));
      worst_pf = std::max(worst_pf, RelErr(PartialFractions(d, z), ref));
    }
    EXPECT_LT(worst_ss, kTfRelTol);
    EXPECT_LT(worst_at, kTfRelTol);
    EXPECT_LT(worst_pf, kTfRelTol);  // the two forms of the reference agree
  }
}

// Derivation. Feed the law of eqs. (12)-(14) (one harmonic; eqs. (16)-(18) sum such terms) the
// impulse e_y(0) = 1, e_y(k) = 0 otherwise, from alpha(-1) = beta(-1) = 0, e_y(-1) = 0:
//   alpha(0) = gamma e_y(-1) sin(phi) = 0, beta(0) = 0, so u(0) = 0: q(0) = 0 (D = 0);
//   for k >= 1: alpha(k) = gamma e_y(0) sin(w + phi), beta(k) = gamma cos(w + phi) (only the
//   update at k = 1 sees e_y(0); later ones add zero), so by eq. (12)
//   u(k) = -gamma [sin(w + phi) sin(w k) + cos(w + phi) cos(w k)] = -gamma cos(w (k - 1) - phi).
// The law is time-invariant as an operator (its LTI equivalence, eq. (22)), so this is Q's
// impulse response: q(n) = -sum_i gamma_i cos(w_i (n - 1) - phi_i), n >= 1.
TEST(EquivalentQTest, ImpulseResponseMatchesTheAdaptiveLaw) {
  for (const Design& d : {kMixed, kCase3}) {
    const StateSpace q = afc::EquivalentQ(ConfigOf(d));
    double scale = 0;
    for (double g : d.gamma) scale += std::abs(g);
    EXPECT_EQ(q.D, 0.0);      // q(0)
    Eigen::VectorXd x = q.B;  // x(n) after the impulse: A^{n-1} B
    double worst = 0;
    for (int n = 1; n <= 1000; ++n) {
      long double ref = 0;
      for (size_t i = 0; i < d.index.size(); ++i) {
        ref -= d.gamma[i] * std::cos(static_cast<long double>(d.w(i)) * (n - 1) - d.phi[i]);
      }
      worst = std::max(worst, std::abs(q.C.dot(x) - static_cast<double>(ref)) / scale);
      x = q.A * x;
    }
    EXPECT_LT(worst, kImpulseTol);
  }
  // The law itself, transcribed from eqs. (16)-(18) for the impulse, gives the same numbers.
  const Design& d = kMixed;
  std::vector<double> alpha(d.index.size(), 0.0), beta(d.index.size(), 0.0);
  double e_prev = 0;
  for (int k = 0; k <= 200; ++k) {
    double u = 0;
    for (size_t i = 0; i < d.index.size(); ++i) {
      const double t = 2 * kPi * d.index[i] * k / d.N;
      alpha[i] += d.gamma[i] * e_prev * std::sin(t + d.phi[i]);
      beta[i] += d.gamma[i] * e_prev * std::cos(t + d.phi[i]);
      u -= alpha[i] * std::sin(t) + beta[i] * std::cos(t);
    }
    double ref = 0;
    for (size_t i = 0; i < d.index.size(); ++i) {
      ref -= k == 0 ? 0.0 : d.gamma[i] * std::cos(d.w(i) * (k - 1) - d.phi[i]);
    }
    EXPECT_NEAR(u, ref, 1e-15) << "k = " << k;
    e_prev = k == 0 ? 1.0 : 0.0;
  }
}

// The LTI equivalence itself (eq. (22)/(25)): for any error sequence, not only the impulse, the
// law of eqs. (16)-(18), transcribed here with every sin/cos evaluated directly at w_i k, gives
// u(k) = [Q e](k) from zero state, sample by sample. The error is white noise plus a sinusoid
// near the first harmonic (so that alpha, beta grow as they do in a loop). Both sides
// accumulate rounding over K samples: the law's sums ~K eps |gamma e| and the rotation
// recurrence ~K eps of its state. [measured 1.1e-13 relative to max |u| at K = 3000]
TEST(EquivalentQTest, AnyErrorSequenceGivesTheLawsOutputSampleBySample) {
  constexpr double kSequenceTol = 1e-11;
  constexpr int kSamples = 3000;
  for (const Design& d : {kMixed, kCase3}) {
    SCOPED_TRACE("N = " + std::to_string(d.N));
    const StateSpace q = afc::EquivalentQ(ConfigOf(d));
    Eigen::VectorXd e = WhiteNoise(kSamples, 0.3, 11);
    for (int k = 0; k < kSamples; ++k) e(k) += std::sin(1.01 * d.w(0) * k + 0.2);
    std::vector<double> alpha(d.index.size(), 0.0), beta(d.index.size(), 0.0);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(q.order());
    Eigen::VectorXd u_law(kSamples), u_q(kSamples);
    for (int k = 0; k < kSamples; ++k) {
      const double e_prev = k == 0 ? 0.0 : e(k - 1);
      double u = 0;
      for (size_t i = 0; i < d.index.size(); ++i) {
        const double t = d.w(i) * k;
        alpha[i] += d.gamma[i] * e_prev * std::sin(t + d.phi[i]);  // eq. (17)
        beta[i] += d.gamma[i] * e_prev * std::cos(t + d.phi[i]);   // eq. (18)
        u -= alpha[i] * std::sin(t) + beta[i] * std::cos(t);       // eq. (16)
      }
      u_law(k) = u;
      u_q(k) = q.C.dot(x) + q.D * e(k);
      x = q.A * x + q.B * e(k);
    }
    const double scale = u_law.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0);
    EXPECT_LT((u_q - u_law).cwiseAbs().maxCoeff() / scale, kSequenceTol);
  }
}

TEST(EquivalentQTest, PolesAreOnTheUnitCircleAtTheHarmonics) {
  for (const Design& d : {kMixed, kCase3}) {
    const StateSpace q = afc::EquivalentQ(ConfigOf(d));
    const Eigen::VectorXcd poles = Eigenvalues(q.A);
    ASSERT_EQ(poles.size(), static_cast<Eigen::Index>(2 * d.index.size()));
    for (Eigen::Index k = 0; k < poles.size(); ++k) {
      EXPECT_NEAR(std::abs(poles(k)), 1.0, kPoleTol) << poles(k);
    }
    // Each e^{+-j w_i} is a pole (and so, counting, every pole is one of them).
    for (size_t i = 0; i < d.index.size(); ++i) {
      for (double sign : {1.0, -1.0}) {
        const Complex target = std::polar(1.0, sign * d.w(i));
        EXPECT_LT(std::abs(NearestTo(poles, target) - target), kPoleTol) << "harmonic " << i;
      }
    }
  }
}

TEST(EquivalentQTest, ZeroGainHarmonicContributesNothing) {
  Design d = kCase2;
  d.index.push_back(3);
  d.gamma.push_back(0.0);
  d.phi.push_back(1.0);
  const StateSpace q = afc::EquivalentQ(ConfigOf(d));
  const Complex z = std::polar(1.0, 0.3);
  EXPECT_LT(RelErr(Solve(q, z), Eq25(kCase2, z)), kTfRelTol);
}

// ---------------------------------------------------------------------------------------------
// L = -P Q (eq. (24)), S_e = 1 / (1 + L) (eq. (23)), the model-based map (Fig. 6).

StateSpace WithFeedthrough(StateSpace s, double d) {
  s.D = d;
  return s;
}

// A first-order "Q" with feedthrough, (0.3 z - 0.1) / (z - 0.5), to exercise the D_q paths.
StateSpace LeadQ() {
  StateSpace q;
  q.A = Eigen::MatrixXd::Constant(1, 1, 0.5);
  q.B = Eigen::VectorXd::Constant(1, 1.0);
  q.C = Eigen::RowVectorXd::Constant(1, 0.3 * 0.5 - 0.1);  // D + C / (z - a) form
  q.D = 0.3;
  q.sample_rate_hz = kFs;
  return q;
}
Complex LeadQTf(Complex z) { return (0.3 * z - 0.1) / (z - 0.5); }

TEST(LoopGainTest, EqualsMinusPQPointwise) {
  const std::vector<Complex> zs = TestPoints(AnglesOf(kCase3));
  for (const StateSpace& P : {AppendixPlant(), WithFeedthrough(AppendixPlant(), 0.3)}) {
    for (const Design& d : {kCase2, kCase3}) {
      const StateSpace L = afc::LoopGain(P, afc::EquivalentQ(ConfigOf(d)));
      EXPECT_EQ(L.order(), P.order() + 2 * static_cast<int>(d.index.size()));
      double worst = 0;
      for (const Complex z : zs)
        worst = std::max(worst, RelErr(Solve(L, z), -Solve(P, z) * Eq25(d, z)));
      EXPECT_LT(worst, kLoopRelTol);
    }
    // A Q with feedthrough.
    const StateSpace L = afc::LoopGain(P, LeadQ());
    double worst = 0;
    for (const Complex z : zs)
      worst = std::max(worst, RelErr(Solve(L, z), -Solve(P, z) * LeadQTf(z)));
    EXPECT_LT(worst, kLoopRelTol);
    EXPECT_DOUBLE_EQ(L.D, -P.D * 0.3);
  }
}

TEST(ErrorSensitivityTest, EqualsOneOverOnePlusLPointwise) {
  const std::vector<Complex> zs = TestPoints(AnglesOf(kCase3));
  for (const StateSpace& P : {AppendixPlant(), WithFeedthrough(AppendixPlant(), 0.3)}) {
    for (const Design& d : {kCase2, kCase3}) {
      const StateSpace S = afc::ErrorSensitivity(afc::LoopGain(P, afc::EquivalentQ(ConfigOf(d))));
      double worst = 0;
      for (const Complex z : zs) {
        worst = std::max(worst, RelErr(Solve(S, z), 1.0 / (1.0 - Solve(P, z) * Eq25(d, z))));
      }
      EXPECT_LT(worst, kLoopRelTol);
      // S_e = 0 at the harmonics (Q infinite there): the internal model principle.
      for (double w : AnglesOf(d)) EXPECT_LT(std::abs(Solve(S, std::polar(1.0, w))), 1e-9);
    }
    // D_L != 0: 1 / (1 + L) with L = -P Q_lead.
    const StateSpace S = afc::ErrorSensitivity(afc::LoopGain(P, LeadQ()));
    double worst = 0;
    for (const Complex z : zs) {
      worst = std::max(worst, RelErr(Solve(S, z), 1.0 / (1.0 - Solve(P, z) * LeadQTf(z))));
    }
    EXPECT_LT(worst, kLoopRelTol);
  }
  // 1 + D_L = 0 is ill-posed.
  StateSpace L = LeadQ();
  L.D = -1.0;
  EXPECT_THROW(afc::ErrorSensitivity(L), std::invalid_argument);
}

TEST(ModelBasedErrorMapTest, ExactModelGivesTheErrorSensitivity) {
  const StateSpace P = AppendixPlant();
  for (const Design& d : {kCase2, kCase3}) {
    const StateSpace q = afc::EquivalentQ(ConfigOf(d));
    const StateSpace M = afc::ModelBasedErrorMap(P, P, q);
    const StateSpace S = afc::ErrorSensitivity(afc::LoopGain(P, q));
    EXPECT_EQ(M.order(), 2 * P.order() + q.order());
    double worst_s = 0, worst_ref = 0;
    for (const Complex z : TestPoints(AnglesOf(d))) {
      worst_s = std::max(worst_s, RelErr(Solve(M, z), Solve(S, z)));
      worst_ref = std::max(worst_ref, RelErr(Solve(M, z), 1.0 / (1.0 - Solve(P, z) * Eq25(d, z))));
    }
    EXPECT_LT(worst_s, kLoopRelTol);
    EXPECT_LT(worst_ref, kLoopRelTol);
  }
}

// Fig. 6: u = Q e_hat, e_hat = P_hat u + r, e_y = P u + r. Then u = Q r / (1 - Q P_hat) and
// e_y = r (1 - Q P_hat + P Q) / (1 - Q P_hat) = r (1 - Q (P_hat - P)) / (1 - Q P_hat).
TEST(ModelBasedErrorMapTest, MismatchedModelMatchesTheDerivation) {
  // Slow only under the sanitizers (4.6 s there, 0.4 s in Release; docs/build.md): the Release
  // suite runs it; ModelBasedErrorMap runs under the sanitizers in
  // ExactModelGivesTheErrorSensitivity.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const std::vector<Complex> zs = TestPoints(AnglesOf(kCase3));
  const StateSpace Ph = MismatchedModel();
  for (const StateSpace& P : {AppendixPlant(), WithFeedthrough(AppendixPlant(), 0.3)}) {
    for (const StateSpace& model : {Ph, WithFeedthrough(Ph, -0.2)}) {
      for (const Design& d : {kCase2, kCase3}) {
        const StateSpace M = afc::ModelBasedErrorMap(P, model, afc::EquivalentQ(ConfigOf(d)));
        double worst = 0;
        for (const Complex z : zs) {
          const Complex q = Eq25(d, z), p = Solve(P, z), ph = Solve(model, z);
          worst = std::max(worst, RelErr(Solve(M, z), (1.0 - q * (ph - p)) / (1.0 - q * ph)));
        }
        EXPECT_LT(worst, kLoopRelTol);
      }
      // A Q with feedthrough.
      const StateSpace M = afc::ModelBasedErrorMap(P, model, LeadQ());
      double worst = 0;
      for (const Complex z : zs) {
        const Complex q = LeadQTf(z), p = Solve(P, z), ph = Solve(model, z);
        worst = std::max(worst, RelErr(Solve(M, z), (1.0 - q * (ph - p)) / (1.0 - q * ph)));
      }
      EXPECT_LT(worst, kLoopRelTol);
    }
  }
}

TEST(LtiEquivalentTest, SampleRateMismatchThrows) {
  StateSpace P = AppendixPlant();
  P.sample_rate_hz = 20000;
  const StateSpace q = afc::EquivalentQ(ConfigOf(kCase2));
  EXPECT_THROW(afc::LoopGain(P, q), std::invalid_argument);
  EXPECT_THROW(afc::ModelBasedErrorMap(P, AppendixPlant(), q), std::invalid_argument);
  EXPECT_THROW(afc::ModelBasedErrorMap(AppendixPlant(), P, q), std::invalid_argument);
}

}  // namespace
}  // namespace lti_equivalent_test
}  // namespace flapkit_test
