// `flapkit fly`: vertical flight (eq. (1)) with the lift lookup and the AFC amplitude loop,
// open loop (a piecewise-constant amplitude profile or a planned path, Fig. 21) or hovering with
// an upper-level PID (Fig. 18) of [PerezArancibia2011]: afc/flight.h, docs/lift_and_flight.md.
// The flags and the rendering; the options, the typed run (fly_run.cc): flapkit/fly.h.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/fly.h"

namespace flapkit {
namespace fly_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<FlyOptions>* flags) {
  FlyOptions* f = &flags->options;
  sub->add_option("--lift", f->lift, "Lift record LIFT.csv (frequency_hz,amplitude,lift_mg)")
      ->required();
  sub->add_option("--plant", f->plant, "Plant P (flapkit.statespace/1)")->required();
  sub->add_option("--mass-mg", f->mass_mg, "Robot mass, mg")->required();
  sub->add_option("--wings", f->flight.wings, "Wings (default 2)");
  sub->add_option("--u-limit", f->u_limit, "Input limit |u| <= U (default 1; none: no limit)");
  sub->add_option("--frequency-hz", f->frequency_hz,
                  "Drive frequency (a line of LIFT.csv; default: the AFC config's, else the "
                  "recommended one for hovering)");
  sub->add_option("--afc", f->afc, "AFC loop (flapkit.afc/1); default: one harmonic with --tau");
  sub->add_option("--tau", f->tau_s, "Time constant of the default AFC loop, s (default 0.02)");
  sub->add_option("--drag", f->flight.drag_kg_per_s, "kappa_d of eq. (1), N s/m (default 0)");
  sub->add_option("--seconds", f->flight.seconds, "Duration, s (default 5)");
  sub->add_option("--amplitude", f->amplitude, "Open loop: A_r from t = 0");
  sub->add_option("--amplitude-step", f->amplitude_steps,
                  "Open loop: T:A, from T seconds on A_r = A (repeatable; e.g. 0.347:0.95)");
  sub->add_option("--path", f->path, "Planned path H:T: 0 -> H m -> 0 in T s (Fig. 21)");
  sub->add_option("--hover-m", f->hover_m, "Hover at this altitude, m (the default: 0.025)");
  sub->add_option("--kp", f->flight.kp, "PID proportional gain, 1/s^2 (default 108)");
  sub->add_option("--ki", f->flight.ki, "PID integral gain, 1/s^3 (default 216)");
  sub->add_option("--kd", f->flight.kd, "PID derivative gain, 1/s (default 18)");
  sub->add_option("--setpoint-weight", f->flight.setpoint_weight, "b of the P term (default 0.5)");
  sub->add_option("--sensor-noise-m", f->flight.sensor_noise_m,
                  "Sensor noise std, m (default 1e-4)");
  sub->add_option("--sensor-delay-s", f->flight.sensor_delay_s, "Sensor delay, s (default 1e-3)");
  sub->add_option("--sensor-rate-hz", f->flight.sensor_rate_hz, "Sensor rate, Hz (default 1000)");
  sub->add_option("--seed", f->seed, "Seed of the sensor noise (default 1)");
  sub->add_option("--settle-band-m", f->flight.settle_band_m, "Settling band, m (default 1e-3)");
  AddCsvFlags(sub, &f->csv, "Write t,x,x_dot,F_L_star,F_L,amplitude,x_d,x_measured");
  sub->add_option("--csv-stride", f->csv_stride, "Keep every STRIDE-th step (default 10)");
  sub->add_option("--plot", f->plot,
                  "Draw FILE.svg or FILE.png: altitude (mm) with the planned path or setpoint, "
                  "drive amplitude and lift against time (Figs. 21-22)");
  AddJsonFlag(sub, flags);
}

const bool kRegistered = RegisterRendered<&Flags, &RunFly, &FlyJson, &FlyText>(
    90, "fly",
    "Vertical flight (eq. 1) with the lift lookup and the AFC loop: open-loop amplitude profile, "
    "planned path, or PID hover (Fig. 18)");

nlohmann::json Opt(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

}  // namespace
}  // namespace fly_command

// Figs. 21-22 of [PerezArancibia2011]: altitude in mm with the a-priori trajectory (planned
// path or open-loop profile) or the hover setpoint; the actuator amplitude A with its limit; the
// lift per wing F_L and its command F_L* with the hover lift m g / n_wings.
plot::Figure FlightFigure(const afc::FlightResult& r, const afc::FlightOptions& o,
                          const std::string& mode) {
  plot::Panel alt, amp, lift;
  alt.title =
      "Altitude (" + mode + ", " + Fmt(o.mass_mg) + " mg at " + Fmt(o.line.frequency_hz) + " Hz)";
  alt.x_label = amp.x_label = lift.x_label = "time (s)";
  alt.y_label = "altitude x (mm)";
  alt.series.push_back(EnvelopeSeries("x (simulated)", r.t, r.x, 1, plot::Style::kLine, 1e3));
  if (o.mode == afc::FlightMode::kHover) {
    plot::Series ref;
    ref.label = "setpoint " + Fmt(o.hover_m * 1e3) + " mm";
    ref.x = {r.t.size() ? r.t(0) : 0.0, r.t.size() ? r.t(r.t.size() - 1) : o.seconds};
    ref.y = {o.hover_m * 1e3, o.hover_m * 1e3};
    ref.color = 2;
    ref.style = plot::Style::kDashed;
    alt.series.push_back(ref);
  } else {
    alt.series.push_back(EnvelopeSeries(o.mode == afc::FlightMode::kPlannedPath
                                            ? "x#dd#u (planned path)"
                                            : "x#dd#u (a-priori trajectory)",
                                        r.t, r.x_d, 2, plot::Style::kDashed, 1e3));
  }
  amp.title = "Drive amplitude A (the AFC loop's lag, time constant " +
              Fmt(o.amplitude_time_constant_s * 1e3, 3) + " ms)";
  amp.y_label = "amplitude A of y";
  amp.series.push_back(EnvelopeSeries("A", r.t, r.amplitude, 3));
  amp.hlines.push_back({o.max_amplitude, "A#dmax#u = " + Fmt(o.max_amplitude, 4), 9});
  amp.legend = false;
  lift.title = "Average lift per wing";
  lift.y_label = "lift per wing (mg)";
  lift.series.push_back(EnvelopeSeries("F#dL#u* (command)", r.t, r.lift_star_mg, 9));
  lift.series.push_back(EnvelopeSeries("F#dL#u (lookup line at A)", r.t, r.lift_mg, 2));
  lift.hlines.push_back({r.hover_lift_mg, "hover " + Fmt(r.hover_lift_mg, 4) + " mg", 0});
  LeaveRoomAtTop(&alt, 0.32);
  LeaveRoomAtTop(&amp, 0.12);
  LeaveRoomAtTop(&lift, 0.25);
  plot::Figure fig;
  fig.panels = {alt, amp, lift};
  fig.panel_height_px = 320;
  return fig;
}

nlohmann::json FlyJson(const FlyOutcome& out) {
  using fly_command::Opt;
  const afc::FlightOptions& o = out.flight;
  const afc::FlightResult& r = out.result;
  return {{"mode", out.mode},
          {"frequency_hz", o.line.frequency_hz},
          {"mass_mg", o.mass_mg},
          {"wings", o.wings},
          {"hover_lift_mg", r.hover_lift_mg},
          {"max_lift_mg", r.max_lift_mg},
          {"max_amplitude", o.max_amplitude},
          {"amplitude_time_constant_s", o.amplitude_time_constant_s},
          {"overshoot_percent", Opt(r.overshoot_percent)},
          {"settling_time_s", Opt(r.settling_time_s)},
          {"steady_state_error_m", r.steady_state_error_m},
          {"steady_max_abs_error_m", r.steady_max_abs_error_m},
          {"rms_tracking_error_m", r.rms_tracking_error_m},
          {"max_altitude_m", r.max_altitude_m},
          {"final_altitude_m", r.final_altitude_m},
          {"lift_saturated_samples", r.lift_saturated_samples},
          {"samples", r.t.size()},
          {"warnings", r.warnings},
          {"outputs", out.outputs},
          {"plots", out.plots},
          {"simulation_seconds", r.seconds}};
}

std::string FlyText(const FlyOutcome& out) {
  const afc::FlightOptions& o = out.flight;
  const afc::FlightResult& r = out.result;
  std::ostringstream s;
  s << out.mode << " flight of " << Fmt(o.mass_mg) << " mg on " << o.wings << " wings at "
    << Fmt(o.line.frequency_hz) << " Hz for " << Fmt(o.seconds) << " s: hover needs "
    << Fmt(r.hover_lift_mg) << " mg per wing, at most " << Fmt(r.max_lift_mg)
    << " mg; AFC time constant " << Fmt(o.amplitude_time_constant_s * 1e3, 4) << " ms\n";
  if (o.mode == afc::FlightMode::kHover) {
    s << "overshoot " << Fmt(*r.overshoot_percent, 4) << " %, settling time (within "
      << Fmt(o.settle_band_m * 1e3) << " mm) "
      << (r.settling_time_s ? Fmt(*r.settling_time_s, 4) + " s" : std::string("never"))
      << ", steady-state error " << Fmt(r.steady_state_error_m * 1e3, 4) << " mm (max "
      << Fmt(r.steady_max_abs_error_m * 1e3, 4) << " mm over the last " << Fmt(o.steady_window_s)
      << " s)\n";
  } else {
    s << "highest altitude " << Fmt(r.max_altitude_m, 4) << " m, final "
      << Fmt(r.final_altitude_m, 4) << " m, RMS deviation from the a-priori trajectory "
      << Fmt(r.rms_tracking_error_m, 4) << " m\n";
  }
  for (const std::string& p : out.outputs) s << "wrote " << p << "\n";
  for (const std::string& p : out.plots) s << "wrote " << p << "\n";
  return s.str();
}

}  // namespace flapkit
