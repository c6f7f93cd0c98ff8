// Tests of the AFC simulators (afc/simulate.h) against independent references:
//  - a naive transcription of eqs. (10)-(18) of [PerezArancibia2011], written here: dense
//    x(k+1) = A x + B u, y = C x + D u, and every sin/cos evaluated directly as
//    sin(2 pi i k / N + phi) (in long double, so that the reference's own phase rounding stays
//    far below the tolerance);
//  - the LTI equivalence of eqs. (22)/(25): the adaptive loop and the loop closed with Q(z) give
//    the same e and u sample by sample while N is constant and u is not clipped;
//  - hand-derived properties of the scenario (phase continuity, step instants), of the clipping
//    count and of the steady-state window. Welch's estimate (afc/psd.h): tests/afc/psd_test.cc.
// The plant is the paper's Appendix 4th-order model (tests/util AppendixPlant()).
#include "afc/simulate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "afc/config.h"
#include "afc/lti_equivalent.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace simulate_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using afc::AfcConfig;
using afc::Harmonic;
using afc::Scheme;
using afc::SimulationResult;
using sysid::StateSpace;

constexpr double kFs = 10000.0;
constexpr double kN = 95.238;  // f_r = 105 Hz, Section IV-A
constexpr long double kTwoPiL = 6.283185307179586476925286766559005768L;

// Simulator vs the naive transcription. The simulator steps a transformed (modal) realisation
// and gets sin/cos from a re-anchored rotation recurrence; both agree with the dense, direct
// evaluation to rounding: measured worst 1.5e-14 (relative to max |e| and max |u|) on these
// runs.
constexpr double kTranscriptionTol = 1e-12;
// Adaptive loop vs LTI loop with Q of eq. (25). Mathematically equal; numerically the adaptive
// law accumulates alpha_i, beta_i (sums of up to 2e4 terms) where Q rotates its state, so they
// differ by ~K eps relative at worst: measured worst 1.1e-13 over 2 s at 10 kHz.
constexpr double kEquivalenceTol = 1e-9;

AfcConfig BaseConfig(Scheme scheme, std::vector<Harmonic> harmonics, double n, double seconds) {
  AfcConfig c;
  c.sample_rate_hz = kFs;
  c.samples_per_cycle = n;
  c.scheme = scheme;
  c.harmonics = std::move(harmonics);
  c.simulation.seconds = seconds;
  return c;
}

// Case 2 of Section IV-A: AFC, gamma = -0.001, phi = 0.4 rad, N = 95.238.
AfcConfig Case2(double seconds) {
  return BaseConfig(Scheme::kAfc, {{1, -0.001, 0.4}}, kN, seconds);
}

// Case 3's gains and phases with the signs of every gamma flipped. As printed, case 3 is
// unstable on the Appendix plant (closed-loop pole radius 1.0005 by the LTI analysis): to first
// order in gamma the pole near e^{j w_i} moves by -gamma_i P(e^{j w_i}) e^{-j phi_i} / 2 (from
// 1 - P Q = 0 with Q ~ -gamma e^{-j phi} / (2 (z - e^{j w}))), inward iff
// gamma_i cos(arg P(e^{j w_i}) - w_i - phi_i) > 0; with arg P - w_i = -1.87, 2.33, 1.50, 0.91
// rad that needs gamma_i < 0 for the printed phases. Radius with the flipped signs: 0.99999973
// (checked in StableCase3IsStableByTheLtiAnalysis).
AfcConfig StableCase3(double seconds) {
  return BaseConfig(Scheme::kHrs,
                    {{1, -0.001, 0.4}, {2, -0.001, 0.0}, {3, -0.0005, -0.1}, {4, -0.00001, -0.8}},
                    kN, seconds);
}

double ClosedLoopRadius(const StateSpace& plant, const AfcConfig& c) {
  return afc::ErrorSensitivity(afc::LoopGain(plant, afc::EquivalentQ(c))).MaxPoleRadius();
}

double MaxAbs(const Eigen::VectorXd& x) { return x.cwiseAbs().maxCoeff(); }

// max_k |a(k) - b(k)| / max_k |b(k)|.
double RelDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  EXPECT_EQ(a.size(), b.size());
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  return (a - b).cwiseAbs().maxCoeff() / MaxAbs(b);
}

// ---------------------------------------------------------------------------------------------
// The naive transcription of eqs. (10)-(18) (and Fig. 6 when `model` is given).

struct NaiveRun {
  Eigen::VectorXd u, y, e;
  Eigen::MatrixXd alpha, beta;
};

// theta(k) supplies the reference phase (2 pi k / N unless a test switches frequency).
NaiveRun Naive(const StateSpace& P, const AfcConfig& c, const StateSpace* model,
               const std::function<long double(long)>& theta) {
  const long K = std::lround(c.simulation.seconds * c.sample_rate_hz);
  const size_t n = c.harmonics.size();
  NaiveRun out;
  out.u.resize(K);
  out.y.resize(K);
  out.e.resize(K);
  out.alpha.resize(K, static_cast<Eigen::Index>(n));
  out.beta.resize(K, static_cast<Eigen::Index>(n));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(P.order());
  Eigen::VectorXd xm = model ? Eigen::VectorXd::Zero(model->order()) : Eigen::VectorXd();
  std::vector<double> alpha(n, 0.0), beta(n, 0.0);
  std::mt19937_64 gen(c.simulation.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  double e_prev = 0.0;  // e_y(-1) = 0
  for (long k = 0; k < K; ++k) {
    const long double th = theta(k);
    double u = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const Harmonic& h = c.harmonics[i];
      const long double ith = h.index * th;
      // Eqs. (17)-(18).
      alpha[i] += h.gamma * e_prev * static_cast<double>(std::sin(ith + h.phi_rad));
      beta[i] += h.gamma * e_prev * static_cast<double>(std::cos(ith + h.phi_rad));
      // Eq. (16).
      u -= alpha[i] * static_cast<double>(std::sin(ith)) +
           beta[i] * static_cast<double>(std::cos(ith));
      out.alpha(k, static_cast<Eigen::Index>(i)) = alpha[i];
      out.beta(k, static_cast<Eigen::Index>(i)) = beta[i];
    }
    if (c.u_limit) u = std::clamp(u, -*c.u_limit, *c.u_limit);
    double v = 0.0;
    for (const afc::DisturbanceHarmonic& d : c.simulation.disturbance) {
      v += d.amplitude * static_cast<double>(std::sin(d.index * th + d.phase_rad));
    }
    if (c.simulation.noise_std != 0.0) v += c.simulation.noise_std * normal(gen);
    const double r = -c.simulation.amplitude * static_cast<double>(std::sin(th));  // eq. (10)
    const double y = (P.C * x)(0) + P.D * u + v;
    const double e = y + r;  // eq. (11)
    if (model) {
      e_prev = (model->C * xm)(0) + model->D * u + r;  // Fig. 6: y-hat + r
      xm = model->A * xm + model->B * u;
    } else {
      e_prev = e;
    }
    x = P.A * x + P.B * u;
    out.u(k) = u;
    out.y(k) = y;
    out.e(k) = e;
  }
  return out;
}

NaiveRun Naive(const StateSpace& P, const AfcConfig& c, const StateSpace* model = nullptr) {
  const long double n = c.samples_per_cycle;
  return Naive(P, c, model, [n](long k) { return kTwoPiL * k / n; });
}

void ExpectMatchesNaive(const SimulationResult& r, const NaiveRun& ref, double tol) {
  EXPECT_LT(RelDiff(r.e, ref.e), tol);
  EXPECT_LT(RelDiff(r.u, ref.u), tol);
  EXPECT_LT(RelDiff(r.y, ref.y), tol);
  ASSERT_EQ(r.alpha.cols(), ref.alpha.cols());
  for (Eigen::Index i = 0; i < r.alpha.cols(); ++i) {
    EXPECT_LT(RelDiff(r.alpha.col(i), ref.alpha.col(i)), tol) << "alpha column " << i;
    EXPECT_LT(RelDiff(r.beta.col(i), ref.beta.col(i)), tol) << "beta column " << i;
  }
}

SimulationResult Simulate(const StateSpace& P, const AfcConfig& c,
                          const StateSpace* model = nullptr) {
  return afc::SimulateAdaptive(P, c, afc::MakeScenario(c), model);
}

// ---------------------------------------------------------------------------------------------
// Transcription.

TEST(SimulateAdaptive, StableCase3IsStableByTheLtiAnalysis) {
  const StateSpace P = AppendixPlant();
  EXPECT_LT(ClosedLoopRadius(P, Case2(1.0)), 1.0);
  EXPECT_LT(ClosedLoopRadius(P, StableCase3(1.0)), 1.0);
  AfcConfig printed = StableCase3(1.0);
  for (Harmonic& h : printed.harmonics) h.gamma = -h.gamma;
  EXPECT_GT(ClosedLoopRadius(P, printed), 1.0);  // the note in StableCase3
}

TEST(SimulateAdaptive, MatchesTranscriptionOfEqs10To14ForAfcCase2) {
  const StateSpace P = AppendixPlant();
  const AfcConfig c = Case2(2.0);
  const SimulationResult r = Simulate(P, c);
  ASSERT_EQ(r.e.size(), 20000);
  ExpectMatchesNaive(r, Naive(P, c), kTranscriptionTol);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(SimulateAdaptive, MatchesTranscriptionOfEqs16To18ForHrsWithDisturbanceAndNoise) {
  const StateSpace P = AppendixPlant();
  AfcConfig c = StableCase3(2.0);
  c.simulation.disturbance = {{2, 0.2, 0.3}, {3, 0.1, -1.0}};
  c.simulation.noise_std = 0.01;
  c.simulation.seed = 7;
  const SimulationResult r = Simulate(P, c);
  const NaiveRun ref = Naive(P, c);
  ExpectMatchesNaive(r, ref, kTranscriptionTol);
  // e stays bounded (the loop is stable): never above its first-cycle size.
  EXPECT_LT(MaxAbs(r.e.tail(10000)), MaxAbs(r.e.head(200)));
}

TEST(SimulateAdaptive, MatchesTranscriptionOfFig6ForModelBased) {
  const StateSpace P = AppendixPlant();
  StateSpace model = P;
  model.B *= 1.2;
  AfcConfig c = Case2(2.0);
  c.scheme = Scheme::kModelBased;
  c.simulation.disturbance = {{2, 0.2, 0.3}};
  const SimulationResult r = Simulate(P, c, &model);
  ExpectMatchesNaive(r, Naive(P, c, &model), kTranscriptionTol);
}

// The fast stepping paths (afc/src/simulate.cc): a real pole with feed-through, a static gain,
// a block-diagonal A used as it is, and a hidden 2 x 2 Jordan block (eigenvectors singular), which
// refuses the modal form and takes the Hessenberg path.
TEST(SimulateAdaptive, EdgePlantsMatchTranscription) {
  const AfcConfig c = Case2(0.5);
  StateSpace first_order;
  first_order.A = Eigen::MatrixXd::Constant(1, 1, 0.9);
  first_order.B = Eigen::VectorXd::Constant(1, 0.1);
  first_order.C = Eigen::RowVectorXd::Constant(1, 0.5);
  first_order.D = 0.2;
  first_order.sample_rate_hz = kFs;
  StateSpace static_gain = StaticGain(-0.7, kFs);
  StateSpace block = AppendixPlant();
  block.A.setZero();
  block.A.block(0, 0, 2, 2) << 0.99, -0.05, 0.05, 0.99;
  block.A(2, 2) = 0.5;
  block.A(3, 3) = -0.3;
  const StateSpace appendix = AppendixPlant();
  StateSpace jordan = appendix;
  jordan.A = Eigen::MatrixXd::Zero(6, 6);
  jordan.A.topLeftCorner(4, 4) = appendix.A;
  jordan.A.bottomRightCorner(2, 2) << 0.5, 1.0, 0.0, 0.5;
  jordan.B = Eigen::VectorXd::Zero(6);
  jordan.B.head(4) = appendix.B;
  jordan.C = Eigen::RowVectorXd::Zero(6);
  jordan.C.head(4) = appendix.C;
  for (const StateSpace* P : {&first_order, &static_gain, &block, &jordan}) {
    SCOPED_TRACE("plant order " + std::to_string(P->order()));
    ExpectMatchesNaive(Simulate(*P, c), Naive(*P, c), kTranscriptionTol);
  }
}

// ---------------------------------------------------------------------------------------------
// LTI equivalence, eqs. (22) and (25).

TEST(SimulateLti, EqualsAdaptiveLoopSampleBySample) {
  const StateSpace P = AppendixPlant();
  std::vector<AfcConfig> configs = {
      Case2(2.0),
      BaseConfig(Scheme::kAfc, {{1, 0.002, -2.7}}, 73.1, 2.0),
      // Gammas of both signs; phases from the first-order rule in StableCase3's note.
      BaseConfig(Scheme::kHrs,
                 {{1, -0.001, 0.4}, {2, 0.001, 2.3}, {3, -0.0005, -1.6}, {4, 0.0003, 0.9}}, kN,
                 2.0),
      BaseConfig(Scheme::kHrs,
                 {{1, 0.002, -2.7}, {2, -0.001, -1.4}, {3, 0.0008, 1.0}, {4, -0.0005, -2.9}}, 73.1,
                 2.0),
  };
  for (AfcConfig& c : configs) {
    SCOPED_TRACE("N = " + std::to_string(c.samples_per_cycle) + ", harmonics " +
                 std::to_string(c.harmonics.size()));
    c.simulation.disturbance = {{2, 0.3, 0.5}, {4, 0.05, -2.0}};
    c.simulation.noise_std = 0.02;
    c.simulation.seed = 11;
    EXPECT_LT(ClosedLoopRadius(P, c), 1.0);
    const afc::Scenario sc = afc::MakeScenario(c);
    const SimulationResult a = afc::SimulateAdaptive(P, c, sc);
    const SimulationResult l = afc::SimulateLti(P, c, sc);
    EXPECT_LT(RelDiff(l.e, a.e), kEquivalenceTol);
    EXPECT_LT(RelDiff(l.u, a.u), kEquivalenceTol);
    EXPECT_NEAR(l.rms_error, a.rms_error, kEquivalenceTol * MaxAbs(a.e));
    EXPECT_EQ(l.alpha.size(), 0);
    EXPECT_EQ(l.beta.size(), 0);
  }
}

TEST(SimulateLti, RefusesAFrequencySwitch) {
  AfcConfig c = Case2(1.0);
  c.simulation.frequency_steps = {{0.5, 135.0}};
  try {
    afc::SimulateLti(AppendixPlant(), c, afc::MakeScenario(c));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("switches frequency"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Model-based AFC (Fig. 6).

TEST(SimulateAdaptive, ModelBasedWithExactModelEqualsPlainScheme) {
  // With v = 0 and P-hat = P, y-hat = y, so e-hat = e and Fig. 6 is Fig. 5.
  const StateSpace P = AppendixPlant();
  for (AfcConfig plain : {Case2(1.0), StableCase3(1.0)}) {
    AfcConfig mb = plain;
    mb.scheme = Scheme::kModelBased;
    const SimulationResult a = Simulate(P, plain);
    const SimulationResult b = Simulate(P, mb, &P);
    EXPECT_LT(RelDiff(b.e, a.e), kTranscriptionTol);
    EXPECT_LT(RelDiff(b.u, a.u), kTranscriptionTol);
    EXPECT_LT(RelDiff(b.e_used, a.e), kTranscriptionTol);

    StateSpace wrong = P;
    wrong.B *= 1.2;
    const SimulationResult w = Simulate(P, mb, &wrong);
    // A 20 % gain error changes e-hat - e = (P-hat - P) u by 20 % of y: far above rounding.
    EXPECT_GT(RelDiff(w.e, a.e), 1e-3);
    EXPECT_GT(RelDiff(w.e_used, w.e), 1e-3);
  }
}

TEST(SimulateAdaptive, ModelArgumentMustMatchScheme) {
  const StateSpace P = AppendixPlant();
  AfcConfig mb = Case2(0.1);
  mb.scheme = Scheme::kModelBased;
  try {
    Simulate(P, mb);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("needs the model P-hat"), std::string::npos) << e.what();
  }
  try {
    Simulate(P, Case2(0.1), &P);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not model-based"), std::string::npos) << e.what();
  }
  StateSpace slow = P;
  slow.sample_rate_hz = 5000.0;
  EXPECT_THROW(Simulate(slow, Case2(0.1)), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Scenario.

TEST(MakeScenario, PhaseIsTwoPiKOverNWithoutSwitch) {
  AfcConfig c = Case2(1.0);
  c.simulation.amplitude = 0.8;
  const afc::Scenario sc = afc::MakeScenario(c);
  ASSERT_EQ(sc.theta.size(), 10000);
  for (long k : {0L, 1L, 95L, 9999L}) {
    EXPECT_EQ(sc.theta(k), 2.0 * M_PI * static_cast<double>(k) / kN);
    EXPECT_EQ(sc.samples_per_cycle(k), kN);
    EXPECT_NEAR(sc.y_d(k), 0.8 * std::sin(2.0 * M_PI * static_cast<double>(k) / kN), 1e-12);
    EXPECT_EQ(sc.r(k), -sc.y_d(k));
    EXPECT_EQ(sc.v(k), 0.0);
  }
}

TEST(MakeScenario, NoiseIsDeterministicForASeed) {
  AfcConfig c = Case2(0.2);
  c.simulation.noise_std = 0.5;
  c.simulation.seed = 42;
  const afc::Scenario a = afc::MakeScenario(c), b = afc::MakeScenario(c);
  EXPECT_EQ(a.v, b.v);  // bit for bit
  // The documented generator: noise_std * N(0, 1) from std::mt19937_64(seed).
  std::mt19937_64 gen(42);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (long k = 0; k < 5; ++k) EXPECT_EQ(a.v(k), 0.5 * nd(gen));
  c.simulation.seed = 43;
  EXPECT_NE(afc::MakeScenario(c).v, a.v);
}

TEST(MakeScenario, FrequencySwitchKeepsThetaContinuousAndLawFollowsIt) {
  // 105 Hz -> 135 Hz at t = 0.5 s (Fig. 19's switch, sooner): k_s = 5000.
  AfcConfig c = StableCase3(1.0);
  c.simulation.frequency_steps = {{0.5, 135.0}};
  const afc::Scenario sc = afc::MakeScenario(c);
  const long ks = 5000;
  const double n1 = kFs / 135.0;
  EXPECT_EQ(sc.samples_per_cycle(ks - 1), kN);
  EXPECT_EQ(sc.samples_per_cycle(ks), n1);
  // theta ~ 330 rad here: its differences carry ~1e-13 of rounding.
  constexpr double kPhaseTol = 1e-11;
  EXPECT_NEAR(sc.theta(ks - 1) - sc.theta(ks - 2), 2 * M_PI / kN, kPhaseTol);
  EXPECT_NEAR(sc.theta(ks) - sc.theta(ks - 1), 2 * M_PI / kN, kPhaseTol);  // no jump
  for (long k : {ks, ks + 1, ks + 777, 9998L}) {
    EXPECT_NEAR(sc.theta(k + 1) - sc.theta(k), 2 * M_PI / n1, kPhaseTol) << k;
  }
  EXPECT_NEAR(sc.theta(ks), 2 * M_PI * ks / kN, kPhaseTol);
  for (long k : {ks - 1, ks, ks + 33, 9999L}) {
    EXPECT_NEAR(sc.y_d(k), std::sin(sc.theta(k)), 1e-11) << k;
  }
  // The law's harmonics follow theta: the transcription driven by the switched phase.
  const long double t_s = kTwoPiL * ks / static_cast<long double>(kN);
  const long double n1l = static_cast<long double>(kFs / 135.0);
  const SimulationResult r = afc::SimulateAdaptive(AppendixPlant(), c, sc);
  const NaiveRun ref = Naive(AppendixPlant(), c, nullptr, [&](long k) {
    return k < ks ? kTwoPiL * k / static_cast<long double>(kN) : t_s + kTwoPiL * (k - ks) / n1l;
  });
  // The simulator reduces i theta(k_s) from theta(k_s) rounded to double (~330 rad, 3e-14
  // rad off) where the reference keeps long double: ~1e-13 rad per harmonic after the switch.
  // Measured 4e-14.
  ExpectMatchesNaive(r, ref, 1e-11);
}

TEST(MakeScenario, AmplitudeStepStartsAtCeilOfTsFs) {
  // 0.347 s: t_s f_s = 3470.0000000000005 in double, the step must still start at k = 3470.
  AfcConfig c = Case2(1.0);
  c.simulation.amplitude = 1.2;
  c.simulation.amplitude_steps = {{0.347, 0.95}, {0.50005, 0.5}};
  const afc::Scenario sc = afc::MakeScenario(c);
  for (long k = 0; k < 10000; ++k) {
    const double a = k < 3470 ? 1.2 : (k < 5001 ? 0.95 : 0.5);
    ASSERT_NEAR(sc.y_d(k), a * std::sin(2 * M_PI * static_cast<double>(k) / kN), 1e-12) << k;
  }
}

TEST(MakeScenario, RejectsASwitchAboveNyquist) {
  AfcConfig c = StableCase3(1.0);                  // harmonics up to 4
  c.simulation.frequency_steps = {{0.5, 1250.0}};  // 4 x 1250 = 5000 Hz = Nyquist
  try {
    afc::MakeScenario(c);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Nyquist"), std::string::npos) << e.what();
  }
  c.simulation.frequency_steps = {{0.5, 1249.0}};
  EXPECT_NO_THROW(afc::MakeScenario(c));
}

// ---------------------------------------------------------------------------------------------
// Saturation, divergence.

TEST(SimulateAdaptive, ClipsUAndCountsClippedSamples) {
  const StateSpace P = AppendixPlant();
  AfcConfig c = Case2(2.0);
  c.u_limit = 0.3;  // the unclipped case-2 input reaches ~0.6 (|1 / P(e^{jw_1})|)
  const SimulationResult r = Simulate(P, c);
  ASSERT_EQ(r.u.size(), 20000);
  EXPECT_LE(MaxAbs(r.u), 0.3);
  // Direct count: the law's output from alpha, beta (eq. (16)), recomputed here.
  long count = 0;
  for (long k = 0; k < r.u.size(); ++k) {
    const long double th = kTwoPiL * k / static_cast<long double>(kN);
    const double a = r.alpha(k, 0), b = r.beta(k, 0);
    const double u_law =
        -(a * static_cast<double>(std::sin(th)) + b * static_cast<double>(std::cos(th)));
    if (std::abs(u_law) > 0.3) {
      ++count;
      EXPECT_EQ(std::abs(r.u(k)), 0.3);
    } else {
      // alpha and beta wind up to ~10 while u is clipped: the simulator's sin/cos are good to
      // ~1e-14, so u_law to ~1e-14 (|alpha| + |beta|).
      EXPECT_NEAR(r.u(k), u_law, 1e-12 * (1.0 + std::abs(a) + std::abs(b)));
    }
  }
  EXPECT_GT(count, 100);
  EXPECT_EQ(r.u_saturated_samples, count);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("u was clipped to +-0.3 on " + std::to_string(count) +
                               " of 20000 samples"),
            std::string::npos)
      << r.warnings[0];
  // The naive transcription with the same clip.
  ExpectMatchesNaive(r, Naive(P, c), kTranscriptionTol);
  // SimulateLti applies the same rule.
  const SimulationResult l = afc::SimulateLti(P, c, afc::MakeScenario(c));
  EXPECT_LE(MaxAbs(l.u), 0.3);
  EXPECT_GT(l.u_saturated_samples, 0);
}

TEST(SimulateAdaptive, StopsAtDivergenceWithFiniteValues) {
  // gamma = +1 with phi = 0.4: the wrong sign (StableCase3's note), closed-loop radius ~1.098.
  const StateSpace P = AppendixPlant();
  const AfcConfig c = BaseConfig(Scheme::kAfc, {{1, 1.0, 0.4}}, kN, 10.0);
  const double radius = ClosedLoopRadius(P, c);
  ASSERT_GT(radius, 1.05);
  const SimulationResult r = Simulate(P, c);
  const long done = r.e.size();
  ASSERT_LT(done, 100000);
  // Growth like radius^k from |e| ~ 1: 1e150 is reached after ~ln(1e150) / ln(radius) samples.
  const double predicted = std::log(1e150) / std::log(radius);
  EXPECT_NEAR(static_cast<double>(done), predicted, 0.2 * predicted);
  for (const Eigen::VectorXd* v : {&r.t, &r.y_d, &r.r, &r.u, &r.y, &r.e, &r.e_used}) {
    EXPECT_EQ(v->size(), done);
    EXPECT_TRUE(v->allFinite());
  }
  EXPECT_EQ(r.alpha.rows(), done);
  EXPECT_TRUE(r.alpha.allFinite() && r.beta.allFinite());
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("diverged at t = "), std::string::npos) << r.warnings[0];
  EXPECT_TRUE(std::isinf(r.rms_error));
  // The common summary (sysid/summary.h; issue 17, item 6): a diverged run failed, saying where.
  EXPECT_EQ(r.summary.status, sysid::SummaryStatus::kFailed);
  EXPECT_EQ(r.summary.message, r.warnings[0]);
  EXPECT_EQ(r.summary.warnings, r.warnings);
  EXPECT_EQ(r.summary.seconds, r.seconds);
  EXPECT_NO_THROW(afc::TimeSeriesCsv(r));
}

// ---------------------------------------------------------------------------------------------
// Steady-state window and RMS values.

double DirectRms(const Eigen::VectorXd& x, long b, long e) {
  double s = 0.0;
  for (long k = b; k < e; ++k) s += x(k) * x(k);
  return std::sqrt(s / static_cast<double>(e - b));
}

TEST(SimulateAdaptive, SteadyWindowDefaultAndExplicit) {
  const StateSpace P = AppendixPlant();
  AfcConfig c = Case2(3.0);
  SimulationResult r = Simulate(P, c);
  EXPECT_EQ(r.window_begin, 15000);  // the last half of 30000 samples
  EXPECT_EQ(r.window_end, 30000);
  // Summation order differs (Eigen's vectorised squaredNorm): agreement to ~1e-15 relative.
  EXPECT_NEAR(r.rms_error, DirectRms(r.e, 15000, 30000), 1e-13 * r.rms_error);
  EXPECT_NEAR(r.rms_u, DirectRms(r.u, 15000, 30000), 1e-13 * r.rms_u);
  EXPECT_EQ(r.max_abs_u, MaxAbs(r.u));

  // After the last schedule change (t0 = 1 s): [t0 + (T - t0) / 2, T) = [2 s, 3 s).
  c.simulation.amplitude_steps = {{0.4, 0.5}, {1.0, 0.8}};
  r = Simulate(P, c);
  EXPECT_EQ(r.window_begin, 20000);
  EXPECT_EQ(r.window_end, 30000);

  // Explicit [from, to] in seconds, inclusive: samples 5000 .. 15000.
  c.simulation.steady_from_s = 0.5;
  c.simulation.steady_to_s = 1.5;
  r = Simulate(P, c);
  EXPECT_EQ(r.window_begin, 5000);
  EXPECT_EQ(r.window_end, 15001);
  EXPECT_NEAR(r.rms_error, DirectRms(r.e, 5000, 15001), 1e-13 * r.rms_error);

  // Clamped to the run.
  c.simulation.steady_from_s = -1.0;
  c.simulation.steady_to_s = 99.0;
  r = Simulate(P, c);
  EXPECT_EQ(r.window_begin, 0);
  EXPECT_EQ(r.window_end, 30000);
}

TEST(SimulateAdaptive, EmptySteadyWindowThrows) {
  const StateSpace P = AppendixPlant();
  for (const auto& [from, to] : std::vector<std::pair<double, double>>{{2.0, 1.0}, {5.0, 6.0}}) {
    AfcConfig c = Case2(3.0);
    c.simulation.steady_from_s = from;
    c.simulation.steady_to_s = to;
    try {
      Simulate(P, c);
      FAIL() << "no exception for [" << from << ", " << to << "]";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("steady-state window"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("is empty"), std::string::npos) << e.what();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Convergence.

TEST(SimulateAdaptive, Case2ConvergesFarBelowOpenLoop) {
  const StateSpace P = AppendixPlant();
  // Open loop with u = 0: e = r, RMS A_r / sqrt 2 = 0.7071 (the window spans 157.5 cycles, so
  // the partial cycle moves it by < 1 / 157.5 / 2).
  AfcConfig off = Case2(3.0);
  off.harmonics[0].gamma = 0.0;
  const SimulationResult open = Simulate(P, off);
  EXPECT_NEAR(open.rms_error, 1.0 / std::sqrt(2.0), 0.005);
  // Case 2: closed-loop radius 0.99949 (time constant ~0.2 s), so 1.5 s in e has decayed by
  // ~e^-7.5; measured 9e-5.
  const SimulationResult r = Simulate(P, Case2(3.0));
  EXPECT_LT(r.rms_error, 1e-3 * open.rms_error);
  // alpha, beta converge to the cancelling input u = -y_d / P at w_1: |u| -> 1 / |P| = 0.618.
  EXPECT_NEAR(DirectRms(r.u, 15000, 30000) * std::sqrt(2.0), 1.0 / std::abs(P.Evaluate(kFs / kN)),
              1e-3);
}

// Issue 16: an amplitude or frequency step scheduled at t >= ~1e15 s (1e19 samples at 10 kHz,
// beyond a long) was converted to a negative sample and applied from t = 0. A step that far
// out never happens inside the run: the scenario is the unscheduled one, sample for sample.
TEST(MakeScenario, StepsBeyondTheRangeOfASampleIndexNeverHappen) {
  const AfcConfig plain = Case2(0.01);
  const afc::Scenario ref = afc::MakeScenario(plain);
  for (double t : {1e15, 1e18, 1e300}) {
    AfcConfig c = plain;
    c.simulation.amplitude_steps = {{t, 0.0}};
    c.simulation.frequency_steps = {{t, 50.0}};
    const afc::Scenario s = afc::MakeScenario(c);
    ASSERT_EQ(s.y_d.size(), ref.y_d.size()) << t;
    EXPECT_EQ((s.y_d - ref.y_d).cwiseAbs().maxCoeff(), 0.0) << t;
    EXPECT_EQ((s.samples_per_cycle - ref.samples_per_cycle).cwiseAbs().maxCoeff(), 0.0) << t;
    EXPECT_GT(s.y_d.cwiseAbs().maxCoeff(), 0.5) << t;  // amplitude 1, not the step's 0
  }
}

// ---------------------------------------------------------------------------------------------
// CSV.

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(Csv, TimeSeriesAndParameters) {
  AfcConfig c = BaseConfig(Scheme::kHrs, {{1, -0.001, 0.4}, {3, 0.0005, -1.6}}, kN, 0.01);
  const SimulationResult r = Simulate(AppendixPlant(), c);
  const std::vector<std::string> ts = Lines(afc::TimeSeriesCsv(r));
  ASSERT_EQ(ts.size(), 101u);
  EXPECT_EQ(ts[0], "t,y_d,r,u,y,e");
  // Round trip: the last row's e parses back to the same double.
  const std::string last = ts.back();
  EXPECT_EQ(std::stod(last.substr(last.rfind(',') + 1)), r.e(99));
  EXPECT_EQ(std::stod(last.substr(0, last.find(','))), r.t(99));

  const std::vector<std::string> ps = Lines(afc::ParametersCsv(r, c, 10));
  ASSERT_EQ(ps.size(), 11u);  // header + k = 0, 10, ..., 90
  EXPECT_EQ(ps[0], "t,alpha_1,beta_1,alpha_3,beta_3");
  EXPECT_EQ(ps[1], "0,0,0,0,0");
  EXPECT_THROW(afc::ParametersCsv(r, c, 0), std::invalid_argument);
  const SimulationResult l = afc::SimulateLti(AppendixPlant(), c, afc::MakeScenario(c));
  EXPECT_THROW(afc::ParametersCsv(l, c), std::invalid_argument);  // no alpha, beta
}

}  // namespace
}  // namespace simulate_test
}  // namespace flapkit_test
