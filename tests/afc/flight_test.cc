// Tests of afc/flight.h: eq. (1) sample by sample, the ground, the lookup saturation, the
// planned path and the Fig. 18 hover of the paper's 56 mg robot at 2.5 cm with sensor noise.
#include "afc/flight.h"

#include <gtest/gtest.h>

#include <cmath>

#include "afc/analyze.h"
#include "afc/tune.h"
#include "util/flight_options.h"
#include "util/test_util.h"

namespace flight_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

// The shipped synthetic lookup and the Appendix plant at f_r = 150 Hz with |u| <= u_limit, the
// AFC loop of `fly`'s default (one harmonic, pole T_s / 0.02 s inside the circle).
afc::FlightOptions Options150(double u_limit) {
  const afc::LiftRecord rec =
      afc::ReadLiftCsv(flapkit_test::SourcePath("data/lift/lift_lookup.csv"));
  afc::FlightOptions o =
      flapkit_test::FlightOptionsAt150(rec, flapkit_test::AppendixPlant(), u_limit);
  EXPECT_EQ(o.line.frequency_hz, 150);
  EXPECT_NEAR(o.amplitude_time_constant_s, 0.02, 0.004);
  return o;
}

// Options150(u_limit) flying `mass_mg` in `mode` for `seconds`.
afc::FlightOptions Flight150(double u_limit, double mass_mg, afc::FlightMode mode, double seconds) {
  afc::FlightOptions o = Options150(u_limit);
  o.mass_mg = mass_mg;
  o.mode = mode;
  o.seconds = seconds;
  return o;
}

// The paper's demonstration: 56 mg, 2.5 cm, sensor noise 0.1 mm and 1 ms delay (defaults).
TEST(FlightTest, HoversFiftySixMgAtTwoAndAHalfCm) {
  afc::FlightOptions o = Flight150(1.0, 56, afc::FlightMode::kHover, 4);
  o.hover_m = 0.025;
  ASSERT_GT(o.sensor_noise_m, 0);
  const afc::FlightResult r = afc::SimulateFlight(o);
  // The common summary (sysid/summary.h; issue 17, item 6).
  EXPECT_EQ(r.summary.status, sysid::SummaryStatus::kOk);
  EXPECT_EQ(r.summary.warnings, r.warnings);
  EXPECT_EQ(r.summary.seconds, r.seconds);
  ASSERT_TRUE(r.settling_time_s) << "did not settle";
  EXPECT_LT(*r.settling_time_s, 2.0);
  // Stays within 1 mm from settling to the end (that is the definition; check it directly).
  for (long k = std::lround(*r.settling_time_s * 1e4); k < r.x.size(); ++k) {
    ASSERT_LE(std::abs(r.x(k) - 0.025), 1e-3) << "t = " << r.t(k);
  }
  EXPECT_LT(std::abs(r.steady_state_error_m), 1e-4);
  EXPECT_LT(*r.overshoot_percent, 10.0);
  // Noise reached the controller.
  EXPECT_GT((r.x_measured.tail(10000) - r.x.tail(10000)).cwiseAbs().maxCoeff(), 1e-4);
}

// Eq. (1) on every airborne step: (v(k+1) - v(k)) / T = g (n F_L(k) / m - 1) - kappa v(k) / m.
TEST(FlightTest, SatisfiesEquationOneSampleBySample) {
  afc::FlightOptions o = Flight150(1.4, 70, afc::FlightMode::kAmplitudeProfile, 1.0);
  o.drag_kg_per_s = 2e-6;
  o.amplitude_profile = {{0.0, 1.7}, {0.347, 1.4}};
  const afc::FlightResult r = afc::SimulateFlight(o);
  const double dt = 1e-4, m = 70e-6;
  long checked = 0;
  for (long k = 0; k + 1 < r.x.size(); ++k) {
    if (r.x(k) <= 0 || r.x(k + 1) <= 0) continue;
    const double a = 9.80665 * (2 * r.lift_mg(k) / 70 - 1) - 2e-6 / m * r.x_dot(k);
    ASSERT_NEAR((r.x_dot(k + 1) - r.x_dot(k)) / dt, a, 1e-6) << k;
    ++checked;
  }
  EXPECT_GT(checked, 5000);
  EXPECT_GT(r.max_altitude_m, 0.0);
  // Lift follows the line at the lagged amplitude and never exceeds F_max.
  EXPECT_LE(r.lift_mg.maxCoeff(), r.max_lift_mg + 1e-12);
  EXPECT_NEAR(r.lift_mg(9999), o.line.Lift(r.amplitude(9999)), 1e-12);
}

TEST(FlightTest, StaysOnTheGroundWithoutEnoughLift) {
  // 80 mg: 40 mg per wing > F_max ~ 31.8 mg.
  afc::FlightOptions o = Flight150(1.0, 80, afc::FlightMode::kAmplitudeProfile, 0.5);
  o.amplitude_profile = {{0.0, 5.0}};  // beyond A_max: the amplitude saturates
  const afc::FlightResult r = afc::SimulateFlight(o);
  EXPECT_EQ(r.max_altitude_m, 0.0);
  EXPECT_LE(r.amplitude.maxCoeff(), o.max_amplitude + 1e-12);
  EXPECT_FALSE(r.warnings.empty());
}

// Fig. 21: a 70 mg fly planned 0 -> 0.3 m -> 0 in 3 s (|u| <= 1.4 so that 150 Hz carries it).
TEST(FlightTest, PlannedPathIsTrackedWithinTheLag) {
  afc::FlightOptions o = Flight150(1.4, 70, afc::FlightMode::kPlannedPath, 3.0);
  o.path_height_m = 0.3;
  o.path_seconds = 3.0;
  const afc::FlightResult r = afc::SimulateFlight(o);
  // Open loop: the 20 ms lag delays lift-off and the error integrates twice (the reason for the
  // feedback of Fig. 18), so the a-posteriori path is only roughly the plan.
  EXPECT_NEAR(r.max_altitude_m, 0.3, 0.1) << r.max_altitude_m;
  EXPECT_LT(r.rms_tracking_error_m, 0.1) << r.rms_tracking_error_m;
  EXPECT_EQ(r.lift_saturated_samples, 0);
}

TEST(FlightTest, RejectsBadOptions) {
  afc::FlightOptions o = Options150(1.0);
  o.mass_mg = 0;
  EXPECT_NE(o.Validate().find("mass"), std::string::npos);
  EXPECT_THROW(afc::SimulateFlight(o), std::invalid_argument);
  o.mass_mg = 56;
  o.line.slope = -1;
  EXPECT_NE(o.Validate().find("slope"), std::string::npos);
}

// Issue 16: --sensor-delay-s 1e300 overflowed lround(delay x rate) and an empty deque was
// popped; a delay longer than the run was accepted. Both are bad input now, found by Validate
// before any sample.
TEST(FlightTest, SensorDelayMustBeShorterThanTheFlight) {
  afc::FlightOptions o = Flight150(1.0, 56, afc::FlightMode::kHover, 1.0);
  EXPECT_EQ(o.Validate(), "");
  for (double delay : {1.0, 2.0, 1e15, 1e300}) {
    o.sensor_delay_s = delay;
    EXPECT_NE(o.Validate().find("sensor delay"), std::string::npos) << delay;
    EXPECT_THROW(afc::SimulateFlight(o), std::invalid_argument) << delay;
  }
  o.sensor_delay_s = 0.5;
  EXPECT_EQ(o.Validate(), "");
}

}  // namespace
}  // namespace flight_test
