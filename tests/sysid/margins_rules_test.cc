// Tests of what counts as a crossing and of the modulus margin's definition (docs/margins.md,
// "What counts as a crossing"; issue 16): loops whose |L| only touches 1, whose L is rounding
// noise near a zero on the circle, and L = 0.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>

#include "sysid/interconnect.h"
#include "sysid/margins.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace sysid {
namespace margins_rules_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;
constexpr double kPi = M_PI;

using flapkit_test::FirstOrder;  // k (z - b) / (z - a)

// L = 1/(1 + s) discretised with a zero-order hold: (1 - a)/(z - a), a = e^{-T}. |L(1)| = 1
// exactly (the DC gain of the ZOH is that of 1/(1 + s)) and |L| < 1 at every w > 0: |L| touches
// 1 at w = 0 and never crosses it, so there is no gain crossing and no phase margin. L(-1) =
// -(1 - a)/(1 + a) is the one phase crossing (w = pi). Issue 16: a 180 deg "phase margin" was
// reported at 1e-7 rad/s from the rounding of |L| ~ 1 near DC.
TEST(MarginsRulesTest, TouchingOneAtDcIsNotAGainCrossing) {
  for (double fs : {0.1, 1.0, 100.0, 10000.0}) {
    SCOPED_TRACE("fs = " + std::to_string(fs));
    const double a = std::exp(-1.0 / fs);
    StateSpace L;
    L.A = Eigen::MatrixXd::Constant(1, 1, a);
    L.B = Eigen::VectorXd::Constant(1, 1.0 - a);
    L.C = Eigen::RowVectorXd::Constant(1, 1.0);
    L.D = 0;
    L.sample_rate_hz = fs;
    const Margins m = ComputeMargins(L);
    ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
    for (const GainCrossing& c : m.gain_crossings) {
      ADD_FAILURE() << "gain crossing at " << c.w << " rad/sample, PM " << c.phase_margin_deg;
    }
    EXPECT_FALSE(m.phase_margin_deg.has_value());
    ASSERT_EQ(m.phase_crossings.size(), 1u);
    EXPECT_EQ(m.phase_crossings[0].w, kPi);
    EXPECT_NEAR(m.phase_crossings[0].loop_gain, -(1 - a) / (1 + a), 1e-12);
    // min |1 + L| = |1 + L(-1)| = 2a/(1 + a) (|1 + L| falls monotonically from 2 at DC).
    EXPECT_NEAR(m.modulus_margin, 2 * a / (1 + a), 1e-9);
    EXPECT_TRUE(m.closed_loop_stable);
  }
}

// L = (1/(1 + s))^3 by the bilinear transform at fs = 100 Hz: three factors
// g = k (z + 1)/(z - a), k = (T/2)/(1 + T/2), a = (1 - T/2)/(1 + T/2), so L has a triple zero at
// z = -1 and L(e^{jw}) ~ 1e-27 within 1e-5 rad/sample of Nyquist, where its evaluation is
// rounding noise of random sign (and the triple pole makes the modal form ill conditioned, so
// the Hessenberg form evaluates it). Issue 16: two "phase crossings" at 49.99993 Hz and 50 Hz
// with 425 dB. The one true phase crossing: the bilinear map keeps the continuous response at
// W = (2/T) tan(w/2); arg(1/(1 + jW))^3 = -180 deg at W = sqrt(3), where |L| = (1/2)^3 = 1/8.
// |L(1)| = 1 exactly and |L| < 1 elsewhere: no gain crossing.
TEST(MarginsRulesTest, RoundingNoiseNearAZeroOnTheCircleIsNotAPhaseCrossing) {
  const double fs = 100.0, T = 1.0 / fs;
  const double k = (T / 2) / (1 + T / 2), a = (1 - T / 2) / (1 + T / 2);
  const StateSpace g = FirstOrder(k, -1.0, a, fs);
  const StateSpace L = Series(Series(g, g), g);  // u -> g -> g -> g -> y
  const Margins m = ComputeMargins(L);
  ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
  for (const PhaseCrossing& c : m.phase_crossings) {
    EXPECT_LT(c.gain_margin_db, 100.0) << "a crossing of rounding noise at " << c.hz << " Hz";
  }
  ASSERT_EQ(m.phase_crossings.size(), 1u);
  const double wp = 2 * std::atan(std::sqrt(3.0) * T / 2);
  EXPECT_NEAR(m.phase_crossings[0].w, wp, 1e-9);
  EXPECT_NEAR(m.phase_crossings[0].loop_gain, -1.0 / 8, 1e-9);
  ASSERT_TRUE(m.gain_margin_db.has_value());
  EXPECT_NEAR(*m.gain_margin_db, 20 * std::log10(8.0), 1e-7);
  for (const GainCrossing& c : m.gain_crossings) ADD_FAILURE() << "gain crossing at " << c.hz;
  EXPECT_TRUE(m.closed_loop_stable);
}

// L = 0: 1 + L = 1 everywhere, so the modulus margin (min |1 + L|) is 1, not "inf at 0 Hz"
// (issue 16); no crossing of either kind, no gain or phase margin. With and without states.
TEST(MarginsRulesTest, ZeroLoopHasModulusMarginOne) {
  StateSpace none = flapkit_test::StaticGain(0, 1000);
  StateSpace silent = FirstOrder(1.0, 0.5, 0.5, 1000);  // (z - 0.5)/(z - 0.5) - 1 = 0
  silent.D = 0;
  silent.C(0) = 0;
  for (const StateSpace& L : {none, silent}) {
    const Margins m = ComputeMargins(L);
    ASSERT_EQ(m.status, MarginsStatus::kSuccess) << m.message;
    EXPECT_EQ(m.modulus_margin, 1.0);
    EXPECT_TRUE(std::isfinite(m.modulus_margin_hz));
    EXPECT_TRUE(m.gain_crossings.empty());
    EXPECT_TRUE(m.phase_crossings.empty());
    EXPECT_FALSE(m.gain_margin_db.has_value());
    EXPECT_FALSE(m.phase_margin_deg.has_value());
    EXPECT_TRUE(m.closed_loop_stable);
  }
}

}  // namespace
}  // namespace margins_rules_test
}  // namespace sysid
