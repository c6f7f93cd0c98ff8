// Tests of the modal fit's normal equations in closed form (internal/modal_gram.h) against their
// definition, and of FitWithFixedPoles with and without them (sysid/input_matrices.h).
#include "internal/modal_gram.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "sysid/input_matrices.h"
#include "sysid/state_space.h"
#include "util/plants.h"
#include "util/test_util.h"

namespace sysid {
namespace modal_gram_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using internal::AffineSignal;
using internal::ModalGramSpec;
using internal::ModalNormalEquations;
using internal::ModalNormalEquationsClosedForm;
using LongComplex = std::complex<long double>;

// The regressor matrix of `spec` formed row by row in long double, exactly as its comment
// defines it (w(k+1) = p w(k) + u(k) from w(0) = 0; p^k for k < end), and G = Phi^T Phi,
// g = Phi^T y, yy = y^T y summed in long double: the reference the closed forms must meet.
struct Reference {
  Eigen::MatrixXd G;
  Eigen::VectorXd g;
  double yy = 0;
};

Reference DirectSums(const ModalGramSpec& spec, const AffineSignal& u, const AffineSignal& y) {
  const Eigen::Index m = spec.columns;
  std::vector<long double> G(static_cast<size_t>(m * m), 0.0L), g(static_cast<size_t>(m), 0.0L);
  long double yy = 0;
  std::vector<LongComplex> w(spec.modes.size(), 0.0L), q(spec.x0.size(), 1.0L);
  std::vector<long double> row(static_cast<size_t>(m));
  for (Eigen::Index k = 0; k < u.size; ++k) {
    const long double uk = u(k), yk = y(k);
    if (k >= spec.begin) {
      std::fill(row.begin(), row.end(), 0.0L);
      for (size_t a = 0; a < w.size(); ++a) {
        row[static_cast<size_t>(spec.modes[a].col)] = w[a].real();
        if (spec.modes[a].pair) row[static_cast<size_t>(spec.modes[a].col + 1)] = w[a].imag();
      }
      if (spec.d_col >= 0) row[static_cast<size_t>(spec.d_col)] = uk;
      for (size_t t = 0; t < q.size(); ++t) {
        if (k >= spec.x0[t].end) continue;
        row[static_cast<size_t>(spec.x0[t].col)] = q[t].real();
        if (spec.modes[static_cast<size_t>(spec.x0[t].mode)].pair) {
          row[static_cast<size_t>(spec.x0[t].col + 1)] = q[t].imag();
        }
      }
      for (Eigen::Index i = 0; i < m; ++i) {
        g[static_cast<size_t>(i)] += row[static_cast<size_t>(i)] * yk;
        for (Eigen::Index j = 0; j < m; ++j) {
          G[static_cast<size_t>(i * m + j)] +=
              row[static_cast<size_t>(i)] * row[static_cast<size_t>(j)];
        }
      }
      yy += yk * yk;
    }
    for (size_t a = 0; a < w.size(); ++a) {
      w[a] = LongComplex(spec.modes[a].re, spec.modes[a].im) * w[a] + uk;
    }
    for (size_t t = 0; t < q.size(); ++t) {
      const ModalGramSpec::Mode& md = spec.modes[static_cast<size_t>(spec.x0[t].mode)];
      q[t] *= LongComplex(md.re, md.im);
    }
  }
  Reference r;
  r.G.resize(m, m);
  r.g.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    r.g(i) = static_cast<double>(g[static_cast<size_t>(i)]);
    for (Eigen::Index j = 0; j < m; ++j)
      r.G(i, j) = static_cast<double>(G[static_cast<size_t>(i * m + j)]);
  }
  r.yy = static_cast<double>(yy);
  return r;
}

// Two real poles (one negative), a well damped pair and a lightly damped one (|p|^2 = 0.998,
// so 1 - |p|^2 = 0.002 is what the Stein equations divide by); initial-state regressors for
// three of them, ending at different samples (one at the end of the record). Columns: the four
// modes (6 columns), u, then the x0 regressors.
ModalGramSpec MixedSpec(long begin, long n) {
  ModalGramSpec spec;
  const std::complex<double> slow = std::polar(0.999, 1.2), fast = std::polar(0.95, 0.3);
  spec.modes = {{0.9, 0.0, false, 0},
                {-0.6, 0.0, false, 1},
                {fast.real(), fast.imag(), true, 2},
                {slow.real(), slow.imag(), true, 4}};
  spec.d_col = 6;
  spec.x0 = {{3, 7, n}, {0, 9, begin + 1500}, {2, 10, begin + 700}};
  spec.columns = 12;
  spec.begin = begin;
  return spec;
}

// max |A - B| / sqrt(B_ii B_jj) over the entries: errors relative to each entry's
// Cauchy-Schwarz scale, the measure kModalGramTolerance bounds.
double MaxScaledError(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  double worst = 0;
  for (Eigen::Index i = 0; i < B.rows(); ++i)
    for (Eigen::Index j = 0; j < B.cols(); ++j)
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / std::sqrt(B(i, i) * B(j, j)));
  return worst;
}

TEST(ModalGramTest, ClosedFormsMatchTheDefiningSums) {
  // Records shorter and longer than the 4,096-sample chunks, with and without a burn-in, read
  // through a scale and offset as the identification reads them.
  for (const long n : {3001L, 10007L}) {
    for (const long begin : {0L, 37L}) {
      SCOPED_TRACE("n = " + std::to_string(n) + ", begin = " + std::to_string(begin));
      const Eigen::VectorXd u = flapkit_test::WhiteNoise(n, 2.0, 11);
      const Eigen::VectorXd y = flapkit_test::WhiteNoise(n, 1.0, 12) + 0.3 * u;
      const AffineSignal ua{u.data(), n, 0.5, 0.1}, ya{y.data(), n, 0.25, -0.2};
      const ModalGramSpec spec = MixedSpec(begin, n);
      const ModalNormalEquations ne = ModalNormalEquationsClosedForm(spec, ua, ya);
      ASSERT_TRUE(ne.ok) << "worst bound " << ne.worst_bound;
      EXPECT_LE(ne.worst_bound, internal::kModalGramTolerance);
      const Reference ref = DirectSums(spec, ua, ya);
      // The closed forms' bound is 1e-13 of each entry's scale; the double recursions of the
      // regressors themselves differ from the long double ones by about 1e-13 (eps / (1 - |p|)
      // for the slow pair), so 1e-12 holds with a margin and fails on any wrong term.
      EXPECT_LT(MaxScaledError(ne.G, ref.G), 1e-12);
      EXPECT_LT((ne.g - ref.g).norm(), 1e-12 * std::sqrt(ref.G.diagonal().sum() * ref.yy));
      EXPECT_NEAR(ne.yy, ref.yy, 1e-13 * ref.yy);
      // Symmetric as a Gram matrix is.
      EXPECT_EQ((ne.G - ne.G.transpose()).cwiseAbs().maxCoeff(), 0.0);
    }
  }
}

// A lightly damped mode near Nyquist (1 - |p|^2 = 1e-3) that a low-pass input hardly excites:
// its sum of squares is then a small difference of large terms over 1 - |p|^2, and the bound
// says so (about 16 eps U2 / 1e-3 against a sum of squares near U2 / 4: 1.4e-11).
std::complex<double> HiddenPole() { return std::polar(std::sqrt(1 - 1e-3), 2.5); }

Eigen::VectorXd HidingInput(long n) { return flapkit_test::LowPassNoise(n, 0.05, 4, 5); }

TEST(ModalGramTest, VariantsAgreeBitForBit) {
  // The pass over the record's SSE2 and AVX2 kernels (internal/simd.h): the same operations
  // elementwise over the modes, so the same bits; modes and live x0 regressors of counts that
  // are not multiples of 2 or 4, a burn-in, x0 regressors ending inside chunks.
  if (!internal::CpuHasAvx2()) GTEST_SKIP() << "this CPU has no AVX2";
  const long n = 10007;
  const Eigen::VectorXd u = flapkit_test::WhiteNoise(n, 2.0, 13);
  const Eigen::VectorXd y = flapkit_test::WhiteNoise(n, 1.0, 14) + 0.3 * u;
  const AffineSignal ua{u.data(), n, 0.5, 0.1}, ya{y.data(), n, 0.25, -0.2};
  for (const long begin : {0L, 37L}) {
    const ModalGramSpec spec = MixedSpec(begin, n);
    const ModalNormalEquations a =
        ModalNormalEquationsClosedForm(spec, ua, ya, internal::SimdVariant::kSse2);
    const ModalNormalEquations b =
        ModalNormalEquationsClosedForm(spec, ua, ya, internal::SimdVariant::kAvx2);
    ASSERT_TRUE(a.ok);
    ASSERT_TRUE(b.ok);
    for (Eigen::Index i = 0; i < a.G.size(); ++i) EXPECT_EQ(a.G.data()[i], b.G.data()[i]) << i;
    for (Eigen::Index i = 0; i < a.g.size(); ++i) EXPECT_EQ(a.g(i), b.g(i)) << i;
    EXPECT_EQ(a.yy, b.yy);
  }
}

TEST(ModalGramTest, SumsTheEntriesWhoseBoundIsLoose) {
  const long n = 5000;
  const Eigen::VectorXd u = HidingInput(n);
  const Eigen::VectorXd y = flapkit_test::WhiteNoise(n, 1.0, 6);
  const std::complex<double> p = HiddenPole(), q = std::polar(0.8, 0.5);
  ModalGramSpec spec;
  spec.modes = {{p.real(), p.imag(), true, 0},
                {0.5, 0.0, false, 2},
                {q.real(), q.imag(), true, 3},
                {-0.3, 0.0, false, 5}};
  spec.d_col = 6;
  spec.x0 = {{1, 7, n}};
  spec.columns = 8;
  const AffineSignal ua = AffineSignal::Of(u), ya = AffineSignal::Of(y);
  const ModalNormalEquations ne = ModalNormalEquationsClosedForm(spec, ua, ya);
  ASSERT_TRUE(ne.ok);
  EXPECT_GE(ne.summed, 1);  // at least the hidden mode's sum of squares
  EXPECT_LE(ne.worst_bound, internal::kModalGramTolerance);
  const Reference ref = DirectSums(spec, ua, ya);
  EXPECT_LT(MaxScaledError(ne.G, ref.G), 1e-12);
}

TEST(ModalGramTest, GivesUpWhereMostBoundsAreLoose) {
  // The hidden mode alone: its one entry is all there is, and the caller's per-sample products
  // are then no dearer than a second pass.
  const long n = 5000;
  const Eigen::VectorXd u = HidingInput(n);
  const Eigen::VectorXd y = flapkit_test::WhiteNoise(n, 1.0, 6);
  ModalGramSpec spec;
  spec.modes = {{HiddenPole().real(), HiddenPole().imag(), true, 0}};
  spec.columns = 2;
  const ModalNormalEquations ne =
      ModalNormalEquationsClosedForm(spec, AffineSignal::Of(u), AffineSignal::Of(y));
  EXPECT_FALSE(ne.ok);
}

// A modal plant with pairs at `hz` (damping `zeta`) and one real pole, sampled at `fs`.
StateSpace ModalPlant(const std::vector<double>& hz, double zeta, double fs, uint64_t seed) {
  const int n = 2 * static_cast<int>(hz.size()) + 1;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (size_t k = 0; k < hz.size(); ++k) {
    const double w = 2 * M_PI * hz[k] / fs;
    const std::complex<double> z =
        std::exp(std::complex<double>(-zeta * w, w * std::sqrt(1 - zeta * zeta)));
    const int i = 2 * static_cast<int>(k);
    A(i, i) = A(i + 1, i + 1) = z.real();
    A(i, i + 1) = -z.imag();
    A(i + 1, i) = z.imag();
  }
  A(n - 1, n - 1) = 0.7;
  const Eigen::VectorXd B = flapkit_test::WhiteNoise(n, 1.0, seed);
  const Eigen::RowVectorXd C = flapkit_test::WhiteNoise(n, 1.0, seed + 1).transpose();
  return flapkit_test::MakeStateSpace(A, B, C, 0.1, fs);
}

TEST(ModalGramTest, FitEqualsThePerSampleSumsAcrossRatesAndDamping) {
  // The fit from the closed forms against the same fit from one outer product per sample
  // (closed_form = false, the independent computation), on plants of other rates and damping
  // than the sample record's, with an initial state and measurement noise; the results agree
  // to rounding: the two computations' difference is far below the fit's own sensitivity.
  for (const double fs : {1000.0, 10000.0, 50000.0}) {
    for (const double zeta : {0.005, 0.05, 0.3}) {
      for (const bool x0 : {true, false}) {
        SCOPED_TRACE("fs " + std::to_string(fs) + ", zeta " + std::to_string(zeta) +
                     (x0 ? ", x0" : ", burn-in"));
        const StateSpace plant = ModalPlant({0.013 * fs, 0.07 * fs, 0.31 * fs}, zeta, fs, 21);
        const long n = 6000;
        const Eigen::VectorXd u = flapkit_test::WhiteNoise(n, 1.0, 22);
        Eigen::VectorXd state = Eigen::VectorXd::Constant(plant.order(), 0.5);
        const Eigen::VectorXd y = Simulate(plant, u, state) + flapkit_test::WhiteNoise(n, 0.01, 23);
        InputMatricesOptions closed, direct;
        closed.estimate_x0 = direct.estimate_x0 = x0;
        direct.closed_form = false;
        ModalFitResult a = FitWithFixedPoles(plant.Poles(), u, y, closed);
        ModalFitResult b = FitWithFixedPoles(plant.Poles(), u, y, direct);
        EXPECT_TRUE(a.closed_form);
        EXPECT_FALSE(b.closed_form);
        a.model.sample_rate_hz = b.model.sample_rate_hz = fs;
        EXPECT_LT(flapkit_test::MaxRelativeResponseError(a.model, b.model, fs * 1e-3, fs * 0.49),
                  1e-9);
        // The RMS residual comes from the normal equations, rss = y'y - 2 theta'g + theta'G theta,
        // which cancels y'y down to the residual's energy: a rounding of 1e-12 of y'y in either
        // computation moves the RMS by 1e-12 (y'y / N) / (2 rms).
        const double mean_square = y.squaredNorm() / static_cast<double>(n);
        EXPECT_NEAR(a.rms_residual, b.rms_residual, 1e-12 * mean_square / b.rms_residual);
        EXPECT_EQ(a.samples_used, b.samples_used);
        // The initial state's free response C A^k x0 (the coordinates of the two models can
        // differ by each block's scaling).
        Eigen::VectorXd xa = a.x0, xb = b.x0;
        double worst = 0, size = 0;
        for (int k = 0; k < 200; ++k) {
          worst = std::max(worst, std::abs(a.model.C.dot(xa) - b.model.C.dot(xb)));
          size = std::max(size, std::abs(b.model.C.dot(xb)));
          xa = a.model.A * xa;
          xb = b.model.A * xb;
        }
        if (x0) {
          EXPECT_GT(size, 0.1);  // the fitted initial state is the simulated one's response
          EXPECT_LT(worst, 1e-8 * size);
        } else {
          EXPECT_EQ(size, 0.0);
        }
      }
    }
  }
}

TEST(ModalGramTest, FitSumsLooseEntriesOrFallsBack) {
  const long n = 5000;
  const Eigen::VectorXd u = HidingInput(n);
  const Eigen::VectorXd y = flapkit_test::WhiteNoise(n, 1.0, 6);
  const std::complex<double> p = HiddenPole();
  InputMatricesOptions direct;
  direct.closed_form = false;
  {
    // With three well-determined poles beside it: the hidden mode's entries in a second pass,
    // the result the per-sample one's to rounding.
    Eigen::VectorXcd poles(5);
    poles << p, std::conj(p), 0.5, std::polar(0.8, 0.5), std::polar(0.8, -0.5);
    ModalFitResult a = FitWithFixedPoles(poles, u, y);
    ModalFitResult b = FitWithFixedPoles(poles, u, y, direct);
    EXPECT_TRUE(a.closed_form);
    EXPECT_GE(a.closed_form_summed, 1);
    a.model.sample_rate_hz = b.model.sample_rate_hz = 1.0;
    EXPECT_LT(flapkit_test::MaxRelativeResponseError(a.model, b.model, 1e-3, 0.49), 1e-9);
  }
  {
    // The hidden pair alone: the per-sample fit itself, bit for bit.
    Eigen::VectorXcd poles(2);
    poles << p, std::conj(p);
    const ModalFitResult a = FitWithFixedPoles(poles, u, y);
    const ModalFitResult b = FitWithFixedPoles(poles, u, y, direct);
    EXPECT_FALSE(a.closed_form);
    EXPECT_EQ(a.closed_form_bound, 0.0);
    EXPECT_EQ(a.model.B, b.model.B);
    EXPECT_EQ(a.model.C, b.model.C);
    EXPECT_EQ(a.model.D, b.model.D);
  }
}

}  // namespace
}  // namespace modal_gram_test
}  // namespace sysid
