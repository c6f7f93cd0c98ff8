// Vertical flight of a flapping-wing microrobot, Section II-A and Fig. 18 of
// [PerezArancibia2011]. Symbols:
//   eq. (1) with drag:  m x'' = n_wings F_L - m g - kappa_d x'      (x altitude, m; x >= 0: the
//                       robot rests on the ground while the net force points down)
//   lift per wing:      F_L = max(0, slope A + intercept)  (mg; the lookup line at f_r, afc/lift.h)
//   actuator amplitude: A follows the commanded amplitude A* through a first-order lag whose time
//                       constant tau is the AFC loop's (afc::Analyze: -T_s / ln|p| of the
//                       closed-loop pole nearest the reference frequency), A(0) = 0:
//                       A(k+1) = A(k) + (1 - e^{-T/tau}) (A*(k) - A(k))
//   lookup (Fig. 18):   A* = clamp((F_L* - intercept) / slope, A_0, A_max), A_0 = max(0,
//                       -intercept/slope), A_max = u_limit |P|: F_L* beyond [0, F_max] saturates.
// Three ways to make F_L*(t):
//  - kAmplitudeProfile: piecewise-constant A_r(t) (the paper's 1.2 then 0.95 from 0.347 s);
//    F_L* = line(A_r); x_d is the a-priori trajectory (eq. (1) driven by F_L* without the lag);
//  - kPlannedPath: x_d(t) = h (1 - cos(2 pi t / T)) / 2 for t <= T, else 0 (0 -> h -> 0 in T s),
//    F_L* = (m / n_wings)(x_d'' + g + kappa_d x_d' / m) (the a-priori plan of Fig. 21);
//  - kHover: PID on the measured altitude with anti-windup (Fig. 18's upper-level controller):
//    a* = kp (b x_ref - x_m) + ki int(x_ref - x_m) - kd v_m,  F_L* = (m / n_wings)(g + a* +
//    kappa_d v_m / m); x_m = x(t - delay) + N(0, noise^2) sampled at the sensor rate, v_m its
//    filtered difference; the integrator stops while F_L* saturates in the direction of the error.
#ifndef AFC_FLIGHT_H_
#define AFC_FLIGHT_H_

#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "afc/config.h"
#include "afc/lift.h"

namespace afc {

enum class FlightMode { kAmplitudeProfile, kPlannedPath, kHover };

struct FlightOptions {
  double mass_mg = 56.0;       ///< m, mg (> 0)
  int wings = 2;               ///< n_wings (>= 1)
  double drag_kg_per_s = 0.0;  ///< kappa_d, N s / m (>= 0)
  double gravity = 9.80665;    ///< g, m/s^2
  double step_hz = 10000.0;    ///< integration rate (the AFC sample rate), Hz
  double seconds = 5.0;        ///< duration
  LiftLine line;               ///< lookup line at the drive frequency (slope > 0)
  double max_amplitude = 1.0;  ///< A_max = u_limit |P(f_r)|
  double amplitude_time_constant_s = 0.02;  ///< tau of the AFC loop, > 0

  FlightMode mode = FlightMode::kHover;
  std::vector<AmplitudeStep> amplitude_profile;  ///< kAmplitudeProfile: from t_s on A_r (sorted)
  double path_height_m = 0.3, path_seconds = 3.0;  ///< kPlannedPath
  double hover_m = 0.025;                        ///< kHover: x_ref

  // Upper-level PID (kHover). Defaults: closed-loop poles of the double integrator near -6 rad/s.
  double kp = 108.0;   ///< 1/s^2
  double ki = 216.0;   ///< 1/s^3
  double kd = 18.0;    ///< 1/s
  double setpoint_weight = 0.5;  ///< b: proportional action on b x_ref - x_m
  double derivative_filter_rad_s = 60.0;  ///< cutoff of the velocity estimate
  // Altitude sensor (kHover).
  double sensor_rate_hz = 1000.0;
  double sensor_noise_m = 1e-4;  ///< standard deviation
  double sensor_delay_s = 1e-3;
  std::uint64_t seed = 1;

  double settle_band_m = 1e-3;  ///< settling: |x - x_ref| <= band from then on
  double steady_window_s = 1.0;  ///< steady-state error over the last window

  /// Empty when valid, else what is wrong.
  std::string Validate() const;
};

struct FlightResult {
  Eigen::VectorXd t, x, x_dot, lift_star_mg, lift_mg, amplitude, x_d, x_measured;
  long lift_saturated_samples = 0;  ///< samples where F_L* was outside [0, F_max]
  double max_lift_mg = 0.0;         ///< F_max
  double hover_lift_mg = 0.0;       ///< m / n_wings
  double max_altitude_m = 0.0, final_altitude_m = 0.0;
  // kHover: against x_ref. Others: against x_d.
  std::optional<double> overshoot_percent;  ///< kHover: 100 max(0, max x - x_ref) / x_ref
  std::optional<double> settling_time_s;    ///< kHover; unset when it never settles
  double steady_state_error_m = 0.0;        ///< mean(x - x_ref or x_d) over the last window
  double steady_max_abs_error_m = 0.0;      ///< max |x - x_ref or x_d| over the last window
  double rms_tracking_error_m = 0.0;        ///< RMS of x - x_d over the run
  std::vector<std::string> warnings;
  double seconds = 0.0;  ///< wall time
  /// The common summary (sysid/summary.h): kOk with the warnings and the wall time.
  sysid::Summary summary;
};

/// Simulates the flight. Throws std::invalid_argument when options.Validate() is not empty.
FlightResult SimulateFlight(const FlightOptions& options);

/// CSV text: `t,x,x_dot,F_L_star,F_L,amplitude,x_d,x_measured`, every `stride`-th sample.
std::string FlightCsv(const FlightResult& result, int stride = 1);

}  // namespace afc

#endif  // AFC_FLIGHT_H_
