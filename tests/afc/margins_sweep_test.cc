// The margins of AFC loops across sample rates (1-50 kHz) and damping (0.005-0.3), against an
// independent dense-grid computation (issue 16: at 2 kHz the certificate rejected a true gain
// margin of 6.355 dB). The loop is the one `analyze` builds, L = -P Q (afc::LoopGain of the
// plant and afc::EquivalentQ), with the plant in scipy's tf2ss companion form and in a
// well-scaled form of the same G(z) (tests/util: TwoModePlantAt). The reference evaluates
// L(e^{jw}) = -P Q from the well-scaled plant by a direct complex solve and Q from eq. (25) in
// closed form, on its own grid, and finds crossings by bisection: none of the library's code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"
#include "afc/lti_equivalent.h"
#include "afc/tune.h"
#include "sysid/margins.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace margins_sweep_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;
constexpr double kPi = M_PI;

struct ReferenceMargins {
  std::optional<double> gm_db, pm_deg;
  double gm_w = 0, pm_w = 0;
};

// Bisection of a sign change of f on [a, b] to the last bits.
double Bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 200 && b - a > 4e-16 * std::max(1.0, std::abs(a)); ++i) {
    const double m = 0.5 * (a + b), fm = f(m);
    if ((fm < 0) == (fa < 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

// Gain margin: min 1/|L| > 1 over the phase crossings (Im L = 0, Re L < 0, |L| < 1); phase
// margin: min 180 - |arg L| over the gain crossings (|L| = 1) (docs/margins.md). Grid: uniform,
// 20,000 points, plus geometric offsets 1e-9 .. 0.05 rad/sample (ratio 1.05) on both sides of
// each harmonic (where L is infinite) and of each plant mode. A crossing is a sign change
// between neighbours; the harmonics' own angles are never in a bracket.
ReferenceMargins Reference(const std::function<Complex(double)>& L, std::vector<double> special) {
  std::vector<double> grid;
  for (int k = 1; k < 20000; ++k) grid.push_back(kPi * k / 20000);
  for (double c : special) {
    for (double d = 1e-9; d < 0.05; d *= 1.05) {
      if (c - d > 0) grid.push_back(c - d);
      if (c + d < kPi) grid.push_back(c + d);
    }
  }
  std::sort(grid.begin(), grid.end());
  std::vector<Complex> v(grid.size());
  for (size_t i = 0; i < grid.size(); ++i) v[i] = L(grid[i]);
  ReferenceMargins r;
  for (size_t i = 0; i + 1 < grid.size(); ++i) {
    const double a = grid[i], b = grid[i + 1];
    bool spans = false;
    for (double c : special) spans = spans || (a < c && c < b);
    if (spans) continue;
    if ((v[i].imag() < 0) != (v[i + 1].imag() < 0)) {
      const double w = Bisect([&](double x) { return L(x).imag(); }, a, b);
      const Complex l = L(w);
      if (l.real() < 0 && std::abs(l) < 1 && std::abs(l.imag()) < 1e-6 * std::abs(l)) {
        const double db = -20 * std::log10(std::abs(l));
        if (!r.gm_db || db < *r.gm_db) {
          r.gm_db = db;
          r.gm_w = w;
        }
      }
    }
    if ((std::abs(v[i]) < 1) != (std::abs(v[i + 1]) < 1)) {
      const double w = Bisect([&](double x) { return std::abs(L(x)) - 1; }, a, b);
      const double pm = 180 - std::abs(std::arg(L(w))) * 180 / kPi;
      if (!r.pm_deg || pm < *r.pm_deg) {
        r.pm_deg = pm;
        r.pm_w = w;
      }
    }
  }
  return r;
}

TEST(MarginsSweepTest, AfcLoopsAcrossSampleRatesAndDampingMatchADenseGrid) {
  int loops = 0;
  for (double fs : {1000.0, 2000.0, 5000.0, 20000.0, 50000.0}) {
    for (double zeta : {0.005, 0.05, 0.3}) {
      const TwoModePlant plant = TwoModePlantAt(fs, zeta, 0.6 * zeta);
      // f_r = 40 Hz, 3 harmonics, each moving its closed-loop pole 2 Hz inwards to first order
      // (afc::StartingHarmonic: the phase-compensated design of docs/tuning.md).
      afc::AfcConfig c;
      c.sample_rate_hz = fs;
      c.samples_per_cycle = fs / 40.0;
      for (int i = 1; i <= 3; ++i) {
        c.harmonics.push_back(
            afc::StartingHarmonic(plant.reference, c.samples_per_cycle, i, 2 * kPi * 2.0 / fs));
      }
      const sysid::StateSpace q = afc::EquivalentQ(c);
      std::vector<double> special;
      for (int i = 1; i <= 3; ++i) special.push_back(c.Omega(i));
      special.push_back(2 * kPi * 60 * std::sqrt(1 - zeta * zeta) / fs);
      special.push_back(2 * kPi * 300 * std::sqrt(1 - 0.36 * zeta * zeta) / fs);
      const ReferenceMargins ref = Reference(
          [&](double w) {
            const Complex z = std::polar(1.0, w);
            return -DirectResponseAt(plant.reference, z) * afc::EquivalentQAt(c, z);
          },
          special);
      for (const bool companion : {false, true}) {
        SCOPED_TRACE("fs " + std::to_string(fs) + " Hz, zeta " + std::to_string(zeta) +
                     (companion ? ", companion form" : ", well-scaled form"));
        const sysid::StateSpace L =
            afc::LoopGain(companion ? plant.companion : plant.reference, q);
        const sysid::Margins m = sysid::ComputeMargins(L);
        ++loops;
        EXPECT_EQ(m.status, sysid::MarginsStatus::kSuccess) << m.message;
        ASSERT_EQ(m.gain_margin_db.has_value(), ref.gm_db.has_value());
        if (ref.gm_db) {
          EXPECT_NEAR(*m.gain_margin_db, *ref.gm_db, 1e-6);
          EXPECT_NEAR(*m.gain_margin_w, ref.gm_w, 1e-8);
          EXPECT_LT(*m.gain_margin_certificate_residual, 1e-8);
        }
        ASSERT_EQ(m.phase_margin_deg.has_value(), ref.pm_deg.has_value());
        if (ref.pm_deg) {
          EXPECT_NEAR(*m.phase_margin_deg, *ref.pm_deg, 1e-6);
          EXPECT_NEAR(*m.phase_margin_w, ref.pm_w, 1e-8);
          EXPECT_LT(*m.phase_margin_certificate_residual, 1e-8);
        }
      }
    }
  }
  EXPECT_EQ(loops, 30);
}

}  // namespace
}  // namespace margins_sweep_test
}  // namespace flapkit_test
