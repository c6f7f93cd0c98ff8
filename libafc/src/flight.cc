// Vertical flight with the lift lookup and the AFC amplitude loop: afc/flight.h.
#include "afc/flight.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <deque>
#include <random>
#include <stdexcept>

#include "internal/number_format.h"

namespace afc {
namespace {

std::string Num(double v) { return sysid::internal::FormatG(v, 10); }
std::string Shortest(double v) { return sysid::internal::FormatShortest(v); }

bool Finite(std::initializer_list<double> vs) {
  return std::all_of(vs.begin(), vs.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

std::string FlightOptions::Validate() const {
  if (!std::isfinite(mass_mg) || !(mass_mg > 0)) {
    return "mass is " + Num(mass_mg) + " mg: give a mass > 0";
  }
  if (wings < 1) return "wings is " + std::to_string(wings) + ": give 1 or more";
  // max_amplitude may be +infinity (no input limit: flapkit fly --u-limit none).
  if (!Finite({drag_kg_per_s, gravity, step_hz, seconds,
               amplitude_time_constant_s, path_height_m, path_seconds, hover_m, kp, ki, kd,
               setpoint_weight, derivative_filter_rad_s, sensor_rate_hz, sensor_noise_m,
               sensor_delay_s, settle_band_m, steady_window_s, line.slope, line.intercept})) {
    return "a flight option is not finite (give finite numbers)";
  }
  if (drag_kg_per_s < 0) return "drag is " + Num(drag_kg_per_s) + " N s/m: give >= 0";
  if (!(gravity > 0)) return "gravity must be > 0";
  if (!(step_hz > 0)) return "the integration rate must be > 0 Hz";
  if (!(seconds > 0) || seconds * step_hz > 1e9) {
    return "duration is " + Num(seconds) + " s: give > 0 and at most 1e9 steps";
  }
  if (!(line.slope > 0)) {
    return "the lift line at " + Num(line.frequency_hz) + " Hz has slope " + Num(line.slope) +
           " mg per unit amplitude: lift must grow with the amplitude to be controlled";
  }
  if (std::isnan(max_amplitude) || !(max_amplitude > 0)) {
    return "the largest amplitude must be > 0 (or +infinity: no limit)";
  }
  if (!(amplitude_time_constant_s > 0)) {
    return "the AFC time constant is " + Num(amplitude_time_constant_s) +
           " s: the loop must be stable (a positive time constant)";
  }
  if (mode == FlightMode::kAmplitudeProfile) {
    if (amplitude_profile.empty()) return "the amplitude profile is empty";
    for (const AmplitudeStep& s : amplitude_profile) {
      if (!Finite({s.t_s, s.amplitude}) || s.amplitude < 0 || s.t_s < 0) {
        return "amplitude step " + Num(s.t_s) + ":" + Num(s.amplitude) +
               ": give a time >= 0 and an amplitude >= 0";
      }
    }
  }
  if (mode == FlightMode::kPlannedPath && (!(path_height_m > 0) || !(path_seconds > 0))) {
    return "the planned path needs a height > 0 and a duration > 0";
  }
  if (mode == FlightMode::kHover) {
    if (!(hover_m > 0)) return "hover altitude is " + Num(hover_m) + " m: give > 0";
    if (kp < 0 || ki < 0 || kd < 0) return "PID gains must be >= 0";
    if (!(sensor_rate_hz > 0) || sensor_rate_hz > step_hz) {
      return "sensor rate is " + Num(sensor_rate_hz) + " Hz: give > 0 and at most the "
             "integration rate (" + Num(step_hz) + " Hz)";
    }
    if (sensor_noise_m < 0 || sensor_delay_s < 0) return "sensor noise and delay must be >= 0";
    // Checked before delay x rate is rounded to a sample count (1e300 s overflowed lround): a
    // delay as long as the run would feed the controller nothing but the starting altitude.
    if (sensor_delay_s >= seconds) {
      return "sensor delay is " + Num(sensor_delay_s) + " s, not shorter than the flight (" +
             Num(seconds) + " s): give a delay below the duration";
    }
    if (!(derivative_filter_rad_s > 0)) return "the derivative filter must be > 0 rad/s";
  }
  if (!(settle_band_m > 0)) return "the settling band must be > 0 m";
  if (!(steady_window_s > 0)) return "the steady-state window must be > 0 s";
  return "";
}

FlightResult SimulateFlight(const FlightOptions& o) {
  if (const std::string p = o.Validate(); !p.empty()) throw std::invalid_argument(p);
  const auto t0 = std::chrono::steady_clock::now();
  const long K = std::max<long>(1, std::lround(o.seconds * o.step_hz));
  const double dt = 1.0 / o.step_hz;
  const double g = o.gravity;
  const double m_kg = o.mass_mg * 1e-6;
  const double n = o.wings;
  const double hover_lift = o.mass_mg / n;  // mg per wing that balances the weight
  const double a_zero = std::max(0.0, -o.line.intercept / o.line.slope);
  const double f_max = std::max(0.0, o.line.Lift(o.max_amplitude));
  const double lag = 1.0 - std::exp(-dt / o.amplitude_time_constant_s);
  // Acceleration of eq. (1) for a lift per wing F (mg) at speed v.
  auto accel = [&](double lift, double v) {
    return g * (n * lift / o.mass_mg - 1.0) - o.drag_kg_per_s / m_kg * v;
  };
  auto step = [&](double& x, double& v, double a) {  // semi-implicit Euler, ground at x = 0
    if (x <= 0 && a <= 0 && v <= 0) {
      x = 0;
      v = 0;
      return;
    }
    v += a * dt;
    x += v * dt;
    if (x < 0) {
      x = 0;
      v = 0;
    }
  };

  FlightResult r;
  r.max_lift_mg = f_max;
  r.hover_lift_mg = hover_lift;
  for (Eigen::VectorXd* vec : {&r.t, &r.x, &r.x_dot, &r.lift_star_mg, &r.lift_mg, &r.amplitude,
                               &r.x_d, &r.x_measured}) {
    vec->resize(K);
  }
  if (f_max < hover_lift) {
    r.warnings.push_back("the largest lift at " + Num(o.line.frequency_hz) + " Hz is " +
                         Num(f_max) + " mg per wing, less than the " + Num(hover_lift) +
                         " mg that carry " + Num(o.mass_mg) + " mg on " +
                         std::to_string(o.wings) + " wing(s): the robot cannot hover");
  }

  double x = 0, v = 0, amp = 0;
  double xd = 0, vd = 0;  // a-priori trajectory (kAmplitudeProfile)
  // Hover controller state.
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const long sensor_every = std::max<long>(1, std::lround(o.step_hz / o.sensor_rate_hz));
  const double ts = sensor_every * dt;
  const long delay = std::lround(o.sensor_delay_s * o.step_hz);
  std::deque<double> history;  // true altitudes of the last `delay` steps
  double xm = 0, xm_prev = 0, vm = 0, integral = 0, lift_star = hover_lift;
  bool have_measurement = false;
  const double vel_alpha = 1.0 - std::exp(-o.derivative_filter_rad_s * ts);
  size_t profile_i = 0;

  for (long k = 0; k < K; ++k) {
    const double t = k * dt;
    double demand = 0;      // F_L* before saturation
    double x_ref = 0;
    switch (o.mode) {
      case FlightMode::kAmplitudeProfile: {
        while (profile_i + 1 < o.amplitude_profile.size() &&
               o.amplitude_profile[profile_i + 1].t_s <= t + 1e-12) {
          ++profile_i;
        }
        const double a_r = o.amplitude_profile[profile_i].t_s <= t + 1e-12
                               ? o.amplitude_profile[profile_i].amplitude
                               : 0.0;
        demand = a_r > 0 ? std::max(0.0, o.line.Lift(a_r)) : 0.0;
        x_ref = xd;
        break;
      }
      case FlightMode::kPlannedPath: {
        const double T = o.path_seconds, h = o.path_height_m, w = 2 * M_PI / T;
        double p = 0, pv = 0, pa = 0;
        if (t <= T) {
          p = h * (1 - std::cos(w * t)) / 2;
          pv = h * w * std::sin(w * t) / 2;
          pa = h * w * w * std::cos(w * t) / 2;
        }
        x_ref = p;
        demand = (o.mass_mg / n) * (1.0 + (pa + o.drag_kg_per_s / m_kg * pv) / g);
        break;
      }
      case FlightMode::kHover: {
        x_ref = o.hover_m;
        history.push_back(x);
        while (static_cast<long>(history.size()) > delay + 1) history.pop_front();
        if (k % sensor_every == 0) {
          xm = history.front() + o.sensor_noise_m * noise(rng);
          if (have_measurement) {
            vm += vel_alpha * ((xm - xm_prev) / ts - vm);
          }
          xm_prev = xm;
          const double e = x_ref - xm;
          const double a_cmd = o.kp * (o.setpoint_weight * x_ref - xm) + o.ki * integral - o.kd * vm;
          lift_star = (o.mass_mg / n) * (1.0 + (a_cmd + o.drag_kg_per_s / m_kg * vm) / g);
          // Anti-windup (conditional integration): integrate unless the demand is saturated and
          // the error would push it further out.
          const bool high = lift_star >= f_max && e > 0;
          const bool low = lift_star <= 0 && e < 0;
          if (!high && !low && have_measurement) integral += e * ts;
          have_measurement = true;
        }
        demand = lift_star;
        break;
      }
    }
    const double lift_star_sat = std::clamp(demand, 0.0, f_max);
    if (demand > f_max + 1e-12 || demand < 0) ++r.lift_saturated_samples;
    const double amp_star =
        lift_star_sat <= 0 ? 0.0
                           : std::clamp((lift_star_sat - o.line.intercept) / o.line.slope, a_zero,
                                        o.max_amplitude);
    const double lift = std::max(0.0, o.line.Lift(amp));
    r.t(k) = t;
    r.x(k) = x;
    r.x_dot(k) = v;
    r.lift_star_mg(k) = lift_star_sat;
    r.lift_mg(k) = amp > 0 ? lift : 0.0;
    r.amplitude(k) = amp;
    r.x_d(k) = x_ref;
    r.x_measured(k) = o.mode == FlightMode::kHover ? xm : x;
    step(x, v, accel(r.lift_mg(k), v));
    if (o.mode == FlightMode::kAmplitudeProfile) step(xd, vd, accel(lift_star_sat, vd));
    amp += lag * (amp_star - amp);
  }

  // Metrics.
  r.max_altitude_m = r.x.maxCoeff();
  r.final_altitude_m = r.x(K - 1);
  const long w0 = std::max<long>(0, K - std::lround(o.steady_window_s * o.step_hz));
  double sum = 0, maxabs = 0, sq = 0;
  for (long k = 0; k < K; ++k) {
    const double e = r.x(k) - r.x_d(k);
    sq += e * e;
    if (k >= w0) {
      sum += e;
      maxabs = std::max(maxabs, std::abs(e));
    }
  }
  r.steady_state_error_m = sum / static_cast<double>(K - w0);
  r.steady_max_abs_error_m = maxabs;
  r.rms_tracking_error_m = std::sqrt(sq / static_cast<double>(K));
  if (o.mode == FlightMode::kHover) {
    r.overshoot_percent = 100.0 * std::max(0.0, r.max_altitude_m - o.hover_m) / o.hover_m;
    long last_out = -1;
    for (long k = 0; k < K; ++k)
      if (std::abs(r.x(k) - o.hover_m) > o.settle_band_m) last_out = k;
    if (last_out < K - 1) {
      r.settling_time_s = (last_out + 1) * dt;
    } else {
      r.warnings.push_back("the robot did not settle within " + Shortest(o.settle_band_m) +
                           " m of " + Shortest(o.hover_m) + " m in " + Shortest(o.seconds) + " s");
    }
  }
  if (r.lift_saturated_samples > 0) {
    r.warnings.push_back("F_L* was saturated to [0, " + Num(f_max) + "] mg on " +
                         std::to_string(r.lift_saturated_samples) + " of " + std::to_string(K) +
                         " steps");
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.summary = sysid::MakeSummary(sysid::SummaryStatus::kOk, "", r.warnings, r.seconds);
  return r;
}

std::string FlightCsv(const FlightResult& r, int stride) {
  if (stride < 1) throw std::invalid_argument("FlightCsv: stride must be >= 1");
  std::string s = "t,x,x_dot,F_L_star,F_L,amplitude,x_d,x_measured\n";
  for (long k = 0; k < r.t.size(); k += stride) {
    for (const Eigen::VectorXd* c : {&r.t, &r.x, &r.x_dot, &r.lift_star_mg, &r.lift_mg,
                                     &r.amplitude, &r.x_d, &r.x_measured}) {
      if (c != &r.t) s += ',';
      s += Shortest((*c)(k));
    }
    s += '\n';
  }
  return s;
}

}  // namespace afc
