// Tests of ComputeMargins (sysid/margins.h) against independent references:
//  - closed forms derived by hand for textbook loops (K/(z - a), K z^-d, K/(z - 1), static gains),
//    each derivation written next to its test;
//  - a brute-force reference computed here: the loop's transfer function evaluated by plain
//    complex arithmetic from its factors (never through the library's evaluator or crossing
//    finder) on a uniform grid of 2^21 + 1 points over [0, pi] (spacing 1.5e-6 rad/sample), plus
//    uniform windows where a test asks for them, every sign change of |L| - 1 and of Im L then
//    bisected to the last bit, and the minimum of |1 + L| refined by golden section;
//  - the defining equations: at a reported gain margin k the closed loop of k L has a pole at
//    e^{j w_g}; at a reported phase margin the rotated loop has one at e^{j w_c} (certificates);
//    closed-loop growth or decay measured by simulation.
// The AFC loops are those of the seed paper: L = -P Q, eqs. (22)-(25) of [PerezArancibia2011],
// with P the Appendix plant.
#include "sysid/margins.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "util/test_util.h"

namespace flapkit_test {
namespace margins_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using sysid::ComputeMargins;
using sysid::Margins;
using sysid::MarginsOptions;
using sysid::MarginsStatus;
using sysid::StateSpace;
using Complex = std::complex<double>;

constexpr double kPi = M_PI;
constexpr double kFs = 10000.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// Tolerances.

// Crossing frequencies, library vs reference, rad/sample. Both polish to ~1e-13 or better, but
// they evaluate L differently (modal sum of the state-space model vs. products of analytic
// factors and a direct solve), and those differ by up to ~2e-10 relative next to the
// resonators (see kModulusTol); a relative error e in L moves a crossing by e / |d log L / dw|.
// Measured worst: 4e-14 (gain crossings), 9e-11 (phase crossings). 1e-9 rad/sample is
// 1.6e-6 Hz at 10 kHz.
constexpr double kCrossingTolW = 1e-9;
// Margins at each crossing, in dB and degrees. Next to a resonance 20 log10|L| and arg L change
// by up to ~1e4 per rad/sample, so the crossing-location differences above move them by up to
// ~1e-6. Measured worst: 3.6e-7 dB (truth-plant loop, a phase crossing at |L| = 7.6 beside a
// resonance), 1.4e-8 deg.
constexpr double kMarginTolDb = 5e-6;
constexpr double kMarginTolDeg = 1e-6;
// Modulus margin: the minimum of a smooth function, exact in value to the accuracy of L. The
// library's L (modal sum of the state-space model, with 2 cos w_i rounded in A) and the
// reference's (analytic Q) differ by up to 2.4e-10 relative next to the resonators (measured:
// a pole moved by eps changes L by eps / |z - p| relative, and the modal sum cancels terms
// ~100 times larger than L). Measured worst: 5.5e-11 in value, 2.2e-10 rad/sample in location
// (a flat minimum is located only to ~sqrt(eps) times the local scale of L).
constexpr double kModulusTol = 1e-9;
constexpr double kModulusTolW = 1e-7;
// Closed forms evaluated in double (acos, atan2, pow): measured worst 1.1e-13.
constexpr double kClosedFormTol = 1e-10;
// The contract's certificate threshold (issue text): |lambda - e^{jw}| < 1e-8.
constexpr double kCertificateTol = 1e-8;

// ---------------------------------------------------------------------------------------------
// State-space building blocks (the library sees only these) and their transfer functions (the
// references use only those).

StateSpace Make(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
                double D) {
  return flapkit_test::MakeStateSpace(A, B, C, D, kFs);
}

// SeriesOf(first, second): u -> first -> second -> y (util/plants.h; every system here is at kFs).

StateSpace ParallelOf(const StateSpace& g1, const StateSpace& g2) {
  const int n1 = g1.order(), n2 = g2.order();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = g1.A;
  A.bottomRightCorner(n2, n2) = g2.A;
  Eigen::VectorXd B(n1 + n2);
  B << g1.B, g2.B;
  Eigen::RowVectorXd C(n1 + n2);
  C << g1.C, g2.C;
  return Make(A, B, C, g1.D + g2.D);
}

StateSpace Scaled(StateSpace g, double k) {
  g.C *= k;
  g.D *= k;
  return g;
}

// z^-d: a shift register.
StateSpace Delay(int d) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(d, d);
  for (int i = 1; i < d; ++i) A(i, i - 1) = 1.0;
  Eigen::VectorXd B = Eigen::VectorXd::Zero(d);
  B(0) = 1.0;
  Eigen::RowVectorXd C = Eigen::RowVectorXd::Zero(d);
  C(d - 1) = 1.0;
  return Make(A, B, C, 0.0);
}

// K (z - b) / (z - a) = K + K (a - b) / (z - a).
StateSpace LeadLag(double K, double b, double a) {
  return Make(Eigen::MatrixXd::Constant(1, 1, a), Eigen::VectorXd::Constant(1, 1.0),
              Eigen::RowVectorXd::Constant(1, K * (a - b)), K);
}
Complex LeadLagTf(Complex z, double K, double b, double a) { return K * (z - b) / (z - a); }

// K / (z - a).
StateSpace FirstOrder(double K, double a) {
  return Make(Eigen::MatrixXd::Constant(1, 1, a), Eigen::VectorXd::Constant(1, 1.0),
              Eigen::RowVectorXd::Constant(1, K), 0.0);
}

// A lightly damped mode with unit DC gain: c (z + 1) / (z^2 + a1 z + a2), poles
// exp(s T) with s = -zeta w_n +- j w_n sqrt(1 - zeta^2).
struct ModeCoefficients {
  double c, a1, a2;
};
ModeCoefficients ModeOf(double hz, double zeta) {
  const double wn = 2 * kPi * hz / kFs;
  const double r = std::exp(-zeta * wn), theta = wn * std::sqrt(1 - zeta * zeta);
  const double a1 = -2 * r * std::cos(theta), a2 = r * r;
  return {(1 + a1 + a2) / 2, a1, a2};
}
StateSpace Mode(double hz, double zeta) {
  const ModeCoefficients m = ModeOf(hz, zeta);
  Eigen::MatrixXd A(2, 2);
  A << -m.a1, -m.a2, 1, 0;
  Eigen::VectorXd B(2);
  B << 1, 0;
  Eigen::RowVectorXd C(2);
  C << m.c, m.c;
  return Make(A, B, C, 0.0);
}
Complex ModeTf(Complex z, double hz, double zeta) {
  const ModeCoefficients m = ModeOf(hz, zeta);
  return m.c * (z + 1.0) / (z * z + m.a1 * z + m.a2);
}

// One term of eq. (22)/(25): -gamma (z cos phi - cos(w + phi)) / (z^2 - 2 z cos w + 1), in
// controllable canonical form (poles exactly e^{+-jw} up to rounding of 2 cos w).
StateSpace Resonator(double gamma, double phi, double w) {
  Eigen::MatrixXd A(2, 2);
  A << 2 * std::cos(w), -1, 1, 0;
  Eigen::VectorXd B(2);
  B << 1, 0;
  Eigen::RowVectorXd C(2);
  C << -gamma * std::cos(phi), gamma * std::cos(w + phi);
  return Make(A, B, C, 0.0);
}

struct Afc {
  std::vector<double> gamma, phi;
  double N = 95.238;
  double w(size_t i) const { return 2 * kPi * static_cast<double>(i + 1) / N; }
};

// Eq. (25); eq. (22) for one harmonic.
StateSpace AfcQ(const Afc& afc) {
  StateSpace q = Resonator(afc.gamma[0], afc.phi[0], afc.w(0));
  for (size_t i = 1; i < afc.gamma.size(); ++i) {
    q = ParallelOf(q, Resonator(afc.gamma[i], afc.phi[i], afc.w(i)));
  }
  return q;
}
Complex AfcQTf(Complex z, const Afc& afc) {
  Complex q = 0;
  for (size_t i = 0; i < afc.gamma.size(); ++i) {
    const double w = afc.w(i);
    q -= afc.gamma[i] * (z * std::cos(afc.phi[i]) - std::cos(w + afc.phi[i])) /
         (z * z - 2.0 * z * std::cos(w) + 1.0);
  }
  return q;
}

// Eq. (24): L = -P Q (Q first: e -> u -> y).
StateSpace AfcLoop(const StateSpace& P, const Afc& afc) {
  return Scaled(SeriesOf(AfcQ(afc), P), -1.0);
}

// G(z) = C (zI - A)^{-1} B + D of a 4-state model by a direct complex solve at each point
// (Gaussian elimination with partial pivoting, backward stable: relative error ~eps cond(zI - A),
// measured below 1e-13 for the Appendix plant on the unit circle). Independent of the library's
// FrequencyEvaluator (modal sum or Hessenberg). Polynomial coefficients would not do: the
// plant's poles cluster near z = 1, and evaluating expanded polynomials there loses ~6 digits.
std::function<Complex(Complex)> DirectResponse(const StateSpace& s) {
  EXPECT_EQ(s.order(), 4);
  std::array<std::array<double, 4>, 4> A{};
  std::array<double, 4> B{}, C{};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) A[i][j] = s.A(i, j);
    B[i] = s.B(i);
    C[i] = s.C(i);
  }
  const double D = s.D;
  // The elimination in plain arrays, not Eigen's fixed-size LU (the same algorithm): the
  // reference takes 2 million solves per loop, and under the sanitizers every small Eigen object
  // it copies costs a checked memcpy (docs/build.md).
  return [A, B, C, D](Complex z) {
    Complex M[4][5];
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) M[i][j] = (i == j ? z : Complex(0.0)) - A[i][j];
      M[i][4] = B[i];
    }
    for (int k = 0; k < 4; ++k) {
      int p = k;
      for (int i = k + 1; i < 4; ++i)
        if (std::abs(M[i][k]) > std::abs(M[p][k])) p = i;
      if (p != k)
        for (int j = k; j < 5; ++j) std::swap(M[k][j], M[p][j]);
      for (int i = k + 1; i < 4; ++i) {
        const Complex f = M[i][k] / M[k][k];
        for (int j = k + 1; j < 5; ++j) M[i][j] -= f * M[k][j];
      }
    }
    Complex x[4], y = D;
    for (int i = 3; i >= 0; --i) {
      Complex r = M[i][4];
      for (int j = i + 1; j < 4; ++j) r -= M[i][j] * x[j];
      x[i] = r / M[i][i];
      y += C[i] * x[i];
    }
    return y;
  };
}

// ---------------------------------------------------------------------------------------------
// The brute-force reference.

struct Crossing {
  double w;
  Complex L;
};
struct Reference {
  std::vector<Crossing> gain, phase;  // sorted by w
  double modulus = kInf, modulus_w = 0;
};

struct Window {
  double lo, hi;
  int points;
};

constexpr int kDenseIntervals = 1 << 21;  // 2,097,152 intervals over [0, pi]
// Grid points closer than this to a pole on the circle are not evaluated (L is infinite there).
constexpr double kPoleKeepOut = 1e-9;
// L = 0 (a zero on the circle, e.g. (z + 1) factors at w = pi) is not a phase crossing; values
// below this are taken as zero (away from their zeros the loops here have |L| >= 1e-6).
constexpr double kZeroL = 1e-12;

Reference BruteForce(const std::function<Complex(double)>& L, const std::vector<double>& poles_w,
                     const std::vector<Window>& windows = {}) {
  std::vector<double> w;
  w.reserve(kDenseIntervals + 1);
  for (int k = 0; k <= kDenseIntervals; ++k) w.push_back(kPi * k / kDenseIntervals);
  for (const Window& win : windows) {
    for (int k = 0; k <= win.points; ++k) w.push_back(win.lo + (win.hi - win.lo) * k / win.points);
  }
  std::sort(w.begin(), w.end());
  w.erase(std::unique(w.begin(), w.end()), w.end());
  w.erase(std::remove_if(w.begin(), w.end(),
                         [&](double x) {
                           if (x < 0 || x > kPi) return true;
                           for (double p : poles_w)
                             if (std::abs(x - p) < kPoleKeepOut) return true;
                           return false;
                         }),
          w.end());
  const size_t n = w.size();
  std::vector<Complex> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = L(w[i]);
  auto contains_pole = [&](double a, double b) {
    for (double p : poles_w)
      if (a < p && p < b) return true;
    return false;
  };
  // Bisection on a predicate that differs at a and b, to the last representable midpoint.
  auto bisect = [](double a, double b, const std::function<bool(double)>& pred) {
    const bool pa = pred(a);
    for (int it = 0; it < 200; ++it) {
      const double m = 0.5 * (a + b);
      if (m <= a || m >= b) break;
      (pred(m) == pa ? a : b) = m;
    }
    return 0.5 * (a + b);
  };
  Reference ref;
  for (size_t i = 0; i + 1 < n; ++i) {
    const bool above_a = std::abs(v[i]) > 1, above_b = std::abs(v[i + 1]) > 1;
    if (above_a != above_b && !contains_pole(w[i], w[i + 1])) {
      const double r = bisect(w[i], w[i + 1], [&](double x) { return std::abs(L(x)) > 1; });
      ref.gain.push_back({r, L(r)});
    }
  }
  // w = 0 and pi: L is real there.
  auto negative = [](Complex l) { return l.real() < 0 && std::abs(l) > kZeroL; };
  if (w.front() == 0.0 && negative(v.front())) ref.phase.push_back({0.0, v.front().real()});
  for (size_t i = 1; i + 2 < n; ++i) {
    const bool up_a = v[i].imag() > 0, up_b = v[i + 1].imag() > 0;
    if (up_a != up_b && !contains_pole(w[i], w[i + 1])) {
      const double r = bisect(w[i], w[i + 1], [&](double x) { return L(x).imag() > 0; });
      const Complex l = L(r);
      if (negative(l)) ref.phase.push_back({r, l});
    }
  }
  if (w.back() == kPi && negative(v.back())) ref.phase.push_back({kPi, v.back().real()});
  // Modulus margin: grid minimum, then golden section between its neighbours.
  size_t best = 0;
  for (size_t i = 0; i < n; ++i)
    if (std::abs(1.0 + v[i]) < std::abs(1.0 + v[best])) best = i;
  double a = w[best > 0 ? best - 1 : 0], b = w[std::min(best + 1, n - 1)];
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (std::abs(1.0 + L(x1)) < std::abs(1.0 + L(x2))) {
      b = x2;
    } else {
      a = x1;
    }
  }
  const double wm = 0.5 * (a + b);
  ref.modulus = std::min(std::abs(1.0 + v[best]), std::abs(1.0 + L(wm)));
  ref.modulus_w = std::abs(1.0 + v[best]) <= std::abs(1.0 + L(wm)) ? w[best] : wm;
  return ref;
}

double PhaseMarginDeg(Complex l) { return 180.0 - std::abs(std::arg(l)) * 180.0 / kPi; }
double GainMarginDb(Complex l) { return -20.0 * std::log10(std::abs(l)); }

// The library's result against the reference: every crossing (same number, same frequencies,
// same margins) and the summary margins derived here from the reference's lists.
void ExpectMatchesReference(const Margins& m, const Reference& ref) {
  EXPECT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  ASSERT_EQ(m.gain_crossings.size(), ref.gain.size());
  for (size_t i = 0; i < ref.gain.size(); ++i) {
    SCOPED_TRACE("gain crossing " + std::to_string(i) + " at w = " + std::to_string(ref.gain[i].w));
    EXPECT_NEAR(m.gain_crossings[i].w, ref.gain[i].w, kCrossingTolW);
    EXPECT_NEAR(m.gain_crossings[i].hz, ref.gain[i].w * kFs / (2 * kPi), kCrossingTolW * kFs);
    EXPECT_NEAR(m.gain_crossings[i].phase_margin_deg, PhaseMarginDeg(ref.gain[i].L), kMarginTolDeg);
  }
  ASSERT_EQ(m.phase_crossings.size(), ref.phase.size()) << [&] {
    std::string s = "library:";
    for (const auto& c : m.phase_crossings) {
      s += " " + std::to_string(c.w) + " (" + std::to_string(c.gain_margin_db) + " dB)";
    }
    s += "; reference:";
    for (const auto& c : ref.phase) s += " " + std::to_string(c.w);
    return s;
  }();
  for (size_t i = 0; i < ref.phase.size(); ++i) {
    SCOPED_TRACE("phase crossing " + std::to_string(i) +
                 " at w = " + std::to_string(ref.phase[i].w));
    EXPECT_NEAR(m.phase_crossings[i].w, ref.phase[i].w, kCrossingTolW);
    EXPECT_NEAR(m.phase_crossings[i].gain_margin_db, GainMarginDb(ref.phase[i].L), kMarginTolDb);
    EXPECT_LT(m.phase_crossings[i].loop_gain, 0.0);
  }
  // Gain margin: the smallest 1/|L| > 1 over the reference's phase crossings.
  std::optional<Crossing> gm;
  for (const Crossing& c : ref.phase)
    if (std::abs(c.L) < 1 && (!gm || std::abs(c.L) > std::abs(gm->L))) gm = c;
  ASSERT_EQ(m.gain_margin_db.has_value(), gm.has_value());
  if (gm) {
    EXPECT_NEAR(*m.gain_margin_db, GainMarginDb(gm->L), kMarginTolDb);
    EXPECT_NEAR(*m.gain_margin_w, gm->w, kCrossingTolW);
  }
  // Phase and delay margins.
  std::optional<Crossing> pm;
  std::optional<double> dm;
  for (const Crossing& c : ref.gain) {
    if (!pm || PhaseMarginDeg(c.L) < PhaseMarginDeg(pm->L)) pm = c;
    const double d = (PhaseMarginDeg(c.L) * kPi / 180) / c.w;
    if (!dm || d < *dm) dm = d;
  }
  ASSERT_EQ(m.phase_margin_deg.has_value(), pm.has_value());
  ASSERT_EQ(m.delay_margin_samples.has_value(), dm.has_value());
  if (pm) {
    EXPECT_NEAR(*m.phase_margin_deg, PhaseMarginDeg(pm->L), kMarginTolDeg);
    EXPECT_NEAR(*m.phase_margin_w, pm->w, kCrossingTolW);
    EXPECT_NEAR(*m.delay_margin_samples, *dm, 1e-6 * *dm);
  }
  EXPECT_NEAR(m.modulus_margin, ref.modulus, kModulusTol);
  EXPECT_NEAR(m.modulus_margin_w, ref.modulus_w, kModulusTolW);
}

// Independent check of a certificate: the closed loop of c L (c complex), built here, has an
// eigenvalue at e^{jw}. Returns min |lambda - e^{jw}|.
double ClosedLoopDistance(const StateSpace& L, Complex c, double w) {
  const Complex g = c / (1.0 + c * L.D);
  const Eigen::MatrixXcd Acl = L.A.cast<Complex>() - g * (L.B * L.C).cast<Complex>();
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(Acl, false);
  EXPECT_EQ(es.info(), Eigen::Success);
  return (es.eigenvalues().array() - std::polar(1.0, w)).abs().minCoeff();
}

void ExpectCertified(const StateSpace& L, const Margins& m) {
  if (m.gain_margin) {
    ASSERT_TRUE(m.gain_margin_certificate_residual.has_value());
    EXPECT_LT(*m.gain_margin_certificate_residual, kCertificateTol);
    EXPECT_LT(ClosedLoopDistance(L, *m.gain_margin, *m.gain_margin_w), kCertificateTol);
  }
  if (m.phase_margin_deg) {
    ASSERT_TRUE(m.phase_margin_certificate_residual.has_value());
    EXPECT_LT(*m.phase_margin_certificate_residual, kCertificateTol);
    EXPECT_NEAR(std::abs(*m.phase_margin_rotation_deg), *m.phase_margin_deg, 1e-12);
    const Complex c = std::polar(1.0, *m.phase_margin_rotation_deg * kPi / 180);
    EXPECT_LT(ClosedLoopDistance(L, c, *m.phase_margin_w), kCertificateTol);
  }
}

// The seed paper's loops.
const Afc kCase2{{-0.001}, {0.4}};                                          // eq. (22)
const Afc kCase3{{0.001, 0.001, 0.0005, 0.00001}, {0.4, 0.0, -0.1, -0.8}};  // eq. (25)

std::vector<double> ResonatorAngles(const Afc& afc) {
  std::vector<double> w;
  for (size_t i = 0; i < afc.gamma.size(); ++i) w.push_back(afc.w(i));
  return w;
}

// Reference response of -P Q with P the Appendix plant, from its transfer function.
std::function<Complex(double)> AfcLoopResponse(const std::function<Complex(Complex)>& P,
                                               const Afc& afc) {
  return [P, afc](double w) {
    const Complex z = std::polar(1.0, w);
    return -P(z) * AfcQTf(z, afc);
  };
}

// Average growth rate per sample of the closed loop x(k+1) = A_cl x(k), measured by simulation
// (a power iteration, independent of any eigenvalue solver): log of the dominant pole radius.
double MeasuredLogRadius(const StateSpace& L, int samples) {
  const Eigen::MatrixXd Acl = L.A - L.B * L.C / (1.0 + L.D);
  Eigen::VectorXd x = WhiteNoise(L.order(), 1.0, 5);
  double log_norm = 0, log_at_half = 0;
  for (int k = 1; k <= samples; ++k) {
    x = Acl * x;
    const double s = x.norm();
    x /= s;
    log_norm += std::log(s);
    if (k == samples / 2) log_at_half = log_norm;
  }
  return (log_norm - log_at_half) / (samples - samples / 2);
}

// ---------------------------------------------------------------------------------------------
// Options and caller mistakes.

TEST(MarginsOptionsTest, DefaultsAreValid) { EXPECT_EQ(MarginsOptions().Validate(), ""); }

TEST(MarginsOptionsTest, InvalidOptionsThrowNamingTheOption) {
  const StateSpace L = FirstOrder(0.5, 0.5);
  const std::vector<std::pair<std::string, std::function<void(MarginsOptions&)>>> cases = {
      {"linear_points", [](MarginsOptions& o) { o.linear_points = 3; }},
      {"log_points", [](MarginsOptions& o) { o.log_points = 1; }},
      {"min_log_w", [](MarginsOptions& o) { o.min_log_w = 0; }},
      {"local_radius", [](MarginsOptions& o) { o.local_radius = -1; }},
      {"local_ratio", [](MarginsOptions& o) { o.local_ratio = 1.0; }},
      {"min_offset", [](MarginsOptions& o) { o.min_offset = NAN; }},
      {"unit_circle_tol", [](MarginsOptions& o) { o.unit_circle_tol = 0.5; }},
      {"root_tol", [](MarginsOptions& o) { o.root_tol = 0; }},
      {"certificate_tol", [](MarginsOptions& o) { o.certificate_tol = 2; }},
  };
  for (const auto& [name, set] : cases) {
    SCOPED_TRACE(name);
    MarginsOptions o;
    set(o);
    EXPECT_NE(o.Validate().find(name), std::string::npos) << o.Validate();
    try {
      ComputeMargins(L, o);
      ADD_FAILURE() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST(MarginsTest, IllPosedLoopThrows) {
  // L = -1 + 0.5/(z - 0.5): 1 + L = 0.5/(z - 0.5) has no proper inverse.
  StateSpace L = FirstOrder(0.5, 0.5);
  L.D = -1.0;
  try {
    ComputeMargins(L);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ill-posed"), std::string::npos) << e.what();
  }
}

TEST(MarginsTest, InvalidModelThrows) {
  StateSpace L = FirstOrder(0.5, 0.5);
  L.B.resize(2);
  L.B << 1, 2;
  EXPECT_THROW(ComputeMargins(L), std::invalid_argument);
  StateSpace M = FirstOrder(0.5, 0.5);
  M.A(0, 0) = NAN;
  EXPECT_THROW(ComputeMargins(M), std::invalid_argument);
  StateSpace N = FirstOrder(0.5, 0.5);
  N.sample_rate_hz = 0;
  EXPECT_THROW(ComputeMargins(N), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Textbook loops with closed forms.

// L = K / (z - a), K = 1.2, a = 0.5.
//  |L| = 1 <=> |e^{jw} - a|^2 = 1 - 2 a cos w + a^2 = K^2 <=> cos w_c = (1 + a^2 - K^2) / (2a).
//  arg L = -atan2(sin w, cos w - a); PM = 180 - |arg L|; delay margin PM [rad] / w_c.
//  Im L = 0 only at w = 0 (L = K/(1 - a) > 0) and w = pi (L = -K/(1 + a) < 0): GM = (1 + a)/K.
//  |1 + L| = |z - a + K| / |z - a|: with c = cos w, |1 + L|^2 = (1 + (K-a)^2 + 2 (K-a) c) /
//  (1 + a^2 - 2 a c), increasing in c for K > a > 0, so the minimum is at w = pi:
//  |1 - K/(1 + a)|.  Closed-loop pole a - K.
TEST(MarginsTest, FirstOrderLagMatchesClosedForm) {
  const double K = 1.2, a = 0.5;
  const Margins m = ComputeMargins(FirstOrder(K, a));
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  const double wc = std::acos((1 + a * a - K * K) / (2 * a));
  const double pm = 180.0 - std::atan2(std::sin(wc), std::cos(wc) - a) * 180 / kPi;
  ASSERT_EQ(m.gain_crossings.size(), 1u);
  EXPECT_NEAR(m.gain_crossings[0].w, wc, kClosedFormTol);
  ASSERT_TRUE(m.phase_margin_deg.has_value());
  EXPECT_NEAR(*m.phase_margin_deg, pm, kClosedFormTol);
  EXPECT_NEAR(*m.phase_margin_hz, wc * kFs / (2 * kPi), kClosedFormTol * kFs);
  EXPECT_NEAR(*m.delay_margin_samples, pm * kPi / 180 / wc, kClosedFormTol);
  // L lies below the real axis at w_c: a delay rotates it straight onto -1.
  EXPECT_NEAR(*m.destabilizing_delay_samples, *m.delay_margin_samples, kClosedFormTol);
  ASSERT_EQ(m.phase_crossings.size(), 1u);
  EXPECT_EQ(m.phase_crossings[0].w, kPi);
  EXPECT_NEAR(m.phase_crossings[0].loop_gain, -K / (1 + a), kClosedFormTol);
  ASSERT_TRUE(m.gain_margin.has_value());
  EXPECT_NEAR(*m.gain_margin, (1 + a) / K, kClosedFormTol);
  EXPECT_NEAR(*m.gain_margin_db, 20 * std::log10((1 + a) / K), kClosedFormTol);
  EXPECT_NEAR(*m.gain_margin_hz, kFs / 2, kClosedFormTol);
  EXPECT_NEAR(m.modulus_margin, 1 - K / (1 + a), kClosedFormTol);
  EXPECT_NEAR(m.modulus_margin_w, kPi, 1e-6);
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, std::abs(a - K), kClosedFormTol);
  ExpectCertified(FirstOrder(K, a), m);
  EXPECT_TRUE(m.unit_circle_pole_w.empty());
}

// Same loop with K = 0.3: |L| <= K / (1 - a) = 0.6 < 1, no gain crossing, so no phase or delay
// margin; GM = (1 + a)/K = 5 at pi; modulus margin 1 - K/(1 + a) = 0.8 at pi.
TEST(MarginsTest, FirstOrderLagWithoutGainCrossing) {
  const double K = 0.3, a = 0.5;
  const Margins m = ComputeMargins(FirstOrder(K, a));
  EXPECT_TRUE(m.gain_crossings.empty());
  EXPECT_FALSE(m.phase_margin_deg.has_value());
  EXPECT_FALSE(m.delay_margin_samples.has_value());
  ASSERT_TRUE(m.gain_margin.has_value());
  EXPECT_NEAR(*m.gain_margin, 5.0, kClosedFormTol);
  EXPECT_NEAR(*m.gain_margin_db, 20 * std::log10(5.0), kClosedFormTol);
  EXPECT_NEAR(m.modulus_margin, 0.8, kClosedFormTol);
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 0.2, kClosedFormTol);
  ExpectCertified(FirstOrder(K, a), m);
}

// L = K z^-d, K = 0.5: |L| = K, no gain crossing. arg L = -w d = -pi (2m + 1) at
// w = (2m + 1) pi / d <= pi: phase crossings with L = -K, GM = 1/K = 6.02 dB at the lowest one.
// w = pi is one exactly when d is odd. Closed loop z^d + K = 0: radius K^{1/d}. |1 + L| >= 1 - K.
TEST(MarginsTest, PureDelayPhaseCrossings) {
  const double K = 0.5;
  for (int d = 1; d <= 5; ++d) {
    SCOPED_TRACE("d = " + std::to_string(d));
    const StateSpace L = Scaled(Delay(d), K);
    const Margins m = ComputeMargins(L);
    ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
    EXPECT_TRUE(m.gain_crossings.empty());
    std::vector<double> expected;
    for (int j = 1; j <= d; j += 2) expected.push_back(j * kPi / d);
    ASSERT_EQ(m.phase_crossings.size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_NEAR(m.phase_crossings[i].w, expected[i], kClosedFormTol);
      EXPECT_NEAR(m.phase_crossings[i].loop_gain, -K, kClosedFormTol);
      EXPECT_NEAR(m.phase_crossings[i].gain_margin_db, 20 * std::log10(1 / K), kClosedFormTol);
    }
    ASSERT_TRUE(m.gain_margin.has_value());
    EXPECT_NEAR(*m.gain_margin, 1 / K, kClosedFormTol);
    EXPECT_NEAR(*m.gain_margin_w, kPi / d, kClosedFormTol);
    EXPECT_NEAR(m.modulus_margin, 1 - K, kClosedFormTol);
    EXPECT_TRUE(m.closed_loop_stable);
    EXPECT_NEAR(m.max_pole_radius, std::pow(K, 1.0 / d), 1e-9);
    ExpectCertified(L, m);
  }
}

// L = K / (z - 1), K = 0.5: a pole exactly on the circle at w = 0, never evaluated.
//  |L| = K / (2 sin(w/2)) = 1 at w_c = 2 asin(K/2); arg(e^{jw} - 1) = pi/2 + w/2, so
//  arg L = -(90 + w/2 deg) and PM = 90 - w_c/2 (deg). L(-1) = -K/2: GM = 2/K = 4 at pi.
//  w = 0 is not a phase crossing (L is infinite there). Closed-loop pole 1 - K.
TEST(MarginsTest, IntegratorPoleOnTheUnitCircle) {
  const double K = 0.5;
  const StateSpace L = FirstOrder(K, 1.0);
  const Margins m = ComputeMargins(L);
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  ASSERT_EQ(m.unit_circle_pole_w.size(), 1u);
  EXPECT_EQ(m.unit_circle_pole_w[0], 0.0);
  const double wc = 2 * std::asin(K / 2);
  ASSERT_EQ(m.gain_crossings.size(), 1u);
  EXPECT_NEAR(m.gain_crossings[0].w, wc, kClosedFormTol);
  EXPECT_NEAR(*m.phase_margin_deg, 90 - wc / 2 * 180 / kPi, kClosedFormTol);
  ASSERT_EQ(m.phase_crossings.size(), 1u);
  EXPECT_EQ(m.phase_crossings[0].w, kPi);
  EXPECT_NEAR(*m.gain_margin, 2 / K, kClosedFormTol);
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 1 - K, kClosedFormTol);
  ExpectCertified(L, m);
}

// L = -0.5, no states: Im L = 0 everywhere; w = 0 and pi are reported. GM = 2 (6.02 dB),
// modulus margin 0.5, no gain crossing, no closed-loop poles.
TEST(MarginsTest, StaticGain) {
  const StateSpace L = Make(Eigen::MatrixXd(0, 0), Eigen::VectorXd(0), Eigen::RowVectorXd(0), -0.5);
  const Margins m = ComputeMargins(L);
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  ASSERT_EQ(m.phase_crossings.size(), 2u);
  EXPECT_EQ(m.phase_crossings[0].w, 0.0);
  EXPECT_EQ(m.phase_crossings[1].w, kPi);
  EXPECT_NEAR(*m.gain_margin, 2.0, kClosedFormTol);
  EXPECT_TRUE(m.gain_crossings.empty());
  EXPECT_NEAR(m.modulus_margin, 0.5, kClosedFormTol);
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_EQ(m.max_pole_radius, 0.0);
  EXPECT_LT(*m.gain_margin_certificate_residual, kCertificateTol);  // |1 + k D| = 0
}

// ---------------------------------------------------------------------------------------------
// Unstable closed loops.

// L = 2 z^-1: closed-loop pole -2. |L| = 2 > 1 everywhere: no gain crossing; the one phase
// crossing (pi, L = -2) has |L| > 1, so no gain margin k > 1, but it is listed, with
// 20 log10(1/2) = -6.02 dB.
TEST(MarginsTest, UnstableClosedLoopHasNoGainMargin) {
  const Margins m = ComputeMargins(Scaled(Delay(1), 2.0));
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  EXPECT_FALSE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 2.0, kClosedFormTol);
  EXPECT_FALSE(m.gain_margin.has_value());
  EXPECT_FALSE(m.gain_margin_db.has_value());
  ASSERT_EQ(m.phase_crossings.size(), 1u);
  EXPECT_NEAR(m.phase_crossings[0].gain_margin_db, -20 * std::log10(2.0), kClosedFormTol);
  EXPECT_TRUE(m.gain_crossings.empty());
  EXPECT_NEAR(m.modulus_margin, 1.0, kClosedFormTol);
}

// L = K / (z + 1), K = 0.5: pole on the circle at pi; closed-loop pole -1 - K: unstable. Yet
// L = K e^{-jw/2} / (2 cos(w/2)) never reaches the negative real axis: no phase crossing, and
// the one gain crossing (2 cos(w_c/2) = K) has PM = 180 - w_c/2 (deg), about 104.5 deg. Margins
// alone do not certify stability; the closed-loop poles do.
TEST(MarginsTest, LargePhaseMarginDoesNotMeanStable) {
  const double K = 0.5;
  const StateSpace L = FirstOrder(K, -1.0);
  const Margins m = ComputeMargins(L);
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  ASSERT_EQ(m.unit_circle_pole_w.size(), 1u);
  EXPECT_NEAR(m.unit_circle_pole_w[0], kPi, 1e-15);
  EXPECT_FALSE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 1 + K, kClosedFormTol);
  const double wc = 2 * std::acos(K / 2);
  ASSERT_EQ(m.gain_crossings.size(), 1u);
  EXPECT_NEAR(m.gain_crossings[0].w, wc, kClosedFormTol);
  EXPECT_NEAR(*m.phase_margin_deg, 180 - wc / 2 * 180 / kPi, kClosedFormTol);
  EXPECT_TRUE(m.phase_crossings.empty());
  EXPECT_FALSE(m.gain_margin.has_value());
  ExpectCertified(L, m);
}

// L = K / (z - 1.2), K = 0.5: open-loop unstable, closed-loop pole 1.2 - K = 0.7 (stable).
// Phase crossings at w = 0 (L = K / (1 - 1.2) = -2.5, |L| > 1: a gain-reduction margin,
// -7.96 dB) and at pi (L = -K / 2.2): GM = 4.4 = 12.87 dB, where 1.2 - 4.4 K = -1.
TEST(MarginsTest, OpenLoopUnstableLoopStabilizedByFeedback) {
  const double K = 0.5, a = 1.2;
  const StateSpace L = FirstOrder(K, a);
  const Margins m = ComputeMargins(L);
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, a - K, kClosedFormTol);
  ASSERT_EQ(m.phase_crossings.size(), 2u);
  EXPECT_EQ(m.phase_crossings[0].w, 0.0);
  EXPECT_NEAR(m.phase_crossings[0].loop_gain, K / (1 - a), kClosedFormTol);
  EXPECT_LT(m.phase_crossings[0].gain_margin_db, 0.0);
  EXPECT_EQ(m.phase_crossings[1].w, kPi);
  ASSERT_TRUE(m.gain_margin.has_value());
  EXPECT_NEAR(*m.gain_margin, (1 + a) / K, kClosedFormTol);
  EXPECT_NEAR(*m.gain_margin_w, kPi, kClosedFormTol);
  ExpectCertified(L, m);
}

// A bi-proper loop with feed-through (D = -0.8, the (1 + D)^{-1} paths), against brute force
// and closed forms: L = -0.8 (z + 0.5) / (z - 0.6). L(-1) = -0.8 (-0.5)/(-1.6) = -0.25, so
// GM = 4 at pi: 1 + 4 L = 0 <=> (z - 0.6) - 3.2 (z + 0.5) = 0 <=> z = -1. Closed loop
// (z - 0.6) - 0.8 (z + 0.5) = 0: z = 5 (unstable).
TEST(MarginsTest, BiproperLoopWithFeedthrough) {
  const double K = -0.8, b = -0.5, a = 0.6;
  const StateSpace L = LeadLag(K, b, a);
  const Margins m = ComputeMargins(L);
  const Reference ref =
      BruteForce([&](double w) { return LeadLagTf(std::polar(1.0, w), K, b, a); }, {});
  ExpectMatchesReference(m, ref);
  EXPECT_NEAR(*m.gain_margin, 4.0, kClosedFormTol);
  EXPECT_FALSE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 5.0, 1e-12);
  ExpectCertified(L, m);
}

// ---------------------------------------------------------------------------------------------
// The seed paper's loops, against brute force.

// The AFC loop L = -P Q of `afc` on the Appendix plant P and its margins, checked against the
// brute-force reference (ExpectMatchesReference) and certified (ExpectCertified).
struct CheckedLoop {
  StateSpace L;
  Margins m;
};
CheckedLoop CheckedAppendixLoop(const Afc& afc) {
  const StateSpace P = AppendixPlant();
  CheckedLoop c{AfcLoop(P, afc), Margins()};
  c.m = ComputeMargins(c.L);
  ExpectMatchesReference(c.m,
                         BruteForce(AfcLoopResponse(DirectResponse(P), afc), ResonatorAngles(afc)));
  ExpectCertified(c.L, c.m);
  return c;
}

// Case 2 of [PerezArancibia2011]: L = -P Q, Q of eq. (22) with gamma = -0.001, phi = 0.4 rad,
// N = 95.238, P the Appendix plant; one resonator pole exactly on the unit circle at 105 Hz.
// Values found (docs/margins.md): GM 34.7022 dB at 60.318 Hz, PM 38.4652 deg at 103.7235 Hz,
// modulus margin 0.6158, closed loop stable with max pole radius 0.99949. The contract's
// example (docs/cli.md, flapkit.afc/1 "predicted") prints the same loop as 34.7 dB, 38.5 deg,
// 0.62, 0.9995. Octave's `margin` (control package) gives GM 85.2172 dB at 1629.91 Hz and no
// gain crossover (PM 180): it takes the last phase crossing and misses the two gain crossings
// at +-1.3 Hz around the resonance; 1629.91 Hz is indeed a phase crossing, not the smallest.
TEST(MarginsAfcTest, Case2MatchesBruteForce) {
  const auto [L, m] = CheckedAppendixLoop(kCase2);
  // The values, to the digits written in docs/margins.md.
  ASSERT_TRUE(m.gain_margin_db && m.phase_margin_deg);
  EXPECT_NEAR(*m.gain_margin_db, 34.7022, 1e-4);
  EXPECT_NEAR(*m.gain_margin_hz, 60.3178, 1e-4);
  EXPECT_NEAR(*m.phase_margin_deg, 38.4652, 1e-4);
  EXPECT_NEAR(*m.phase_margin_hz, 103.7235, 1e-4);
  EXPECT_NEAR(m.modulus_margin, 0.615847, 1e-6);
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 0.9994915, 1e-7);
  // The contract's printed example, to its printed digits.
  EXPECT_NEAR(*m.gain_margin_db, 34.7, 0.05);
  EXPECT_NEAR(*m.phase_margin_deg, 38.5, 0.05);
  EXPECT_NEAR(m.modulus_margin, 0.62, 0.005);
  EXPECT_NEAR(m.max_pole_radius, 0.9995, 0.00005);
  // Crossings: two gain crossings around 105 Hz; phase crossings at 0, 60.3, 293.3, 1629.9 Hz.
  ASSERT_EQ(m.gain_crossings.size(), 2u);
  EXPECT_LT(m.gain_crossings[0].hz, 105.0);
  EXPECT_GT(m.gain_crossings[1].hz, 105.0);
  ASSERT_EQ(m.phase_crossings.size(), 4u);
  EXPECT_EQ(m.phase_crossings[0].w, 0.0);
  EXPECT_NEAR(m.phase_crossings[3].hz, 1629.91, 0.01);              // Octave's only one
  EXPECT_NEAR(m.phase_crossings[3].gain_margin_db, 85.2172, 1e-4);  // Octave's GM
  // The resonator pole: exactly on the circle, at 2 pi / N.
  ASSERT_EQ(m.unit_circle_pole_w.size(), 1u);
  EXPECT_NEAR(m.unit_circle_pole_w[0], 2 * kPi / kCase2.N, 1e-12);
  // Stability by simulation: the closed loop decays.
  EXPECT_LT(MeasuredLogRadius(L, 40000), 0.0);
}

// Case 3 (HRS, eq. (25), 4 harmonics, gammas and phis as printed). The paper: "a dramatic
// decrease of the phase margin value". Found: PM 1.8773 deg at 314.816 Hz (third harmonic),
// GM 45.1176 dB at 749.35 Hz, 8 gain crossings (two around each harmonic). With the Appendix
// plant the closed loop is UNSTABLE: max pole radius 1.000524 near 105.9 Hz (gamma_1 = +0.001
// has the opposite sign of case 2's -0.001; every harmonic alone, with the printed sign, gives
// a closed-loop pole just outside the circle).
TEST(MarginsAfcTest, Case3MatchesBruteForce) {
  const auto [L, m] = CheckedAppendixLoop(kCase3);
  EXPECT_EQ(m.gain_crossings.size(), 8u);
  EXPECT_EQ(m.unit_circle_pole_w.size(), 4u);
  ASSERT_TRUE(m.phase_margin_deg && m.gain_margin_db);
  EXPECT_NEAR(*m.phase_margin_deg, 1.8773, 1e-4);
  EXPECT_NEAR(*m.phase_margin_hz, 314.8163, 1e-4);
  EXPECT_NEAR(*m.gain_margin_db, 45.1176, 1e-4);
  EXPECT_LT(*m.phase_margin_deg, 38.4652 / 10);  // the drop from case 2
  EXPECT_FALSE(m.closed_loop_stable);
  EXPECT_NEAR(m.max_pole_radius, 1.000524, 1e-6);
  // Instability confirmed by simulation, growth rate to the simulation's accuracy (the norm of
  // an oscillating mode wobbles by a bounded factor: ~1e-4 over 20,000 samples, measured).
  const double rate = MeasuredLogRadius(L, 40000);
  EXPECT_GT(rate, 0.0);
  EXPECT_NEAR(rate, std::log(m.max_pole_radius), 2e-4);
}

// The closed-loop radius against the paper's own time-varying law, eqs. (12)-(18) with
// e_y = y + r, r(k) = -sin(2 pi k / N) (paper_facts.md), simulated on the Appendix plant from
// zero state: an independent check of the LTI equivalent, eqs. (22)-(25), and of
// closed_loop_stable. Case 2 converges (e_y falls to rounding level); case 3 diverges at the
// rate of the largest closed-loop pole: over 100,000 samples the peak |e_y| per cycle grows by
// max_pole_radius^100000 (a factor e^52 for case 3), to within the wobble of a per-cycle peak
// (a factor <= 10, i.e. 2.3e-5 in the rate).
double SimulatedGrowthRate(const Afc& afc, double* final_error) {
  const StateSpace P = AppendixPlant();
  const size_t h = afc.gamma.size();
  std::vector<double> alpha(h, 0.0), beta(h, 0.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(P.order());
  double e_prev = 0;
  const long n = 200000, cycle = 96;
  double peak_mid = 0, peak_end = 0;
  for (long k = 0; k < n; ++k) {
    double u = 0;
    for (size_t i = 0; i < h; ++i) {
      const double t = 2 * kPi * static_cast<double>(i + 1) * static_cast<double>(k) / afc.N;
      alpha[i] += afc.gamma[i] * e_prev * std::sin(t + afc.phi[i]);  // eq. (13)/(17)
      beta[i] += afc.gamma[i] * e_prev * std::cos(t + afc.phi[i]);   // eq. (14)/(18)
      u -= alpha[i] * std::sin(t) + beta[i] * std::cos(t);           // eq. (12)/(16)
    }
    const double y = P.C.dot(x) + P.D * u;
    const double e = y - std::sin(2 * kPi * static_cast<double>(k) / afc.N);
    x = P.A * x + P.B * u;
    e_prev = e;
    if (k >= n / 2 - cycle && k < n / 2) peak_mid = std::max(peak_mid, std::abs(e));
    if (k >= n - cycle) peak_end = std::max(peak_end, std::abs(e));
  }
  *final_error = peak_end;
  return std::log(peak_end / peak_mid) / (n / 2);
}

TEST(MarginsAfcTest, AdaptiveLawAgreesWithClosedLoopStability) {
  const StateSpace P = AppendixPlant();
  double e2 = 0, e3 = 0;
  SimulatedGrowthRate(kCase2, &e2);
  EXPECT_TRUE(ComputeMargins(AfcLoop(P, kCase2)).closed_loop_stable);
  EXPECT_LT(e2, 1e-9);  // converged: r is cancelled
  const Margins m3 = ComputeMargins(AfcLoop(P, kCase3));
  const double rate3 = SimulatedGrowthRate(kCase3, &e3);
  EXPECT_FALSE(m3.closed_loop_stable);
  EXPECT_GT(e3, 1e10);  // diverged
  EXPECT_NEAR(rate3, std::log(m3.max_pole_radius), 5e-5);
}

// Case 3 with case 2's sign of gamma_1: still unstable (the 210 Hz harmonic), PM 1.83 deg.
TEST(MarginsAfcTest, Case3WithCase2SignOfGamma1) {
  Afc afc = kCase3;
  afc.gamma[0] = -0.001;
  const Margins m = CheckedAppendixLoop(afc).m;
  EXPECT_FALSE(m.closed_loop_stable);
  EXPECT_NEAR(*m.phase_margin_deg, 1.8349, 1e-4);
}

// AFC (case 2's Q) on a plant with a mode of damping ratio 0.01 at 118.36 Hz (the paper's
// natural frequency) and one sample of delay: resonances of L near 105 Hz (Q, on the circle)
// and 118 Hz (the plant, |P| = 50 there), with several gain crossings.
TEST(MarginsAfcTest, PlantModeWithDampingRatio001) {
  const double hz = 118.36, zeta = 0.01;
  const StateSpace P = SeriesOf(Mode(hz, zeta), Delay(1));
  const StateSpace L = AfcLoop(P, kCase2);
  const Margins m = ComputeMargins(L);
  const Reference ref = BruteForce(
      [&](double w) {
        const Complex z = std::polar(1.0, w);
        return -ModeTf(z, hz, zeta) / z * AfcQTf(z, kCase2);
      },
      ResonatorAngles(kCase2));
  ExpectMatchesReference(m, ref);
  ExpectCertified(L, m);
  EXPECT_GE(m.gain_crossings.size(), 2u);
}

// A mode with damping ratio 1e-4 at 500 Hz (resonance half-width zeta w_n = 3e-5 rad/sample,
// 20 points of the dense grid), gain 0.01 and one sample of delay: L peaks at 50. The
// reference adds a uniform window of 2e5 points (spacing 1e-8) around the mode.
TEST(MarginsTest, VeryLightlyDampedModeIsResolved) {
  const double hz = 500, zeta = 1e-4, K = 0.01;
  const StateSpace L = Scaled(SeriesOf(Mode(hz, zeta), Delay(1)), K);
  const Margins m = ComputeMargins(L);
  const double wn = 2 * kPi * hz / kFs;
  const Reference ref = BruteForce(
      [&](double w) {
        const Complex z = std::polar(1.0, w);
        return K * ModeTf(z, hz, zeta) / z;
      },
      {}, {{wn - 1e-3, wn + 1e-3, 200000}});
  ExpectMatchesReference(m, ref);
  ExpectCertified(L, m);
  EXPECT_EQ(m.gain_crossings.size(), 2u);
}

// Two lightly damped modes (300 Hz, zeta 0.02; 1200 Hz, zeta 0.01), gain 0.4, two samples of
// delay: |L| = 0.8 at DC and peaks of ~10 and ~20: four gain crossings (171, 339, 947, 1416 Hz).
TEST(MarginsTest, SeveralGainCrossings) {
  const double K = 0.4;
  const StateSpace L = Scaled(SeriesOf(ParallelOf(Mode(300, 0.02), Mode(1200, 0.01)), Delay(2)), K);
  const Margins m = ComputeMargins(L);
  const Reference ref = BruteForce(
      [&](double w) {
        const Complex z = std::polar(1.0, w);
        return K * (ModeTf(z, 300, 0.02) + ModeTf(z, 1200, 0.01)) / (z * z);
      },
      {});
  ExpectMatchesReference(m, ref);
  ExpectCertified(L, m);
  EXPECT_EQ(m.gain_crossings.size(), 4u);
}

// The shipped SYNTHETIC truth plant (12 states, data/truth_plant.json) with the 4-harmonic Q
// (20 states). Reference: the plant's transfer function from the block coefficients its
// provenance lists (P4 / dc, two modes, anti-alias filter, 2-sample delay), not its matrices.
TEST(MarginsAfcTest, TruthPlantWithFourHarmonics) {
  const StateSpace P = sysid::ReadStateSpace(SourcePath("data/truth_plant.json"));
  const nlohmann::json blocks = P.provenance.at("blocks");
  const auto P4 = DirectResponse(AppendixPlant());
  const double p4_dc = 0.9955447796097237;  // data/PROVENANCE.md
  std::vector<std::array<double, 5>> biquads;
  for (const auto& b : blocks) {
    if (b.contains("b0_b1_b2_a1_a2"))
      biquads.push_back(b.at("b0_b1_b2_a1_a2").get<std::array<double, 5>>());
  }
  ASSERT_EQ(biquads.size(), 3u);
  auto plant = [&](Complex z) {
    Complex g = P4(z) / p4_dc / (z * z);
    for (const auto& q : biquads) g *= (q[0] * z * z + q[1] * z + q[2]) / (z * z + q[3] * z + q[4]);
    return g;
  };
  // The reference plant is the file's plant (checked at a few frequencies).
  for (double f : {10.0, 118.0, 1000.0, 4000.0}) {
    const Complex z = std::polar(1.0, 2 * kPi * f / kFs);
    EXPECT_NEAR(std::abs(plant(z) - P.Evaluate(f)), 0.0, 1e-12 * std::abs(plant(z)));
  }
  Afc afc = kCase2;
  afc.gamma = {-0.001, 0.0005, 0.0002, 0.0001};
  afc.phi = {0.4, 0.4, 0.4, 0.4};
  const StateSpace L = AfcLoop(P, afc);
  const Margins m = ComputeMargins(L);
  const Reference ref = BruteForce(
      [&](double w) {
        const Complex z = std::polar(1.0, w);
        return -plant(z) * AfcQTf(z, afc);
      },
      ResonatorAngles(afc));
  ExpectMatchesReference(m, ref);
  ExpectCertified(L, m);
}

// ---------------------------------------------------------------------------------------------
// Certificates.

// The certificate functions tell right margins from wrong ones: a gain 0.1% off, the rotation
// with the wrong sign, or the right factor at a frequency 1e-4 rad/sample off all leave the
// nearest closed-loop pole far (>= 1e-7) from e^{jw}.
TEST(MarginsCertificateTest, RejectsWrongMargins) {
  const StateSpace L = AfcLoop(AppendixPlant(), kCase2);
  const Margins m = ComputeMargins(L);
  ASSERT_TRUE(m.gain_margin && m.phase_margin_deg);
  const double k = *m.gain_margin, wg = *m.gain_margin_w;
  const double alpha = *m.phase_margin_rotation_deg * kPi / 180, wc = *m.phase_margin_w;
  EXPECT_LT(sysid::GainMarginCertificate(L, k, wg), kCertificateTol);
  EXPECT_GT(sysid::GainMarginCertificate(L, k * 1.001, wg), 1e-7);
  EXPECT_GT(sysid::GainMarginCertificate(L, k / 1.001, wg), 1e-7);
  EXPECT_GT(sysid::GainMarginCertificate(L, k, wg + 1e-4), 1e-7);
  EXPECT_LT(sysid::PhaseMarginCertificate(L, alpha, wc), kCertificateTol);
  EXPECT_GT(sysid::PhaseMarginCertificate(L, -alpha, wc), 1e-7);
  EXPECT_GT(sysid::PhaseMarginCertificate(L, alpha * 1.001, wc), 1e-7);
  // Ill-posed factor: 1 + k D = 0.
  StateSpace F = LeadLag(-0.5, 0.1, 0.2);
  EXPECT_EQ(sysid::GainMarginCertificate(F, 2.0, 0.0), kInf);
}

// Every reported margin of the AFC loops is certified by the library, and the certificates
// reproduce when recomputed here from the test's own closed-loop matrices.
TEST(MarginsCertificateTest, AfcLoopsAreCertified) {
  const StateSpace P = AppendixPlant();
  for (const Afc& afc : {kCase2, kCase3}) {
    const StateSpace L = AfcLoop(P, afc);
    const Margins m = ComputeMargins(L);
    EXPECT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
    ExpectCertified(L, m);
  }
}

// A certificate tolerance nobody can meet makes the status kCertificateFailed, with the margins
// still reported.
TEST(MarginsCertificateTest, FailedCertificateIsAStatus) {
  MarginsOptions o;
  o.certificate_tol = 1e-300;
  const StateSpace L = AfcLoop(AppendixPlant(), kCase2);
  const Margins m = ComputeMargins(L, o);
  EXPECT_EQ(m.status, MarginsStatus::kCertificateFailed);
  EXPECT_NE(m.message.find("margin"), std::string::npos) << m.message;
  EXPECT_TRUE(m.gain_margin_db.has_value());
  o.certify = false;
  EXPECT_EQ(ComputeMargins(L, o).status, MarginsStatus::kSuccess);
}

// ---------------------------------------------------------------------------------------------
// Defining equations of the reported crossings, on the reference transfer function.

// The true crossing lies within kRootBracket of each reported one: |L| - 1 (gain) or Im L
// (phase) of the reference transfer function changes sign across w +- kRootBracket. (|L(w_c)|
// itself is 1 only to slope * error: next to a resonator |d log|L| / dw| reaches 1e3-1e6.)
constexpr double kRootBracket = 1e-11;

TEST(MarginsAfcTest, CrossingsSatisfyTheirDefinitions) {
  const StateSpace P = AppendixPlant();
  const auto Pt = DirectResponse(P);
  for (const Afc& afc : {kCase2, kCase3}) {
    const Margins m = ComputeMargins(AfcLoop(P, afc));
    const auto Lw = AfcLoopResponse(Pt, afc);
    for (const auto& c : m.gain_crossings) {
      SCOPED_TRACE("gain crossing at " + std::to_string(c.hz) + " Hz");
      EXPECT_NE(std::abs(Lw(c.w - kRootBracket)) > 1, std::abs(Lw(c.w + kRootBracket)) > 1);
    }
    for (const auto& c : m.phase_crossings) {
      SCOPED_TRACE("phase crossing at " + std::to_string(c.hz) + " Hz");
      const Complex l = Lw(c.w);
      if (c.w > 0 && c.w < kPi) {
        EXPECT_NE(Lw(c.w - kRootBracket).imag() > 0, Lw(c.w + kRootBracket).imag() > 0);
      }
      EXPECT_LT(std::abs(l.imag()), 1e-6 * std::abs(l));
      EXPECT_NEAR(l.real(), c.loop_gain, 1e-9 * std::abs(l));
    }
    // Delay margins: PM / w per crossing; the destabilizing delay is never smaller.
    for (const auto& c : m.gain_crossings) {
      EXPECT_NEAR(c.delay_margin_samples, c.phase_margin_deg * kPi / 180 / c.w, 1e-12);
      EXPECT_GE(c.destabilizing_delay_samples, c.delay_margin_samples - 1e-12);
    }
  }
}

}  // namespace
}  // namespace margins_test
}  // namespace flapkit_test
