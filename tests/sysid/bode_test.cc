// bode.h: BodeResponse (unwrapped phase), SummarizeResponse (DC gain, peak, modes) and
// NormalizeDcGain, each checked against a closed form or the defining equation:
//  - a pure delay z^-d, whose phase is -360 f d / f_s degrees exactly, over many turns;
//  - the two-pole resonator G(z) = K / (z^2 - 2 r cos(t) z + r^2), whose peak is known in
//    closed form (derived below) and is also checked against a 1e6-point brute-force grid;
//  - a continuous mode (w_n, zeta) mapped by z = exp(s T), recovered from the poles;
//  - the seed paper's Appendix plant ([PerezArancibia2011], paper_facts.md: "the 4-decimal
//    appendix matrices give a magnitude peak near 117.4 Hz"; normalized to 0 dB DC gain).
#include "sysid/bode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "sysid/frequency_response.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace bode_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;

// Rounding of one evaluation of a well-conditioned G: a few eps times the condition number.
constexpr double kRelTol = 1e-12;
// The peak search's promise (bode.h): its frequency to 1e-9 Hz.
constexpr double kPeakHzTol = 1e-9;
// Rounding noise of |G| near a resonance, relative (measured ~1e-14 on the resonator): a
// brute-force grid point may exceed the true maximum by this much.
constexpr double kGainNoise = 1e-13;

// "expected" with its message: EXPECT that the call throws std::invalid_argument whose what()
// contains every one of `words`.
template <typename F>
void ExpectInvalidArgument(F f, const std::vector<std::string>& words) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const std::string& w : words) {
      EXPECT_NE(std::string(e.what()).find(w), std::string::npos)
          << "missing '" << w << "' in: " << e.what();
    }
  }
}

// z^-d: a shift register of d states, u enters state 0, y reads state d-1.
sysid::StateSpace PureDelay(int d, double fs) {
  sysid::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(d, d);
  for (int i = 0; i + 1 < d; ++i) s.A(i + 1, i) = 1.0;
  s.B = Eigen::VectorXd::Zero(d);
  s.B(0) = 1.0;
  s.C = Eigen::RowVectorXd::Zero(d);
  s.C(d - 1) = 1.0;
  s.sample_rate_hz = fs;
  return s;
}

// G(z) = K / (z^2 - 2 r cos(t) z + r^2) in controllable canonical form: poles r e^{+-jt}.
sysid::StateSpace Resonator(double r, double t, double K, double fs) {
  sysid::StateSpace s;
  s.A.resize(2, 2);
  s.A << 2 * r * std::cos(t), -r * r, 1.0, 0.0;
  s.B.resize(2);
  s.B << 1.0, 0.0;
  s.C.resize(2);
  s.C << 0.0, K;
  s.sample_rate_hz = fs;
  return s;
}

// The resonator's peak, by hand. On z = e^{jw}, |z^2 - 2 r cos(t) z + r^2| = |z + r^2/z - 2r cos t|
// = |(1 + r^2) cos w - 2 r cos t + j (1 - r^2) sin w|, whose square is, with c = cos w,
//   4 r^2 c^2 - 4 r (1 + r^2) cos(t) c + 4 r^2 cos^2 t + (1 - r^2)^2.
// It is smallest at c* = (1 + r^2) cos(t) / (2 r) (when |c*| <= 1), where it equals
// (1 - r^2)^2 sin^2 t. So the peak is at w* = acos(c*) and |G|max = K / ((1 - r^2) sin t).
struct ClosedFormPeak {
  double hz, gain;
};
ClosedFormPeak ResonatorPeak(double r, double t, double K, double fs) {
  const double c = (1 + r * r) * std::cos(t) / (2 * r);
  return {std::acos(c) * fs / (2 * M_PI), std::abs(K) / ((1 - r * r) * std::sin(t))};
}

// max |G| over `points` uniformly spaced frequencies in (0, fs/2): the brute-force reference.
ClosedFormPeak BruteForcePeak(const sysid::StateSpace& s, long points) {
  const sysid::FrequencyEvaluator ev(s);
  const double nyq = 0.5 * s.sample_rate_hz;
  ClosedFormPeak best{0, -1};
  for (long k = 1; k < points; ++k) {
    const double hz = nyq * static_cast<double>(k) / static_cast<double>(points);
    const double g = std::abs(ev.AtHz(hz));
    if (g > best.gain) best = {hz, g};
  }
  return best;
}

// A random orthogonal matrix (QR of a Gaussian matrix), fixed seed.
Eigen::MatrixXd RandomOrthogonal(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = g(rng);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(M);
  return qr.householderQ();
}

// The 2 x 2 real block with eigenvalues p, conj(p).
Eigen::Matrix2d RealBlock(Complex p) {
  Eigen::Matrix2d b;
  b << p.real(), -p.imag(), p.imag(), p.real();
  return b;
}

// z = exp(s T) of the continuous pole s = w_n (-zeta + j sqrt(1 - zeta^2)).
Complex MappedPole(double fn_hz, double zeta, double fs) {
  const double wn = 2 * M_PI * fn_hz;
  return std::exp(Complex(-zeta * wn, wn * std::sqrt(1 - zeta * zeta)) / fs);
}

double SmallestSingularValue(const Eigen::MatrixXcd& M) {
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M);
  return svd.singularValues()(svd.singularValues().size() - 1);
}

// ---------------------------------------------------------------------------------------------
// BodeResponse.

TEST(BodeResponseTest, PureDelayPhaseIsUnwrappedExactlyOverManyTurns) {
  const int d = 37;
  const double fs = 1000.0;
  const sysid::StateSpace s = PureDelay(d, fs);
  std::vector<double> hz;
  for (int k = 0; k <= 1000; ++k) hz.push_back(0.5 * k);  // 0 to Nyquist, 18.5 turns
  const sysid::FrequencyResponseTable t = sysid::BodeResponse(s, hz);
  ASSERT_EQ(t.size(), hz.size());
  // Each phase is arg G plus an exact multiple of 360: the error is that of arg G at w d
  // (~d eps w rad) and of the reference, ~1e-12 degrees at -6660; nothing accumulates.
  constexpr double kPhaseTolDeg = 1e-9;
  for (size_t k = 0; k < hz.size(); ++k) {
    EXPECT_NEAR(t.phase_deg[k], -360.0 * hz[k] * d / fs, kPhaseTolDeg) << hz[k];
    EXPECT_NEAR(t.magnitude_db[k], 0.0, 1e-12) << hz[k];
  }
  EXPECT_NEAR(t.phase_deg.back(), -6660.0, kPhaseTolDeg);
}

TEST(BodeResponseTest, PureDelayPhaseStartsAtThePrincipalValue) {
  // Start where -360 f d / fs = -190: the first phase is the principal value 170, and the rest
  // follow continuously from there (the true phase plus one turn).
  const int d = 20;
  const double fs = 1000.0;
  const double f0 = 190.0 * fs / (360.0 * d);
  std::vector<double> hz;
  for (int k = 0; k < 400; ++k) hz.push_back(f0 + 1.0 * k);
  const sysid::FrequencyResponseTable t = sysid::BodeResponse(PureDelay(d, fs), hz);
  EXPECT_NEAR(t.phase_deg.front(), 170.0, 1e-9);
  for (size_t k = 0; k < hz.size(); ++k) {
    EXPECT_NEAR(t.phase_deg[k], -360.0 * hz[k] * d / fs + 360.0, 1e-9) << hz[k];
  }
}

TEST(BodeResponseTest, ColumnsMatchTheModel) {
  const sysid::StateSpace p = AppendixPlant();
  const std::vector<double> hz = sysid::LogGrid(1.0, 5000.0, 300);
  const sysid::FrequencyResponseTable t = sysid::BodeResponse(p, hz);
  EXPECT_TRUE(t.modal);
  for (size_t k = 0; k < hz.size(); ++k) {
    const Complex g = p.Evaluate(hz[k]);
    EXPECT_EQ(t.hz[k], hz[k]);
    EXPECT_NEAR(t.re[k], g.real(), kRelTol * std::abs(g));
    EXPECT_NEAR(t.im[k], g.imag(), kRelTol * std::abs(g));
    EXPECT_NEAR(t.magnitude_db[k], 20 * std::log10(std::abs(g)), 1e-11);
    // The unwrapped phase is arg G up to whole turns.
    const double turns = (t.phase_deg[k] - std::arg(g) * 180 / M_PI) / 360.0;
    EXPECT_NEAR(turns, std::round(turns), 1e-12);
    if (k > 0) {
      EXPECT_LE(std::abs(t.phase_deg[k] - t.phase_deg[k - 1]), 180.0);
    }
  }
  EXPECT_GT(t.phase_deg.front(), -180.0);
  EXPECT_LE(t.phase_deg.front(), 180.0);
}

TEST(BodeResponseTest, NegativeStaticGainStartsAtPlus180) {
  const sysid::StateSpace s = StaticGain(-2.0, 100.0);
  const sysid::FrequencyResponseTable t = sysid::BodeResponse(s, {0.0, 10.0, 50.0});
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(t.phase_deg[k], 180.0);
    EXPECT_NEAR(t.magnitude_db[k], 20 * std::log10(2.0), 1e-15);
  }
}

TEST(BodeResponseTest, RejectsBadFrequencies) {
  const sysid::StateSpace p = AppendixPlant();
  ExpectInvalidArgument([&] { sysid::BodeResponse(p, {1.0, -2.0}); }, {"hz[1]", "-2"});
  ExpectInvalidArgument([&] { sysid::BodeResponse(p, {NAN}); }, {"hz[0]", "finite"});
  ExpectInvalidArgument([&] { sysid::BodeResponse(p, {INFINITY}); }, {"hz[0]"});
  sysid::StateSpace bad = p;
  bad.B.resize(3);
  EXPECT_THROW(sysid::BodeResponse(bad, {1.0}), std::invalid_argument);
}

TEST(BodeResponseTest, CsvHasTheHeaderAndRoundTripNumbers) {
  const std::vector<double> hz = sysid::LogGrid(1.0, 5000.0, 50);
  const sysid::FrequencyResponseTable t = sysid::BodeResponse(AppendixPlant(), hz);
  const std::string csv = sysid::FrequencyResponseCsv(t);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "hz,magnitude_db,phase_deg,re,im");
  size_t row = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(row, t.size());
    std::vector<double> v;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    ASSERT_EQ(v.size(), 5u) << line;
    // Bit-for-bit: the shortest representation reads back to the same double.
    EXPECT_EQ(v[0], t.hz[row]);
    EXPECT_EQ(v[1], t.magnitude_db[row]);
    EXPECT_EQ(v[2], t.phase_deg[row]);
    EXPECT_EQ(v[3], t.re[row]);
    EXPECT_EQ(v[4], t.im[row]);
    ++row;
  }
  EXPECT_EQ(row, t.size());
}

// ---------------------------------------------------------------------------------------------
// SummarizeResponse: peak and DC gain.

TEST(SummarizeResponseTest, ResonatorPeakAndDcGainMatchTheClosedForm) {
  const double fs = 10000.0, r = 0.99, t = 2 * M_PI * 120.0 / fs, K = 0.3;
  const sysid::StateSpace s = Resonator(r, t, K, fs);
  const sysid::BodeSummary sum = sysid::SummarizeResponse(s);
  const ClosedFormPeak ref = ResonatorPeak(r, t, K, fs);
  EXPECT_NEAR(sum.peak_hz, ref.hz, kPeakHzTol);
  EXPECT_NEAR(sum.peak_gain, ref.gain, kRelTol * ref.gain);
  EXPECT_NEAR(sum.peak_db, 20 * std::log10(ref.gain), 1e-11);
  EXPECT_FALSE(sum.peak_at_band_edge);
  const double dc = K / (1 - 2 * r * std::cos(t) + r * r);
  EXPECT_TRUE(sum.dc_gain_defined);
  EXPECT_NEAR(sum.dc_gain, dc, kRelTol * dc);
  EXPECT_NEAR(sum.dc_gain_db, 20 * std::log10(dc), 1e-11);
  EXPECT_TRUE(sum.stable);
  EXPECT_NEAR(sum.max_pole_radius, r, 1e-15);

  // A 1e6-point brute-force grid (spacing 0.005 Hz) never beats the reported peak, and its best
  // point lies within one spacing of it.
  const ClosedFormPeak brute = BruteForcePeak(s, 1000000);
  EXPECT_LE(brute.gain, sum.peak_gain * (1 + kGainNoise));
  EXPECT_NEAR(brute.hz, sum.peak_hz, 0.005);
}

TEST(SummarizeResponseTest, SharpAndLowFrequencyResonancesAreFound) {
  // Bandwidth ~ (1 - r) fs / pi: 0.03 Hz for r = 0.99999, far narrower than the dense grid's
  // spacing (7e-4 relative, 0.08 Hz at 120 Hz); the pole frequencies in the grid catch it.
  const double fs = 10000.0;
  for (const auto& [r, f, K] : {std::tuple{0.99999, 120.0, 1e-6}, std::tuple{0.999, 2.0, -1e-3},
                                std::tuple{0.98, 4000.0, 2.0}}) {
    SCOPED_TRACE("r " + std::to_string(r) + ", f " + std::to_string(f));
    const double t = 2 * M_PI * f / fs;
    const sysid::BodeSummary sum = sysid::SummarizeResponse(Resonator(r, t, K, fs));
    const ClosedFormPeak ref = ResonatorPeak(r, t, K, fs);
    EXPECT_NEAR(sum.peak_hz, ref.hz, kPeakHzTol);
    EXPECT_NEAR(sum.peak_gain, ref.gain, 1e-10 * ref.gain);
  }
}

TEST(SummarizeResponseTest, LowPassPeakIsAtDcAndHighPassAtNyquist) {
  // G = (1 - a) / (z - a): |G| falls from 1 at DC.
  const sysid::StateSpace lp = flapkit_test::MakeStateSpace(
      Eigen::MatrixXd::Constant(1, 1, 0.9), Eigen::VectorXd::Constant(1, 1.0),
      Eigen::RowVectorXd::Constant(1, 0.1), 0.0, 1000.0);
  const sysid::BodeSummary a = sysid::SummarizeResponse(lp);
  EXPECT_EQ(a.peak_hz, 0.0);
  EXPECT_TRUE(a.peak_at_band_edge);
  EXPECT_NEAR(a.peak_db, 0.0, 1e-13);
  EXPECT_NEAR(a.dc_gain, 1.0, 1e-15);
  EXPECT_TRUE(a.modes.empty());
  // Pole at -0.9: |G| rises to Nyquist.
  sysid::StateSpace hp = lp;
  hp.A(0, 0) = -0.9;
  const sysid::BodeSummary b = sysid::SummarizeResponse(hp);
  EXPECT_EQ(b.peak_hz, 500.0);
  EXPECT_TRUE(b.peak_at_band_edge);
  EXPECT_NEAR(b.peak_gain, 1.0, 1e-14);  // 0.1 / |-1 + 0.9|
  EXPECT_TRUE(b.modes.empty()) << "a negative real pole is not a pole pair";
}

TEST(SummarizeResponseTest, PoleAtOneMeansNoDcGain) {
  // An integrator, y(k+1) = y(k) + u(k), with a second mode, in a rotated basis.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, 3);
  J(0, 0) = 1.0;
  J.bottomRightCorner(2, 2) = RealBlock(0.9 * std::polar(1.0, 0.4));
  const Eigen::MatrixXd Q = RandomOrthogonal(3, 5);
  sysid::StateSpace s;
  s.A = Q * J * Q.transpose();
  s.B = Q * Eigen::Vector3d(1.0, 0.5, 0.2);
  s.C = Eigen::RowVector3d(1.0, 0.3, 0.1) * Q.transpose();
  s.sample_rate_hz = 100.0;
  const sysid::BodeSummary sum = sysid::SummarizeResponse(s);
  EXPECT_FALSE(sum.dc_gain_defined);
  EXPECT_TRUE(std::isinf(sum.dc_gain));
  EXPECT_NE(sum.dc_gain_message.find("pole at z = 1"), std::string::npos) << sum.dc_gain_message;
  EXPECT_FALSE(sum.stable) << "a pole on the unit circle is not stable";
  EXPECT_FALSE(sum.warnings.empty());
  ExpectInvalidArgument([&] { sysid::NormalizeDcGain(s); }, {"infinite", "pole at z = 1"});
}

TEST(SummarizeResponseTest, ZeroAtOneMeansDcGainMinusInfinityDb) {
  // G = 1 - z^-1.
  const sysid::StateSpace s =
      flapkit_test::MakeStateSpace(Eigen::MatrixXd::Zero(1, 1), Eigen::VectorXd::Constant(1, 1.0),
                                   Eigen::RowVectorXd::Constant(1, -1.0), 1.0, 100.0);
  const sysid::BodeSummary sum = sysid::SummarizeResponse(s);
  EXPECT_FALSE(sum.dc_gain_defined);
  EXPECT_EQ(sum.dc_gain, 0.0);
  EXPECT_NE(sum.dc_gain_message.find("zero at z = 1"), std::string::npos) << sum.dc_gain_message;
  // |G| = 2 |sin(w/2)| rises to 2 at Nyquist.
  EXPECT_EQ(sum.peak_hz, 50.0);
  EXPECT_NEAR(sum.peak_gain, 2.0, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// SummarizeResponse: modes.

TEST(SummarizeResponseTest, RecoversNaturalFrequencyAndDampingOfMappedContinuousModes) {
  const double fs = 10000.0;
  struct Truth {
    double fn_hz, zeta;
  };
  // Out of frequency order on purpose; 900 Hz is not lightly damped at the default 0.3.
  const std::vector<Truth> truth = {{2500.0, 0.01}, {118.36, 0.05}, {900.0, 0.5}};
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(7, 7);
  for (int i = 0; i < 3; ++i) {
    J.block<2, 2>(2 * i, 2 * i) = RealBlock(MappedPole(truth[i].fn_hz, truth[i].zeta, fs));
  }
  J(6, 6) = 0.3;  // a real pole: not a mode
  const Eigen::MatrixXd Q = RandomOrthogonal(7, 99);
  sysid::StateSpace s;
  s.A = Q * J * Q.transpose();
  s.B = Q * Eigen::VectorXd::Ones(7);
  s.C = Eigen::RowVectorXd::Ones(7) * Q.transpose();
  s.sample_rate_hz = fs;

  const sysid::BodeSummary sum = sysid::SummarizeResponse(s);
  ASSERT_EQ(sum.pole_pairs.size(), 3u);
  ASSERT_EQ(sum.modes.size(), 2u);
  // Sorted by frequency: 118.36 Hz, 2500 Hz.
  EXPECT_NEAR(sum.modes[0].natural_frequency_hz, 118.36, 1e-12 * 118.36);
  EXPECT_NEAR(sum.modes[0].damping_ratio, 0.05, 1e-12 * 0.05);
  EXPECT_NEAR(sum.modes[1].natural_frequency_hz, 2500.0, 1e-12 * 2500.0);
  EXPECT_NEAR(sum.modes[1].damping_ratio, 0.01, 1e-12 * 0.01);
  EXPECT_NEAR(sum.modes[0].damped_frequency_hz, 118.36 * std::sqrt(1 - 0.05 * 0.05), 1e-9);
  EXPECT_NEAR(sum.pole_pairs[1].natural_frequency_hz, 900.0, 1e-12 * 900.0);
  EXPECT_NEAR(sum.pole_pairs[1].damping_ratio, 0.5, 1e-12 * 0.5);
  EXPECT_GT(sum.modes[0].pole.imag(), 0.0);

  sysid::BodeSummaryOptions wide;
  wide.damping_threshold = 0.6;
  EXPECT_EQ(sysid::SummarizeResponse(s, wide).modes.size(), 3u);
}

TEST(SummarizeResponseTest, OptionsAreValidated) {
  sysid::BodeSummaryOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.damping_threshold = 0.0;
  ExpectInvalidArgument([&] { sysid::SummarizeResponse(AppendixPlant(), o); },
                        {"damping_threshold", "(0, 1]"});
  o = {};
  o.peak_grid_points = 3;
  EXPECT_NE(o.Validate().find("peak_grid_points"), std::string::npos);
  o = {};
  o.peak_tolerance_hz = NAN;
  EXPECT_NE(o.Validate().find("peak_tolerance_hz"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// The paper's Appendix plant.

TEST(SummarizeResponseTest, AppendixPlantPeakNear117Hz) {
  const sysid::StateSpace p = AppendixPlant();
  const sysid::BodeSummary sum = sysid::SummarizeResponse(p);
  // paper_facts.md: "the 4-decimal appendix matrices give a magnitude peak near 117.4 Hz".
  EXPECT_NEAR(sum.peak_hz, 117.4, 0.1);
  EXPECT_FALSE(sum.peak_at_band_edge);
  // Cross-check the refined peak against a 1e6-point brute-force grid.
  const ClosedFormPeak brute = BruteForcePeak(p, 1000000);
  EXPECT_LE(brute.gain, sum.peak_gain * (1 + kGainNoise));
  EXPECT_NEAR(brute.hz, sum.peak_hz, 0.005);
  // The printed model was normalized to 0 dB DC gain; 4-decimal rounding leaves -0.039 dB.
  EXPECT_TRUE(sum.dc_gain_defined);
  EXPECT_NEAR(sum.dc_gain_db, 0.0, 0.05);
  EXPECT_TRUE(sum.stable);
}

TEST(SummarizeResponseTest, AppendixPlantNaturalFrequencies) {
  const sysid::StateSpace p = AppendixPlant();
  const sysid::BodeSummary sum = sysid::SummarizeResponse(p);
  // Two complex pairs. The resonance pair (the 117.4 Hz peak) has zeta 0.387 and s-plane
  // natural frequency 130.75 Hz, damped frequency 120.57 Hz; the second pair, 747.3 Hz with
  // zeta 0.088, is the only lightly damped one at the default threshold 0.3. (Values from this
  // code, checked below against the defining equation det(pI - A) = 0.)
  ASSERT_EQ(sum.pole_pairs.size(), 2u);
  EXPECT_NEAR(sum.pole_pairs[0].natural_frequency_hz, 130.75, 0.01);
  EXPECT_NEAR(sum.pole_pairs[0].damping_ratio, 0.387, 0.001);
  EXPECT_NEAR(sum.pole_pairs[0].damped_frequency_hz, 120.57, 0.01);
  EXPECT_NEAR(sum.pole_pairs[1].natural_frequency_hz, 747.28, 0.01);
  EXPECT_NEAR(sum.pole_pairs[1].damping_ratio, 0.0879, 0.0001);
  ASSERT_EQ(sum.modes.size(), 1u);
  EXPECT_EQ(sum.modes[0].natural_frequency_hz, sum.pole_pairs[1].natural_frequency_hz);
  // Each reported (f_n, zeta) maps back by z = exp(sT) to an eigenvalue of A.
  for (const sysid::Mode& m : sum.pole_pairs) {
    const Complex z = MappedPole(m.natural_frequency_hz, m.damping_ratio, p.sample_rate_hz);
    EXPECT_LT(std::abs(z - m.pole), 1e-14);
    Eigen::MatrixXcd M = -p.A.cast<Complex>();
    M.diagonal().array() += z;
    EXPECT_LT(SmallestSingularValue(M), 1e-13);
  }
}

// ---------------------------------------------------------------------------------------------
// NormalizeDcGain.

// Issue 16: the Appendix plant with one entry of A set to 1e160 gave an all-NaN response,
// "a pole at z = 1 (an integrator)" and "unstable (largest pole radius 0.9956)" at once. Its
// poles are not determined by its numbers (rounding moves them by ~eps ||A||, 1e64 after
// balancing): every judgement is refused with std::runtime_error (exit 1), never output.
TEST(SummarizeResponseTest, ModelWhosePolesRoundingDecidesIsAnError) {
  sysid::StateSpace p = AppendixPlant();
  p.A(0, 1) = 1e160;
  auto expect_error = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error([&] { sysid::SummarizeResponse(p); }, "not determined");
  expect_error([&] { sysid::JudgeStability(p); }, "not determined");
  expect_error([&] { sysid::NormalizeDcGain(p); }, "not determined");
  // A response that overflows is an error too, not a table of inf or NaN.
  sysid::StateSpace big;
  big.A = Eigen::MatrixXd::Constant(1, 1, 0.5);
  big.B = Eigen::VectorXd::Constant(1, 1e300);
  big.C = Eigen::RowVectorXd::Constant(1, 1e300);
  big.D = 0;
  big.sample_rate_hz = 100;
  expect_error([&] { sysid::BodeResponse(big, {1.0, 10.0}); }, "frequency response at 1 Hz");
  // The same judgement as bode's for a plain model: the Appendix plant is stable.
  const sysid::StabilityJudgement j = sysid::JudgeStability(AppendixPlant());
  EXPECT_TRUE(j.stable);
  EXPECT_NEAR(j.max_pole_radius, AppendixPlant().MaxPoleRadius(), 1e-15);
  EXPECT_EQ(j.warning, "");
}

TEST(NormalizeDcGainTest, AppendixPlantGetsUnitDcGainAndTheSameShape) {
  const sysid::StateSpace p = AppendixPlant();
  const double g = p.DcGain();
  const sysid::StateSpace n = sysid::NormalizeDcGain(p);
  EXPECT_NEAR(n.DcGain(), 1.0, 1e-14);
  EXPECT_EQ(n.A, p.A);
  EXPECT_EQ(n.B, p.B);
  EXPECT_EQ(n.sample_rate_hz, p.sample_rate_hz);
  for (double hz : {1.0, 117.4, 747.0, 3000.0}) {
    const Complex ref = p.Evaluate(hz) / g;
    EXPECT_LT(std::abs(n.Evaluate(hz) - ref) / std::abs(ref), 1e-13) << hz;
  }
  ASSERT_TRUE(n.provenance.contains("dc_normalization_factor"));
  EXPECT_NEAR(n.provenance["dc_normalization_factor"].get<double>(), 1.0 / g, 1e-15);
  EXPECT_EQ(n.provenance["dc_gain_before_normalization"].get<double>(), g);
  EXPECT_NEAR(sysid::SummarizeResponse(n).dc_gain_db, 0.0, 1e-13);

  // Normalizing again changes (almost) nothing, and the recorded factor still relates to p.
  const sysid::StateSpace n2 = sysid::NormalizeDcGain(n);
  EXPECT_NEAR(n2.DcGain(), 1.0, 1e-14);
  EXPECT_NEAR(n2.provenance["dc_normalization_factor"].get<double>(), 1.0 / g, 1e-15);
}

TEST(NormalizeDcGainTest, NegativeAndLargeDcGains) {
  for (const double K : {-0.3, 250.0, 1e-6}) {
    SCOPED_TRACE(K);
    const sysid::StateSpace s = Resonator(0.95, 0.2, K, 1000.0);
    const sysid::StateSpace n = sysid::NormalizeDcGain(s);
    EXPECT_NEAR(n.DcGain(), 1.0, 1e-14);
    const Complex ref = s.Evaluate(30.0) / s.DcGain();
    EXPECT_LT(std::abs(n.Evaluate(30.0) - ref) / std::abs(ref), 1e-13);
  }
}

TEST(NormalizeDcGainTest, RejectsZeroInfiniteAndUnderflowingDcGains) {
  sysid::StateSpace diff;  // G = 1 - z^-1, G(1) = 0
  diff.A = Eigen::MatrixXd::Zero(1, 1);
  diff.B = Eigen::VectorXd::Constant(1, 1.0);
  diff.C = Eigen::RowVectorXd::Constant(1, -1.0);
  diff.D = 1.0;
  ExpectInvalidArgument([&] { sysid::NormalizeDcGain(diff); },
                        {"NormalizeDcGain", "DC gain G(1) is 0", "zero at z = 1"});
  sysid::StateSpace integ = diff;  // G = 1 / (z - 1)
  integ.A(0, 0) = 1.0;
  integ.C(0) = 1.0;
  integ.D = 0.0;
  ExpectInvalidArgument([&] { sysid::NormalizeDcGain(integ); }, {"infinite", "pole at z = 1"});
  const sysid::StateSpace tiny = StaticGain(1e-320);  // 1 / G(1) overflows
  ExpectInvalidArgument([&] { sysid::NormalizeDcGain(tiny); }, {"too small"});
  sysid::StateSpace bad = AppendixPlant();
  bad.C(0) = NAN;
  EXPECT_THROW(sysid::NormalizeDcGain(bad), std::invalid_argument);
}

}  // namespace
}  // namespace bode_test
}  // namespace flapkit_test
