// Tests of the tuner (afc/tune.h). Every claim about a tuned design is re-checked here by
// computations that do not use the tuner or the analyzer:
//  - closed-loop poles: eigenvalues of a closed loop assembled in this file, with each resonator
//    in companion form (a different realisation from EquivalentQ's rotation blocks);
//  - notch depths: the largest |S_e| = 1/|1 - P Q| on a dense uniform grid over each band (P by
//    a complex solve of (zI - A) x = B, Q by the closed form of eq. (25));
//  - gain and phase margins: sign changes of |L| - 1 and Im L on a dense grid (2^19 points over
//    (0, pi) plus 20,001 points within +-0.01 rad/sample of each harmonic), bisected.
#include "afc/tune.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include "afc/lti_equivalent.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace tune_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using cd = std::complex<double>;
constexpr double kFs = 10000.0;
constexpr double kN = 95.238;  // f_r = 105 Hz, Section IV-A

cd PlantAt(const sysid::StateSpace& p, cd z) {
  const int n = p.order();
  Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(n, n) - p.A.cast<cd>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(p.B.cast<cd>());
  return (p.C.cast<cd>() * x)(0) + p.D;
}

cd QAt(const afc::AfcConfig& c, cd z) {
  cd q = 0;
  for (const afc::Harmonic& h : c.harmonics) {
    const double w = 2 * M_PI * h.index / c.samples_per_cycle;
    q += -h.gamma * (z * std::cos(h.phi_rad) - std::cos(w + h.phi_rad)) /
         (z * z - 2.0 * z * std::cos(w) + 1.0);
  }
  return q;
}

// Closed loop of the plant and Q with each resonator in controllable companion form:
// x_q+ = [[0, 1], [-1, 2 cos w]] x_q + [0; 1] e, u_i = [-(-gamma cos(w + phi)) ...]. For the term
// -gamma (z cos phi - cos(w + phi)) / (z^2 - 2 z cos w + 1): C_i = [gamma cos(w + phi),
// -gamma cos phi].
double ClosedLoopRadius(const sysid::StateSpace& p, const afc::AfcConfig& c) {
  const int n = p.order(), m = static_cast<int>(c.harmonics.size());
  Eigen::MatrixXd Aq = Eigen::MatrixXd::Zero(2 * m, 2 * m);
  Eigen::VectorXd Bq = Eigen::VectorXd::Zero(2 * m);
  Eigen::RowVectorXd Cq = Eigen::RowVectorXd::Zero(2 * m);
  for (int h = 0; h < m; ++h) {
    const afc::Harmonic& hm = c.harmonics[h];
    const double w = 2 * M_PI * hm.index / c.samples_per_cycle;
    Aq(2 * h, 2 * h + 1) = 1;
    Aq(2 * h + 1, 2 * h) = -1;
    Aq(2 * h + 1, 2 * h + 1) = 2 * std::cos(w);
    Bq(2 * h + 1) = 1;
    Cq(2 * h) = hm.gamma * std::cos(w + hm.phi_rad);
    Cq(2 * h + 1) = -hm.gamma * std::cos(hm.phi_rad);
  }
  // u = Cq x_q; e = C x + D u; x+ = A x + B u; x_q+ = Aq x_q + Bq e.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 2 * m, n + 2 * m);
  A.topLeftCorner(n, n) = p.A;
  A.topRightCorner(n, 2 * m) = p.B * Cq;
  A.bottomLeftCorner(2 * m, n) = Bq * p.C;
  A.bottomRightCorner(2 * m, 2 * m) = Aq + Bq * p.D * Cq;
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

struct BruteMargins {
  double gm_db = std::numeric_limits<double>::infinity();
  double pm_deg = std::numeric_limits<double>::infinity();
};

BruteMargins DenseGridMargins(const sysid::StateSpace& p, const afc::AfcConfig& c) {
  std::vector<double> w;
  const int K = 1 << 19;
  for (int k = 1; k < K; ++k) w.push_back(M_PI * k / K);
  for (const afc::Harmonic& h : c.harmonics) {
    const double wi = 2 * M_PI * h.index / c.samples_per_cycle;
    for (int k = -10000; k <= 10000; ++k)
      if (k != 0) w.push_back(wi + 1e-6 * k);
  }
  std::sort(w.begin(), w.end());
  auto L = [&](double x) { const cd z = std::polar(1.0, x); return -PlantAt(p, z) * QAt(c, z); };
  BruteMargins b;
  cd la = L(w[0]);
  for (size_t k = 1; k < w.size(); ++k) {
    const cd lb = L(w[k]);
    bool spans = false;
    for (const afc::Harmonic& h : c.harmonics) {
      const double wi = 2 * M_PI * h.index / c.samples_per_cycle;
      spans = spans || (w[k - 1] < wi && wi < w[k]);
    }
    if (!spans) {
      auto bisect = [&](auto f) {
        double a = w[k - 1], bb = w[k];
        for (int it = 0; it < 60; ++it) {
          const double mid = 0.5 * (a + bb);
          ((f(mid) < 0) == (f(a) < 0) ? a : bb) = mid;
        }
        return 0.5 * (a + bb);
      };
      if ((std::abs(la) < 1) != (std::abs(lb) < 1)) {
        const double x = bisect([&](double v) { return std::abs(L(v)) - 1.0; });
        b.pm_deg = std::min(b.pm_deg, 180.0 - std::abs(std::arg(L(x))) * 180 / M_PI);
      }
      if ((la.imag() < 0) != (lb.imag() < 0)) {
        const double x = bisect([&](double v) { return L(v).imag(); });
        const cd lx = L(x);
        if (lx.real() < 0 && std::abs(lx) < 1) b.gm_db = std::min(b.gm_db, -20 * std::log10(std::abs(lx)));
      }
    }
    la = lb;
  }
  return b;
}

double DenseNotchDb(const sysid::StateSpace& p, const afc::AfcConfig& c, int i, double band_hz) {
  const double wi = 2 * M_PI * c.harmonics[i].index / c.samples_per_cycle;
  const double half = 2 * M_PI * band_hz / c.sample_rate_hz;
  double worst = 0;
  for (int k = -20000; k <= 20000; ++k) {
    if (k == 0) continue;
    const cd z = std::polar(1.0, wi + half * k / 20000.0);
    worst = std::max(worst, 1.0 / std::abs(1.0 - PlantAt(p, z) * QAt(c, z)));
  }
  return 20 * std::log10(worst);
}

afc::TuneOptions Options(int harmonics) {
  afc::TuneOptions o;
  o.sample_rate_hz = kFs;
  o.samples_per_cycle = kN;
  for (int i = 1; i <= harmonics; ++i) o.harmonics.push_back(i);
  return o;
}

// docs/tuning.md: for small gamma the closed-loop pole leaves z0 = e^{jw} by
// delta = -gamma P(z0) e^{-j phi} / 2 (first order in gamma). StartingHarmonic picks phi so that
// delta = -d z0 (straight inwards) and gamma = 2 d / |P(z0)|.
TEST(StartingHarmonic, MovesThePoleStraightInwardsByTheDistance) {
  const sysid::StateSpace p = AppendixPlant();
  for (int i : {1, 2, 3, 4}) {
    const double d = 1e-5;
    const afc::Harmonic h = afc::StartingHarmonic(p, kN, i, d);
    EXPECT_GT(h.gamma, 0);
    afc::AfcConfig c;
    c.sample_rate_hz = kFs;
    c.samples_per_cycle = kN;
    c.scheme = afc::Scheme::kAfc;
    c.harmonics = {h};
    // The closed-loop pole nearest z0, from the companion-form closed loop of this file.
    const int n = p.order();
    const double w = 2 * M_PI * i / kN;
    const cd z0 = std::polar(1.0, w);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 2, n + 2);
    A.topLeftCorner(n, n) = p.A;
    Eigen::RowVectorXd Cq(2);
    Cq << h.gamma * std::cos(w + h.phi_rad), -h.gamma * std::cos(h.phi_rad);
    Eigen::Vector2d Bq(0, 1);
    Eigen::Matrix2d Aq;
    Aq << 0, 1, -1, 2 * std::cos(w);
    A.topRightCorner(n, 2) = p.B * Cq;
    A.bottomLeftCorner(2, n) = Bq * p.C;
    A.bottomRightCorner(2, 2) = Aq + Bq * p.D * Cq;
    const Eigen::VectorXcd ev = A.eigenvalues();
    cd nearest = ev(0);
    for (Eigen::Index k = 1; k < ev.size(); ++k)
      if (std::abs(ev(k) - z0) < std::abs(nearest - z0)) nearest = ev(k);
    const cd delta = nearest - z0;
    // First-order prediction -d z0; the second-order term is O(d^2) ~ 1e-10, relative 1e-5, plus
    // the variation of P over |delta|, relative ~ |delta| |P'/P| ~ 1e-3 near the resonance.
    EXPECT_NEAR(std::abs(delta + d * z0) / d, 0.0, 2e-2) << "harmonic " << i << " delta " << delta;
    EXPECT_LT(std::abs(nearest), 1.0);
  }
}

// The issue's acceptance case: Appendix plant, N = 95.238, 4 harmonics, band 0.5 Hz,
// GM >= 6 dB, PM >= 45 deg: stable, both margins met, every notch at or below -20 dB.
TEST(Tune, AppendixPlantFourHarmonicsMeetsTheIssueTargets) {
  // Slow only under the sanitizers (9.5 s there, 1.0 s in Release; docs/build.md): the Release
  // suite runs it, and the code it calls runs under the sanitizers in the shorter tests.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const sysid::StateSpace p = AppendixPlant();
  const afc::TuneOptions o = Options(4);
  const afc::TuneResult r = afc::Tune({p}, o);
  ASSERT_TRUE(r.feasible) << (r.violations.empty() ? "" : r.violations.front());
  const afc::AfcConfig& c = r.config;
  ASSERT_EQ(c.harmonics.size(), 4u);
  EXPECT_LT(ClosedLoopRadius(p, c), 1.0);
  const BruteMargins b = DenseGridMargins(p, c);
  EXPECT_GE(b.gm_db, 6.0 - 1e-3);
  EXPECT_GE(b.pm_deg, 45.0 - 1e-3);
  for (int i = 0; i < 4; ++i) {
    const double depth = DenseNotchDb(p, c, i, 0.5);
    EXPECT_LE(depth, -20.0) << "harmonic " << i + 1;
    // The analyzer's number agrees with the dense grid (it refines the maximum; the grid of
    // 40,000 points per band is within ~1e-4 dB of it).
    EXPECT_NEAR(r.analyses[0].harmonics[i].notch_depth_db, depth, 1e-3);
  }
  // The design is what the analyzer predicts, written into `predicted`.
  EXPECT_TRUE(c.predicted["closed_loop_stable"].get<bool>());
  EXPECT_NEAR(c.predicted["phase_margin_deg"].get<double>(), b.pm_deg, 1e-3);
}

// Robust tuning: the constraints hold on every plant (here the Appendix model and the
// SYNTHETIC 12th-order truth plant of data/, which differ by ~1 dB and 10+ degrees at the
// harmonics).
TEST(Tune, RobustTuningMeetsTheConstraintsOnEveryPlant) {
  // Slow only under the sanitizers (20 s there, 2.5 s in Release; docs/build.md): the Release
  // suite runs it, and the code it calls runs under the sanitizers in the shorter tests.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const sysid::StateSpace a = AppendixPlant();
  const sysid::StateSpace t = sysid::ReadStateSpace(SourcePath("data/truth_plant.json"));
  afc::TuneOptions o = Options(2);
  const afc::TuneResult r = afc::Tune({a, t}, o);
  ASSERT_TRUE(r.feasible) << (r.violations.empty() ? "" : r.violations.front());
  for (const sysid::StateSpace* p : {&a, &t}) {
    EXPECT_LT(ClosedLoopRadius(*p, r.config), 1.0);
    const BruteMargins b = DenseGridMargins(*p, r.config);
    EXPECT_GE(b.gm_db, o.min_gm_db - 1e-3);
    EXPECT_GE(b.pm_deg, o.min_pm_deg - 1e-3);
  }
}

// PM >= 89 deg with 8 harmonics is met by negligible gains (each well-phased harmonic alone gives
// two crossings with ~90 deg, docs/tuning.md): feasible, with shallow notches and a warning.
TEST(Tune, NearNinetyDegreesIsMetOnlyByShallowNotchesAndSaysSo) {
  // Slow only under the sanitizers (8.7 s there, 1.0 s in Release; docs/build.md): the Release
  // suite runs it, and the code it calls runs under the sanitizers in the shorter tests.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const sysid::StateSpace p = AppendixPlant();
  afc::TuneOptions o = Options(8);
  o.min_pm_deg = 89;
  o.max_notch_db.reset();  // margins only
  o.max_evaluations = 100;
  const afc::TuneResult r = afc::Tune({p}, o);
  ASSERT_TRUE(r.feasible);
  EXPECT_GE(DenseGridMargins(p, r.config).pm_deg, 89.0 - 1e-3);
  EXPECT_GT(r.worst_notch_db, -3.0);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("barely rejects"), std::string::npos) << r.warnings.front();
  // The field, not the flag (issue 17, item 6; the CLI says --max-notch-db).
  EXPECT_NE(r.warnings.front().find("require depth with 'max_notch_db'"), std::string::npos);
  // The common summary (sysid/summary.h): feasible, so kOk, with the warning.
  EXPECT_EQ(r.summary.status, sysid::SummaryStatus::kOk);
  EXPECT_EQ(r.summary.message, "");
  EXPECT_EQ(r.summary.warnings, r.warnings);
}

// With the default depth requirement (-3 dB) or a stricter one the same request is impossible:
// reported, not hidden.
TEST(Tune, ImpossibleConstraintsAreReportedNotHidden) {
  // Slow only under the sanitizers (7.4 s there, 1.3 s in Release; docs/build.md): the Release
  // suite runs it, and the code it calls runs under the sanitizers in the shorter tests.
  if (flapkit_test::kSanitized) GTEST_SKIP() << "slow only under the sanitizers: Release suite";
  const sysid::StateSpace p = AppendixPlant();
  for (double depth : {-3.0, -20.0}) {
    afc::TuneOptions o = Options(8);
    o.min_pm_deg = 89;
    o.max_notch_db = depth;
    o.max_evaluations = 100;
    const afc::TuneResult r = afc::Tune({p}, o);
    EXPECT_FALSE(r.feasible) << depth;
    ASSERT_FALSE(r.violations.empty());
    bool named = false;
    for (const std::string& v : r.violations)
      named = named || v.find("phase margin") != std::string::npos ||
              v.find("notch at harmonic") != std::string::npos;
    EXPECT_TRUE(named) << r.violations.front();
    // The common summary (sysid/summary.h): kInfeasible, the violations as its message.
    EXPECT_EQ(r.summary.status, sysid::SummaryStatus::kInfeasible);
    EXPECT_EQ(r.summary.message.rfind(r.violations.front(), 0), 0u) << r.summary.message;
  }
}

TEST(Tune, IsDeterministic) {
  const sysid::StateSpace p = AppendixPlant();
  afc::TuneOptions o = Options(2);
  const afc::TuneResult r1 = afc::Tune({p}, o), r2 = afc::Tune({p}, o);
  ASSERT_EQ(r1.config.harmonics.size(), r2.config.harmonics.size());
  for (size_t h = 0; h < r1.config.harmonics.size(); ++h) {
    EXPECT_EQ(r1.config.harmonics[h].gamma, r2.config.harmonics[h].gamma);
    EXPECT_EQ(r1.config.harmonics[h].phi_rad, r2.config.harmonics[h].phi_rad);
  }
}

TEST(Tune, RejectsBadOptions) {
  const sysid::StateSpace p = AppendixPlant();
  auto expect_bad = [&](afc::TuneOptions o, const std::string& needle) {
    try {
      afc::Tune({p}, o);
      ADD_FAILURE() << "no exception for " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  afc::TuneOptions o = Options(1);
  o.harmonics = {};
  expect_bad(o, "at least one harmonic");
  o = Options(1);
  o.harmonics = {0};
  expect_bad(o, "not positive");
  o = Options(1);
  o.harmonics = {48};
  expect_bad(o, "Nyquist");
  o = Options(2);
  o.band_hz = -1;
  expect_bad(o, "band");
  // Issue 16: --max-evaluations 1e8 ran unbounded; the limit is afc::kMaxTuneEvaluations.
  o = Options(2);
  o.max_evaluations = 100000000;
  expect_bad(o, "above tune's limit of 20000");
  o.max_evaluations = afc::kMaxTuneEvaluations;
  EXPECT_EQ(o.Validate(), "");
  // Issue 16: a band narrower than afc::MinBandHz (1e-9 rad/sample) crashed in Analyze.
  o = Options(2);
  o.band_hz = 1e-9;
  expect_bad(o, "give a wider band ('band_hz')");  // the field, not the flag (issue 17, item 6)
  EXPECT_EQ(o.Validate().find("--band-hz"), std::string::npos);
  o = Options(2);
  o.weights = {1};
  expect_bad(o, "one weight per harmonic");
  o = Options(2);
  o.sample_rate_hz = 5000;
  expect_bad(o, "sampled at");
  EXPECT_THROW(afc::Tune({}, Options(1)), std::invalid_argument);
}

}  // namespace
}  // namespace tune_test
}  // namespace flapkit_test
