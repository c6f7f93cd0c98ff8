// Tests of the analyzer (afc/analyze.h) against references built here, never through the code
// under test:
//  - transfer functions evaluated by plain complex arithmetic (lti_references.h): a
//    realisation's G(z) by a direct solve of (zI - A) x = B (Eigen's partial-pivoting LU), Q(z)
//    of eq. (25) of [PerezArancibia2011] as printed;
//  - closed-loop matrices assembled here from the plant and the resonators in companion form
//    (controllable canonical form of each term of eq. (25)), their eigenvalues by Eigen;
//  - notch depths as brute-force maxima of |S_e| = 1 / |1 - P Q| (eq. (23)) over a dense uniform
//    grid of 200,001 points per band, refined by golden section between the grid neighbours of
//    the best point;
//  - the margins of the paper's cases 2 and 3 as cross-checked by brute force in
//    docs/margins.md ("The paper's case 2", "The paper's case 3") and
//    tests/sysid/margins_test.cc.
// The LTI equivalent itself (afc/lti_equivalent.h): tests/afc/lti_equivalent_test.cc.
// The plant is the paper's Appendix 4th-order model (tests/util AppendixPlant()).
#include "afc/analyze.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "afc/config.h"
#include "afc/lti_equivalent.h"
#include "lti_references.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace analyze_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using namespace lti_references;  // NOLINT(build/namespaces): the shared designs and references
using afc::AfcConfig;
using afc::Analysis;
using afc::AnalyzeOptions;
using afc::Harmonic;
using afc::Scheme;
using sysid::StateSpace;
using Complex = std::complex<double>;

// ---------------------------------------------------------------------------------------------
// Tolerances (measured worst values in brackets: Release build, gcc, x86-64); those of the
// transfer functions (kTfRelTol, kLoopRelTol) are in lti_references.h.

// Notch depths: library (pole-aware grid + golden section) against the dense grid + golden
// section here; both maximise the same function, refined to ~1e-15 rad, but evaluate it
// differently (the library's modal evaluator of P and eq. (25) in double vs a direct solve and
// eq. (25) in long double). [3.8e-9 dB (case 3, 420 Hz); 2.5e-9 dB on the lightly damped design]
constexpr double kNotchTolDb = 1e-6;
// Time constants tau = -T_s / ln|p|: eigenvalues of two different realisations of the closed loop
// (rotation blocks vs companion form) agree to ~1e-14, so ln|p| agrees to ~1e-14 absolute
// [7.0e-14]. Relative to tau that is 1e-14 / |ln|p||: ~2e-11 for case 2 (ln|p| = -5.1e-4)
// [3.1e-11], but 3e-8 for case 3's 420 Hz pole (|p| - 1 = 3e-7) [2.6e-9]; the relative bound is
// asserted where |ln|p|| is large (case 2), the ln|p| bound everywhere.
constexpr double kTimeConstantRelTol = 1e-9;
constexpr double kLogRadiusTol = 1e-12;

// The closed loop of Fig. 11 (r = 0): e = y = C_p x_p (+ D_p u), u = Q e, with Q's terms in
// companion form: x_r+ = [[2 cos w, -1], [1, 0]] x_r + [1, 0]^T e,
// u = sum_i [-gamma_i cos phi_i, gamma_i cos(w_i + phi_i)] x_r,i, whose transfer function is
// the i-th term of eq. (25) ((c1 z + c2) / (z^2 - 2 z cos w + 1) for this form). D_p = 0 here.
Eigen::MatrixXd ClosedLoopMatrix(const StateSpace& P, const Design& d) {
  EXPECT_EQ(P.D, 0.0);
  const int np = P.order(), nr = 2 * static_cast<int>(d.index.size());
  Eigen::MatrixXd Ar = Eigen::MatrixXd::Zero(nr, nr);
  Eigen::VectorXd Br = Eigen::VectorXd::Zero(nr);
  Eigen::RowVectorXd Cr(nr);
  for (size_t i = 0; i < d.index.size(); ++i) {
    const int k = 2 * static_cast<int>(i);
    Ar(k, k) = 2 * std::cos(d.w(i));
    Ar(k, k + 1) = -1;
    Ar(k + 1, k) = 1;
    Br(k) = 1;
    Cr(k) = -d.gamma[i] * std::cos(d.phi[i]);
    Cr(k + 1) = d.gamma[i] * std::cos(d.w(i) + d.phi[i]);
  }
  Eigen::MatrixXd Acl(np + nr, np + nr);
  Acl << P.A, P.B * Cr, Br * P.C, Ar;
  return Acl;
}

// ---------------------------------------------------------------------------------------------
// The brute-force notch depth: max of |S_e(e^{jw})| = |1 - Q (P_hat - P)| / |1 - Q P_hat|
// (P_hat = P: 1 / |1 - P Q|) over |f - f_i| <= band, on `points` + 1 uniform points, then golden
// section between the neighbours of the best point (unimodal there: the grid is far finer than
// any peak of the designs tested). Returns dB and the frequency in Hz.
struct Peak {
  double db, hz;
};

Peak BruteForceNotch(const StateSpace& P, const Design& d, size_t i, double band_hz,
                     const StateSpace* model = nullptr, int points = 200000) {
  const double wc = d.w(i), half = 2 * kPi * band_hz / kFs;
  auto s = [&](double w) {
    const Complex z = std::polar(1.0, w);
    const Complex q = Eq25(d, z), p = Solve(P, z);
    const Complex ph = model ? Solve(*model, z) : p;
    return std::abs(1.0 - q * (ph - p)) / std::abs(1.0 - q * ph);
  };
  std::vector<double> w(static_cast<size_t>(points) + 1), v(w.size());
  size_t best = 0;
  for (size_t k = 0; k < w.size(); ++k) {
    w[k] = wc - half + 2 * half * static_cast<double>(k) / points;
    v[k] = s(w[k]);  // NaN or 0 exactly at the harmonic: never the maximum
    if (v[k] > v[best]) best = k;
  }
  double w_best = w[best], v_best = v[best];
  if (best > 0 && best + 1 < w.size()) {
    double a = w[best - 1], b = w[best + 1];
    const double g = (std::sqrt(5.0) - 1) / 2;
    for (int it = 0; it < 200 && b - a > 1e-16; ++it) {
      const double x1 = b - g * (b - a), x2 = a + g * (b - a);
      if (s(x1) > s(x2)) {
        b = x2;
      } else {
        a = x1;
      }
    }
    const double wm = 0.5 * (a + b);
    if (s(wm) > v_best) {
      v_best = s(wm);
      w_best = wm;
    }
  }
  return {20 * std::log10(v_best), w_best * kFs / (2 * kPi)};
}

// ---------------------------------------------------------------------------------------------
// Analyze.

void ExpectTimeConstantFromOwnPoles(const Analysis& a, const StateSpace& P, const Design& d) {
  const Eigen::VectorXcd poles = Eigenvalues(ClosedLoopMatrix(P, d));
  ASSERT_EQ(a.harmonics.size(), d.index.size());
  for (size_t i = 0; i < d.index.size(); ++i) {
    SCOPED_TRACE("harmonic " + std::to_string(d.index[i]));
    const Complex p = NearestTo(poles, std::polar(1.0, d.w(i)));
    const double tau = -1.0 / (kFs * std::log(std::abs(p)));  // -T_s / ln|p|
    const afc::HarmonicAnalysis& h = a.harmonics[i];
    EXPECT_LT(std::abs(h.nearest_pole - p), 1e-12);
    EXPECT_NEAR(std::log(h.pole_radius), std::log(std::abs(p)), kLogRadiusTol);
    EXPECT_NEAR(h.time_constant_s, tau,
                kTimeConstantRelTol * std::abs(tau) + kLogRadiusTol * tau * tau * kFs);
    EXPECT_EQ(h.time_constant_s<0, std::abs(p)> 1.0);
  }
}

// Case 2: docs/margins.md ("The paper's case 2", cross-checked by brute force in
// tests/sysid/margins_test.cc, Case2MatchesBruteForce): GM 34.7022 dB at 60.3178 Hz, PM 38.4652
// deg at 103.7235 Hz, modulus margin 0.615847, stable with largest pole radius 0.9994915.
TEST(AnalyzeTest, Case2MarginsNotchAndTimeConstant) {
  // Slow only under the sanitizers (5.4 s there, 0.4 s in Release; docs/build.md): the Release
  // suite runs it; the same analysis (margins, notches, time constants) runs under the
  // sanitizers in Case3AsPrintedIsUnstable and WiderBandNeverGivesAShallowerNotch.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const StateSpace P = AppendixPlant();
  const AfcConfig c = ConfigOf(kCase2, Scheme::kAfc);
  const Analysis a = afc::Analyze(P, c);
  EXPECT_TRUE(a.margins.closed_loop_stable);
  // The common summary (sysid/summary.h; issue 17, item 6): the margins succeeded, so kOk.
  EXPECT_EQ(a.margins.status, sysid::MarginsStatus::kSuccess);
  EXPECT_EQ(a.summary.status, sysid::SummaryStatus::kOk);
  EXPECT_EQ(a.summary.warnings, a.warnings);
  EXPECT_EQ(a.summary.seconds, a.seconds);
  ASSERT_TRUE(a.margins.gain_margin_db && a.margins.phase_margin_deg);
  EXPECT_NEAR(*a.margins.gain_margin_db, 34.7022, 1e-4);
  EXPECT_NEAR(*a.margins.gain_margin_hz, 60.3178, 1e-4);
  EXPECT_NEAR(*a.margins.phase_margin_deg, 38.4652, 1e-4);
  EXPECT_NEAR(*a.margins.phase_margin_hz, 103.7235, 1e-4);
  EXPECT_NEAR(a.margins.modulus_margin, 0.615847, 1e-6);
  EXPECT_NEAR(a.peak_sensitivity_db, -20 * std::log10(a.margins.modulus_margin), 1e-12);
  EXPECT_NEAR(a.peak_sensitivity_hz, 103.33877, 1e-4);
  // The largest closed-loop radius against the eigenvalues of the closed loop built here.
  const Eigen::VectorXcd own = Eigenvalues(ClosedLoopMatrix(P, kCase2));
  EXPECT_NEAR(a.margins.max_pole_radius, own.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(a.margins.max_pole_radius, 0.9994915, 1e-7);
  // The parts: Q, L, S_e by transfer function.
  for (double f : {10.0, 104.0, 106.3, 500.0}) {
    const Complex z = std::polar(1.0, 2 * kPi * f / kFs);
    EXPECT_LT(RelErr(Solve(a.q, z), Eq25(kCase2, z)), kTfRelTol);
    EXPECT_LT(RelErr(Solve(a.loop, z), -Solve(P, z) * Eq25(kCase2, z)), kLoopRelTol);
    EXPECT_LT(RelErr(Solve(a.sensitivity, z), 1.0 / (1.0 - Solve(P, z) * Eq25(kCase2, z))),
              kLoopRelTol);
  }
  // The harmonic: frequency, plant response there, notch depth, time constant.
  ASSERT_EQ(a.harmonics.size(), 1u);
  const afc::HarmonicAnalysis& h = a.harmonics[0];
  EXPECT_EQ(h.index, 1);
  EXPECT_NEAR(h.hz, kFs / kN, 1e-9);
  EXPECT_LT(RelErr(h.plant, Solve(P, std::polar(1.0, 2 * kPi / kN))), 1e-12);
  const Peak ref = BruteForceNotch(P, kCase2, 0, 0.5);
  EXPECT_NEAR(h.notch_depth_db, ref.db, kNotchTolDb);
  EXPECT_NEAR(h.notch_worst_hz, ref.hz, 1e-4);
  EXPECT_LT(h.notch_depth_db, 0.0);  // a notch: |S_e| < 1 over the whole +-0.5 Hz band
  ExpectTimeConstantFromOwnPoles(a, P, kCase2);
  const Complex own_pole = NearestTo(own, std::polar(1.0, 2 * kPi / kN));
  const double own_tau = -1.0 / (kFs * std::log(std::abs(own_pole)));
  EXPECT_NEAR(h.time_constant_s, own_tau, kTimeConstantRelTol * own_tau);
  EXPECT_GT(h.time_constant_s, 0.0);
  // -T_s / ln(0.9994915) = 0.1966 s (the largest radius belongs to the resonator's pole).
  EXPECT_NEAR(h.time_constant_s, 0.1966, 1e-3);
  EXPECT_NEAR(h.pole_radius, a.margins.max_pole_radius, 1e-15);
  EXPECT_GE(h.nearest_pole.imag(), 0.0);
}

// Issue 16: a band half-width of 1e-9 Hz (4e-13 rad/sample at 10 kHz) left no grid point
// outside the 1e-12 rad/sample kept free around the harmonic, and Analyze read empty vectors.
// Below afc::MinBandHz (1e-9 rad/sample, 1.59e-6 Hz at 10 kHz) it is bad input; at the limit
// the notch is computed (and is a notch: |S_e| -> 0 at the harmonic).
TEST(AnalyzeTest, BandBelowTheResolutionIsBadInput) {
  const StateSpace P = AppendixPlant();
  const AfcConfig c = ConfigOf(kCase2, Scheme::kAfc);
  EXPECT_NEAR(afc::MinBandHz(kFs), 1e-9 * kFs / (2 * kPi), 1e-20);
  for (double band : {1e-9, 1e-12, 1e-300, 0.99 * afc::MinBandHz(kFs)}) {
    AnalyzeOptions o;
    o.band_hz = band;
    try {
      afc::Analyze(P, c, o);
      ADD_FAILURE() << "band " << band << " Hz accepted";
    } catch (const std::invalid_argument& e) {
      // The option field, not the program's flag (issue 17, item 6; the CLI says --band-hz).
      EXPECT_NE(std::string(e.what()).find("('band_hz')"), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find("--band-hz"), std::string::npos) << e.what();
    }
  }
  AnalyzeOptions o;
  o.band_hz = afc::MinBandHz(kFs);
  const Analysis a = afc::Analyze(P, c, o);
  ASSERT_EQ(a.harmonics.size(), 1u);
  EXPECT_TRUE(std::isfinite(a.harmonics[0].notch_depth_db));
  EXPECT_LT(a.harmonics[0].notch_depth_db, -60.0);
}

// Case 3 as printed: docs/margins.md ("The paper's case 3"): unstable (largest radius 1.000524),
// PM 1.88 deg at 314.82 Hz, GM 45.12 dB; each harmonic has a closed-loop pole just outside the
// circle, so every time constant is negative (a growing mode).
TEST(AnalyzeTest, Case3AsPrintedIsUnstable) {
  // Slow only under the sanitizers (7.1 s there, 1.1 s in Release; docs/build.md): the Release
  // suite runs it, and the code it calls runs under the sanitizers in the shorter tests.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const StateSpace P = AppendixPlant();
  const Analysis a = afc::Analyze(P, ConfigOf(kCase3));
  EXPECT_FALSE(a.margins.closed_loop_stable);
  EXPECT_GT(a.margins.max_pole_radius, 1.0);
  EXPECT_NEAR(a.margins.max_pole_radius, 1.000524, 1e-6);
  const Eigen::VectorXcd own = Eigenvalues(ClosedLoopMatrix(P, kCase3));
  EXPECT_NEAR(a.margins.max_pole_radius, own.cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_TRUE(a.margins.phase_margin_deg && a.margins.gain_margin_db);
  EXPECT_NEAR(*a.margins.phase_margin_deg, 1.88, 0.005);
  EXPECT_NEAR(*a.margins.phase_margin_hz, 314.82, 0.005);
  EXPECT_NEAR(*a.margins.gain_margin_db, 45.12, 0.005);
  ExpectTimeConstantFromOwnPoles(a, P, kCase3);
  int negative = 0;
  for (const afc::HarmonicAnalysis& h : a.harmonics) {
    SCOPED_TRACE("harmonic " + std::to_string(h.index));
    EXPECT_GT(h.pole_radius, 1.0);
    EXPECT_LT(h.time_constant_s, 0.0);
    negative += h.time_constant_s < 0;
  }
  EXPECT_EQ(negative, 4);
  // The notch depths against brute force.
  for (size_t i = 0; i < kCase3.index.size(); ++i) {
    SCOPED_TRACE("harmonic " + std::to_string(kCase3.index[i]));
    EXPECT_NEAR(a.harmonics[i].hz, kCase3.index[i] * kFs / kN, 1e-9);
    EXPECT_NEAR(a.harmonics[i].notch_depth_db, BruteForceNotch(P, kCase3, i, 0.5).db, kNotchTolDb);
  }
}

// A design whose closed-loop pole sits 5e-7 from the unit circle at 104.871 Hz, inside the
// +-0.5 Hz band of the 105 Hz harmonic: the peak of |S_e| there is ~1e-4 Hz wide, far narrower
// than the analyzer's uniform band grid (1 Hz / 64 = 0.016 Hz), so only the pole-aware grid
// finds it. Construction: near e^{jw} the closed-loop pole moves to first order by
// -gamma P(e^{jw}) e^{-j phi} / 2 (from 1 - P Q = 0 with Q ~ -gamma e^{-j phi} / (2 (z - e^{jw}))
// by the partial fractions above); radially by -gamma |P| cos(arg P - w - phi) / 2. With
// phi = arg P - w - (pi/2 - 0.01) and gamma = 1e-4 the move is almost tangential
// (|gamma P| / 2 = 8e-5 rad = 0.13 Hz) and 1 % of it inward. Premises checked below.
TEST(AnalyzeTest, NotchDepthFindsANarrowPeakNextToALightlyDampedPole) {
  // Slow only under the sanitizers (5.2 s there, 0.6 s in Release; docs/build.md): the Release
  // suite runs it; the notch search runs under the sanitizers in
  // WiderBandNeverGivesAShallowerNotch.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const StateSpace P = AppendixPlant();
  Design d{kN, {1}, {1e-4}, {0.0}};
  const Complex p1 = Solve(P, std::polar(1.0, d.w(0)));
  d.phi[0] = std::arg(p1) - d.w(0) - (kPi / 2 - 0.01);
  // Premises, from the closed loop built here.
  const Eigen::VectorXcd own = Eigenvalues(ClosedLoopMatrix(P, d));
  const Complex pole = NearestTo(own, std::polar(1.0, d.w(0)));
  const double pole_hz = std::abs(std::arg(pole)) * kFs / (2 * kPi);
  ASSERT_LT(std::abs(pole), 1.0);
  ASSERT_GT(std::abs(pole), 1.0 - 1e-6);
  ASSERT_LT(std::abs(pole_hz - kFs / kN), 0.5);
  ASSERT_GT(std::abs(pole_hz - kFs / kN), 0.05);
  const Peak ref = BruteForceNotch(P, d, 0, 0.5);
  EXPECT_NEAR(ref.hz, pole_hz, 1e-3);  // the peak is the pole's
  // ... and a 65-point uniform grid (the analyzer's without the pole-aware points) misses it.
  double uniform = 0;
  const double wc = d.w(0), half = 2 * kPi * 0.5 / kFs;
  for (int k = 0; k <= 64; ++k) {
    const double w = wc - half + 2 * half * k / 64;
    if (k == 32) continue;  // the harmonic itself
    const Complex z = std::polar(1.0, w);
    uniform = std::max(uniform, 1.0 / std::abs(1.0 - Solve(P, z) * Eq25(d, z)));
  }
  ASSERT_GT(ref.db - 20 * std::log10(uniform), 10.0);

  const Analysis a = afc::Analyze(P, ConfigOf(d, Scheme::kAfc));
  ASSERT_EQ(a.harmonics.size(), 1u);
  EXPECT_TRUE(a.margins.closed_loop_stable);
  EXPECT_NEAR(a.harmonics[0].notch_depth_db, ref.db, kNotchTolDb);
  EXPECT_NEAR(a.harmonics[0].notch_worst_hz, ref.hz, 1e-6);
  ExpectTimeConstantFromOwnPoles(a, P, d);
  // The same with the default grid made coarser still.
  AnalyzeOptions coarse;
  coarse.band_points = 8;
  EXPECT_NEAR(afc::Analyze(P, ConfigOf(d, Scheme::kAfc), coarse).harmonics[0].notch_depth_db,
              ref.db, kNotchTolDb);
}

// A maximum over a wider band is over a superset: never smaller.
TEST(AnalyzeTest, WiderBandNeverGivesAShallowerNotch) {
  // Slow only under the sanitizers (10.8 s there, 1.5 s in Release; docs/build.md): the Release
  // suite runs it, and the code it calls runs under the sanitizers in the shorter tests.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const StateSpace P = AppendixPlant();
  for (const Design& d : {kCase2, kCase3}) {
    const AfcConfig c = ConfigOf(d);
    std::vector<double> previous(d.index.size(), -std::numeric_limits<double>::infinity());
    for (double band : {0.01, 0.05, 0.1, 0.25, 0.5, 1.0, 1.3, 2.0, 5.0, 20.0}) {
      AnalyzeOptions o;
      o.band_hz = band;
      const Analysis a = afc::Analyze(P, c, o);
      for (size_t i = 0; i < d.index.size(); ++i) {
        SCOPED_TRACE("band " + std::to_string(band) + " Hz, harmonic " + std::to_string(i + 1));
        EXPECT_GE(a.harmonics[i].notch_depth_db, previous[i] - 1e-9);
        EXPECT_LE(std::abs(a.harmonics[i].notch_worst_hz - a.harmonics[i].hz), band + 1e-9);
        previous[i] = a.harmonics[i].notch_depth_db;
      }
    }
  }
  // The wide bands against brute force. Regression: the analyzer refined only around its best
  // grid point, so with several local maxima in a band it could refine the wrong one (case 2,
  // +-20 Hz: 4.1528 dB reported, 4.2105 dB true, less than over +-5 Hz).
  for (double band : {1.3, 5.0, 20.0}) {
    AnalyzeOptions o;
    o.band_hz = band;
    const Analysis a2 = afc::Analyze(P, ConfigOf(kCase2), o);
    const Analysis a3 = afc::Analyze(P, ConfigOf(kCase3), o);
    SCOPED_TRACE("band " + std::to_string(band) + " Hz");
    EXPECT_NEAR(a2.harmonics[0].notch_depth_db, BruteForceNotch(P, kCase2, 0, band).db,
                kNotchTolDb);
    EXPECT_NEAR(a3.harmonics[1].notch_depth_db, BruteForceNotch(P, kCase3, 1, band).db,
                kNotchTolDb);
  }
  // Case 2 with +-2 Hz takes in the peak of |S_e| near 103.34 Hz (the modulus margin's, 1.66 Hz
  // below the harmonic): the notch depth is then the peak sensitivity.
  AnalyzeOptions o;
  o.band_hz = 2.0;
  const Analysis a = afc::Analyze(P, ConfigOf(kCase2), o);
  EXPECT_NEAR(a.harmonics[0].notch_depth_db, a.peak_sensitivity_db, 1e-7);
  EXPECT_NEAR(a.harmonics[0].notch_depth_db, BruteForceNotch(P, kCase2, 0, 2.0).db, kNotchTolDb);
}

// With P_hat = P the model-based scheme is the AFC loop (ModelBasedErrorMap test above): same
// margins, notches and time constants.
TEST(AnalyzeTest, ModelBasedWithTheExactModelEqualsTheAfcAnalysis) {
  const StateSpace P = AppendixPlant();
  const AfcConfig c = ConfigOf(kCase2, Scheme::kModelBased);
  const Analysis a = afc::Analyze(P, c), m = afc::Analyze(P, c, {}, &P);
  EXPECT_EQ(m.margins.closed_loop_stable, a.margins.closed_loop_stable);
  EXPECT_NEAR(*m.margins.phase_margin_deg, *a.margins.phase_margin_deg, 1e-9);
  EXPECT_NEAR(m.harmonics[0].notch_depth_db, a.harmonics[0].notch_depth_db, 1e-7);
  EXPECT_NEAR(m.harmonics[0].time_constant_s, a.harmonics[0].time_constant_s,
              1e-9 * a.harmonics[0].time_constant_s);
  // With a mismatched model the notch is that of (1 - Q (P_hat - P)) / (1 - Q P_hat).
  const StateSpace Ph = MismatchedModel();
  const Analysis mm = afc::Analyze(P, c, {}, &Ph);
  EXPECT_NEAR(mm.harmonics[0].notch_depth_db, BruteForceNotch(P, kCase2, 0, 0.5, &Ph).db,
              kNotchTolDb);
}

TEST(AnalyzeTest, BadArgumentsThrow) {
  const StateSpace P = AppendixPlant();
  const AfcConfig c = ConfigOf(kCase2);
  StateSpace p20 = P;
  p20.sample_rate_hz = 20000;
  try {
    afc::Analyze(p20, c);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the plant is sampled at 20000"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(afc::Analyze(P, c, {}, &p20), std::invalid_argument);  // the model's rate
  for (double band : {0.0, -0.5, std::numeric_limits<double>::quiet_NaN(),
                      std::numeric_limits<double>::infinity()}) {
    AnalyzeOptions o;
    o.band_hz = band;
    EXPECT_THROW(afc::Analyze(P, c, o), std::invalid_argument) << band;
  }
  AnalyzeOptions o;
  o.band_points = 7;
  EXPECT_THROW(afc::Analyze(P, c, o), std::invalid_argument);
  AfcConfig bad = c;
  bad.harmonics.clear();
  EXPECT_THROW(afc::Analyze(P, bad), std::invalid_argument);
  StateSpace nan_plant = P;
  nan_plant.A(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(afc::Analyze(nan_plant, c), std::invalid_argument);
}

TEST(PredictedJsonTest, KeysAndValuesAreTheAnalysisFields) {
  const Analysis a = afc::Analyze(AppendixPlant(), ConfigOf(kCase3));
  const nlohmann::json j = afc::PredictedJson(a);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys, (std::vector<std::string>{"closed_loop_stable", "gain_margin_db",
                                            "max_pole_radius", "modulus_margin", "notch_depth_db",
                                            "phase_margin_deg", "time_constant_s"}));
  EXPECT_EQ(j["closed_loop_stable"].get<bool>(), a.margins.closed_loop_stable);
  EXPECT_EQ(j["max_pole_radius"].get<double>(), a.margins.max_pole_radius);
  EXPECT_EQ(j["gain_margin_db"].get<double>(), *a.margins.gain_margin_db);
  EXPECT_EQ(j["phase_margin_deg"].get<double>(), *a.margins.phase_margin_deg);
  EXPECT_EQ(j["modulus_margin"].get<double>(), a.margins.modulus_margin);
  ASSERT_EQ(j["notch_depth_db"].size(), 4u);
  ASSERT_EQ(j["time_constant_s"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(j["notch_depth_db"][i].get<double>(), a.harmonics[i].notch_depth_db);
    EXPECT_EQ(j["time_constant_s"][i].get<double>(), a.harmonics[i].time_constant_s);
  }
  // Absent margins and infinite time constants (|p| = 1) are null.
  Analysis b = a;
  b.margins.gain_margin_db.reset();
  b.margins.phase_margin_deg = std::numeric_limits<double>::infinity();
  b.harmonics[1].time_constant_s = std::numeric_limits<double>::infinity();
  const nlohmann::json k = afc::PredictedJson(b);
  EXPECT_TRUE(k["gain_margin_db"].is_null());
  EXPECT_TRUE(k["phase_margin_deg"].is_null());
  EXPECT_TRUE(k["time_constant_s"][1].is_null());
  EXPECT_EQ(k["time_constant_s"][0].get<double>(), a.harmonics[0].time_constant_s);
  // The object is what a flapkit.afc/1 file keeps under "predicted".
  AfcConfig c = ConfigOf(kCase3);
  c.predicted = j;
  EXPECT_EQ(afc::AfcConfigFromJson(afc::ToJson(c)).predicted, j);
}

}  // namespace
}  // namespace analyze_test
}  // namespace flapkit_test
