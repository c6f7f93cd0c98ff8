// `flapkit fly`: vertical flight (eq. (1)) with the lift lookup and the AFC amplitude loop,
// open loop (a piecewise-constant amplitude profile or a planned path, Fig. 21) or hovering with
// an upper-level PID (Fig. 18) of [PerezArancibia2011]: afc/flight.h, docs/lift_and_flight.md.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "afc/analyze.h"
#include "afc/flight.h"
#include "afc/lift.h"
#include "afc/tune.h"
#include "flapkit/common.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace fly_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct FlyFlags {
  std::string lift, plant, afc, csv, path, plot;
  std::optional<double> mass_mg, frequency_hz, amplitude, hover_m;
  std::vector<std::string> amplitude_steps;
  afc::FlightOptions o;
  double u_limit = 1.0;
  std::string u_limit_text = "1";  // --u-limit U|none
  double tau_s = 0.02;
  long long seed = 1;
  int csv_stride = 10;
  bool json = false;
};

std::vector<double> Numbers(const std::string& s, const std::string& what) {
  std::vector<double> out;
  size_t pos = 0;
  while (true) {
    const size_t c = s.find(':', pos);
    const std::string part = s.substr(pos, c == std::string::npos ? std::string::npos : c - pos);
    double v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
        !std::isfinite(v)) {
      throw UsageError(what + ": \"" + s + "\" has \"" + part + "\", which is not a number");
    }
    out.push_back(v);
    if (c == std::string::npos) break;
    pos = c + 1;
  }
  if (out.size() != 2) throw UsageError(what + ": \"" + s + "\"");
  return out;
}

nlohmann::json Opt(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

// Envelope decimation for the plot: the first, smallest, largest and last sample of each of
// kPlotBuckets slices of time, so that the noisy F_L* of a hover keeps its band.
constexpr long kPlotBuckets = 2000;

plot::Series Line(const std::string& label, const Eigen::VectorXd& t, const Eigen::VectorXd& y,
                  double scale, int color, plot::Style style = plot::Style::kLine) {
  plot::Series s;
  s.label = label;
  s.color = color;
  s.style = style;
  const long n = std::min(t.size(), y.size());
  auto keep = [&](long k) {
    s.x.push_back(t(k));
    s.y.push_back(scale * y(k));
  };
  if (n <= 4 * kPlotBuckets) {
    for (long k = 0; k < n; ++k) keep(k);
    return s;
  }
  for (long b = 0; b < kPlotBuckets; ++b) {
    const long lo = b * n / kPlotBuckets, hi = (b + 1) * n / kPlotBuckets;
    long kmin = lo, kmax = lo;
    for (long k = lo; k < hi; ++k) {
      if (y(k) < y(kmin)) kmin = k;
      if (y(k) > y(kmax)) kmax = k;
    }
    const long ks[4] = {lo, std::min(kmin, kmax), std::max(kmin, kmax), hi - 1};
    for (int i = 0; i < 4; ++i)
      if (i == 0 || ks[i] != ks[i - 1]) keep(ks[i]);
  }
  return s;
}

// The y range from the data and the reference lines, with `top` of the height left free above
// them for the legend and the reference lines' labels (the legend sits at the top right).
void LeaveRoomAtTop(plot::Panel* p, double top) {
  double lo = INFINITY, hi = -INFINITY;
  for (const plot::Series& s : p->series) {
    for (double v : s.y) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  for (const plot::RefLine& l : p->hlines) {
    lo = std::min(lo, l.value);
    hi = std::max(hi, l.value);
  }
  if (!(lo < hi)) return;  // flat or empty: plot.cc pads it
  const double span = hi - lo;
  p->y_min = lo - 0.04 * span;
  p->y_max = hi + span * top / (1.0 - top);
}

// Figs. 21-22 of [PerezArancibia2011]: altitude in mm with the a-priori trajectory (planned
// path or open-loop profile) or the hover setpoint; the actuator amplitude A with its limit; the
// lift per wing F_L and its command F_L* with the hover lift m g / n_wings.
plot::Figure FlightFigure(const afc::FlightResult& r, const afc::FlightOptions& o,
                          const std::string& mode) {
  plot::Panel alt, amp, lift;
  alt.title = "Altitude (" + mode + ", " + Fmt(o.mass_mg) + " mg at " +
              Fmt(o.line.frequency_hz) + " Hz)";
  alt.x_label = amp.x_label = lift.x_label = "time (s)";
  alt.y_label = "altitude x (mm)";
  alt.series.push_back(Line("x (simulated)", r.t, r.x, 1e3, 1));
  if (o.mode == afc::FlightMode::kHover) {
    plot::Series ref;
    ref.label = "setpoint " + Fmt(o.hover_m * 1e3) + " mm";
    ref.x = {r.t.size() ? r.t(0) : 0.0, r.t.size() ? r.t(r.t.size() - 1) : o.seconds};
    ref.y = {o.hover_m * 1e3, o.hover_m * 1e3};
    ref.color = 2;
    ref.style = plot::Style::kDashed;
    alt.series.push_back(ref);
  } else {
    alt.series.push_back(Line(o.mode == afc::FlightMode::kPlannedPath ? "x#dd#u (planned path)"
                                                                      : "x#dd#u (a-priori trajectory)",
                              r.t, r.x_d, 1e3, 2, plot::Style::kDashed));
  }
  amp.title = "Drive amplitude A (the AFC loop's lag, time constant " +
              Fmt(o.amplitude_time_constant_s * 1e3, 3) + " ms)";
  amp.y_label = "amplitude A of y";
  amp.series.push_back(Line("A", r.t, r.amplitude, 1.0, 3));
  amp.hlines.push_back({o.max_amplitude, "A#dmax#u = " + Fmt(o.max_amplitude, 4), 9});
  amp.legend = false;
  lift.title = "Average lift per wing";
  lift.y_label = "lift per wing (mg)";
  lift.series.push_back(Line("F#dL#u* (command)", r.t, r.lift_star_mg, 1.0, 9));
  lift.series.push_back(Line("F#dL#u (lookup line at A)", r.t, r.lift_mg, 1.0, 2));
  lift.hlines.push_back({r.hover_lift_mg, "hover " + Fmt(r.hover_lift_mg, 4) + " mg", 0});
  LeaveRoomAtTop(&alt, 0.32);
  LeaveRoomAtTop(&amp, 0.12);
  LeaveRoomAtTop(&lift, 0.25);
  plot::Figure fig;
  fig.panels = {alt, amp, lift};
  fig.panel_height_px = 320;
  return fig;
}

int RunFly(FlyFlags& f) {
  if (!f.mass_mg) throw UsageError("--mass-mg M is required (the robot's mass, mg)");
  if (!std::isfinite(*f.mass_mg) || !(*f.mass_mg > 0)) {
    throw UsageError("--mass-mg is " + Fmt(*f.mass_mg) + ": give a mass > 0 mg");
  }
  if (f.o.wings < 1) throw UsageError("--wings is " + std::to_string(f.o.wings) + ": give >= 1");
  f.u_limit = ParseULimit(f.u_limit_text, "--u-limit");  // none: +infinity, no limit
  if (f.csv_stride < 1) throw UsageError("--csv-stride must be >= 1");
  if (f.seed < 0) throw UsageError("--seed must be a whole number >= 0");
  const int modes = (f.amplitude || !f.amplitude_steps.empty()) + !f.path.empty() +
                    static_cast<bool>(f.hover_m);
  if (modes > 1) {
    throw UsageError("give one of --amplitude/--amplitude-step (open loop), --path H:T (planned) "
                     "or --hover-m X (feedback)");
  }
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  if (!f.plot.empty() && f.plot == f.csv) {
    throw UsageError(f.plot + " is given for --csv and --plot: give each its own file");
  }
  CheckOutputs({f.lift, f.plant, f.afc}, {{"--csv", f.csv}, {"--plot", f.plot}});
  afc::FlightOptions& o = f.o;
  o.mass_mg = *f.mass_mg;
  o.seed = static_cast<std::uint64_t>(f.seed);
  if (f.amplitude || !f.amplitude_steps.empty()) {
    o.mode = afc::FlightMode::kAmplitudeProfile;
    o.amplitude_profile.clear();
    o.amplitude_profile.push_back({0.0, f.amplitude.value_or(0.0)});
    for (const std::string& s : f.amplitude_steps) {
      const auto v = Numbers(s, "--amplitude-step expects T:AMPLITUDE (seconds:A_r)");
      o.amplitude_profile.push_back({v[0], v[1]});
    }
    std::stable_sort(o.amplitude_profile.begin(), o.amplitude_profile.end(),
                     [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  } else if (!f.path.empty()) {
    o.mode = afc::FlightMode::kPlannedPath;
    const auto v = Numbers(f.path, "--path expects HEIGHT_M:SECONDS");
    o.path_height_m = v[0];
    o.path_seconds = v[1];
  } else {
    o.mode = afc::FlightMode::kHover;
    o.hover_m = f.hover_m.value_or(0.025);
  }

  const afc::LiftRecord rec = afc::ReadLiftCsv(f.lift);
  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  const afc::LiftLines lines = afc::FitLiftLines(rec.points);
  for (const std::string& w : lines.warnings) Warn(w);
  const double per_wing = o.mass_mg / o.wings;
  afc::LiftPlan plan;
  try {
    plan = afc::PlanLift(lines, plant, per_wing, f.u_limit);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.lift + " with " + f.plant + ": " + e.what());
  }
  std::optional<afc::AfcConfig> config;
  if (!f.afc.empty()) {
    config = afc::ReadAfcConfig(f.afc);
    if (!f.frequency_hz) f.frequency_hz = config->reference_hz();
  }
  if (!f.frequency_hz) {
    if (!plan.recommended_hz) {
      throw NumericalError("hovering " + Fmt(o.mass_mg) + " mg needs " + Fmt(per_wing) +
                           " mg per wing, infeasible at every frequency with |u| <= " +
                           Fmt(f.u_limit) + ": the best is " + Fmt(plan.best_hz) +
                           " Hz, with at most " + Fmt(plan.best_max_lift_mg) +
                           " mg (lighten the robot or raise --u-limit)");
    }
    f.frequency_hz = *plan.recommended_hz;
  }
  for (const std::string& w : plan.warnings) Warn(w);
  size_t li = lines.lines.size();
  std::string available;
  for (size_t i = 0; i < lines.lines.size(); ++i) {
    available += (i ? ", " : "") + Fmt(lines.lines[i].frequency_hz);
    if (std::abs(lines.lines[i].frequency_hz - *f.frequency_hz) <= 1e-4 * *f.frequency_hz) li = i;
  }
  if (li == lines.lines.size()) {
    throw UsageError("no lift line at " + Fmt(*f.frequency_hz) + " Hz in " + f.lift +
                     " (lines at " + available + " Hz)");
  }
  o.line = lines.lines[li];
  o.max_amplitude = plan.feasibility[li].max_amplitude;
  o.step_hz = plant.sample_rate_hz;
  if (!config) {
    // A one-harmonic AFC whose closed-loop pole sits T_s / tau inside the unit circle
    // (afc::StartingHarmonic, docs/tuning.md), so that its time constant is about tau.
    afc::AfcConfig c;
    c.sample_rate_hz = plant.sample_rate_hz;
    c.samples_per_cycle = plant.sample_rate_hz / *f.frequency_hz;
    if (!(f.tau_s > 0) || !std::isfinite(f.tau_s)) throw UsageError("--tau must be > 0 s");
    c.harmonics = {afc::StartingHarmonic(plant, c.samples_per_cycle, 1,
                                         plant.sample_time() / f.tau_s)};
    if (std::isfinite(f.u_limit)) {
      c.u_limit = f.u_limit;
    } else {
      c.u_limit.reset();
    }
    config = c;
  }
  afc::Analysis an;
  try {
    an = afc::Analyze(plant, *config);
  } catch (const std::invalid_argument& e) {
    throw UsageError((f.afc.empty() ? std::string("the AFC loop") : f.afc) + ": " + e.what());
  }
  const double tau = an.harmonics.at(0).time_constant_s;
  if (!an.margins.closed_loop_stable || !(tau > 0) || !std::isfinite(tau)) {
    throw NumericalError("the AFC loop at " + Fmt(*f.frequency_hz) + " Hz is not stable on " +
                         f.plant + " (time constant " + Fmt(tau) + " s): retune it");
  }
  o.amplitude_time_constant_s = tau;
  if (const std::string p = o.Validate(); !p.empty()) throw UsageError(p);
  const afc::FlightResult r = afc::SimulateFlight(o);
  for (const std::string& w : r.warnings) Warn(w);
  if (!f.csv.empty()) {
    try {
      sysid::WriteFileAtomic(f.csv, afc::FlightCsv(r, f.csv_stride));
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  const char* mode = o.mode == afc::FlightMode::kHover              ? "hover"
                     : o.mode == afc::FlightMode::kPlannedPath      ? "planned-path"
                                                                    : "amplitude-profile";
  if (!f.plot.empty()) RenderPlot(FlightFigure(r, o, mode), f.plot);
  if (f.json) {
    PrintJson({{"mode", mode},
               {"frequency_hz", o.line.frequency_hz},
               {"mass_mg", o.mass_mg},
               {"wings", o.wings},
               {"hover_lift_mg", r.hover_lift_mg},
               {"max_lift_mg", r.max_lift_mg},
               {"max_amplitude", o.max_amplitude},
               {"amplitude_time_constant_s", tau},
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
               {"outputs", f.csv.empty() ? nlohmann::json::array()
                                         : nlohmann::json::array({f.csv})},
               {"plots", f.plot.empty() ? nlohmann::json::array()
                                        : nlohmann::json::array({f.plot})},
               {"simulation_seconds", r.seconds}});
    return 0;
  }
  std::ostringstream s;
  s << mode << " flight of " << Fmt(o.mass_mg) << " mg on " << o.wings << " wings at "
    << Fmt(o.line.frequency_hz) << " Hz for " << Fmt(o.seconds) << " s: hover needs "
    << Fmt(r.hover_lift_mg) << " mg per wing, at most " << Fmt(r.max_lift_mg)
    << " mg; AFC time constant " << Fmt(tau * 1e3, 4) << " ms\n";
  if (o.mode == afc::FlightMode::kHover) {
    s << "overshoot " << Fmt(*r.overshoot_percent, 4) << " %, settling time (within "
      << Fmt(o.settle_band_m * 1e3) << " mm) "
      << (r.settling_time_s ? Fmt(*r.settling_time_s, 4) + " s" : std::string("never"))
      << ", steady-state error " << Fmt(r.steady_state_error_m * 1e3, 4) << " mm (max "
      << Fmt(r.steady_max_abs_error_m * 1e3, 4) << " mm over the last " << Fmt(o.steady_window_s)
      << " s)\n";
  } else {
    s << "highest altitude " << Fmt(r.max_altitude_m, 4) << " m, final " << Fmt(r.final_altitude_m, 4)
      << " m, RMS deviation from the a-priori trajectory " << Fmt(r.rms_tracking_error_m, 4)
      << " m\n";
  }
  if (!f.csv.empty()) s << "wrote " << f.csv << "\n";
  if (!f.plot.empty()) s << "wrote " << f.plot << "\n";
  std::cout << s.str();
  return 0;
}

Command AddFlyCommand(CLI::App& root) {
  auto f = std::make_shared<FlyFlags>();
  CLI::App* sub = root.add_subcommand(
      "fly", "Vertical flight (eq. 1) with the lift lookup and the AFC loop: open-loop amplitude "
             "profile, planned path, or PID hover (Fig. 18)");
  sub->add_option("--lift", f->lift, "Lift record LIFT.csv (frequency_hz,amplitude,lift_mg)")
      ->required();
  sub->add_option("--plant", f->plant, "Plant P (flapkit.statespace/1)")->required();
  sub->add_option("--mass-mg", f->mass_mg, "Robot mass, mg")->required();
  sub->add_option("--wings", f->o.wings, "Wings (default 2)");
  sub->add_option("--u-limit", f->u_limit_text,
                  "Input limit |u| <= U (default 1; none: no limit)");
  sub->add_option("--frequency-hz", f->frequency_hz,
                  "Drive frequency (a line of LIFT.csv; default: the AFC config's, else the "
                  "recommended one for hovering)");
  sub->add_option("--afc", f->afc, "AFC loop (flapkit.afc/1); default: one harmonic with --tau");
  sub->add_option("--tau", f->tau_s, "Time constant of the default AFC loop, s (default 0.02)");
  sub->add_option("--drag", f->o.drag_kg_per_s, "kappa_d of eq. (1), N s/m (default 0)");
  sub->add_option("--seconds", f->o.seconds, "Duration, s (default 5)");
  sub->add_option("--amplitude", f->amplitude, "Open loop: A_r from t = 0");
  sub->add_option("--amplitude-step", f->amplitude_steps,
                  "Open loop: T:A, from T seconds on A_r = A (repeatable; e.g. 0.347:0.95)");
  sub->add_option("--path", f->path, "Planned path H:T: 0 -> H m -> 0 in T s (Fig. 21)");
  sub->add_option("--hover-m", f->hover_m, "Hover at this altitude, m (the default: 0.025)");
  sub->add_option("--kp", f->o.kp, "PID proportional gain, 1/s^2 (default 108)");
  sub->add_option("--ki", f->o.ki, "PID integral gain, 1/s^3 (default 216)");
  sub->add_option("--kd", f->o.kd, "PID derivative gain, 1/s (default 18)");
  sub->add_option("--setpoint-weight", f->o.setpoint_weight, "b of the P term (default 0.5)");
  sub->add_option("--sensor-noise-m", f->o.sensor_noise_m, "Sensor noise std, m (default 1e-4)");
  sub->add_option("--sensor-delay-s", f->o.sensor_delay_s, "Sensor delay, s (default 1e-3)");
  sub->add_option("--sensor-rate-hz", f->o.sensor_rate_hz, "Sensor rate, Hz (default 1000)");
  sub->add_option("--seed", f->seed, "Seed of the sensor noise (default 1)");
  sub->add_option("--settle-band-m", f->o.settle_band_m, "Settling band, m (default 1e-3)");
  sub->add_option("--csv", f->csv,
                  "Write t,x,x_dot,F_L_star,F_L,amplitude,x_d,x_measured");
  sub->add_option("-o,--out", f->csv, "Alias of --csv (the result table)");
  sub->add_option("--csv-stride", f->csv_stride, "Keep every STRIDE-th step (default 10)");
  sub->add_option("--plot", f->plot,
                  "Draw FILE.svg or FILE.png: altitude (mm) with the planned path or setpoint, "
                  "drive amplitude and lift against time (Figs. 21-22)");
  sub->add_flag("--json", f->json, "Print the results as one JSON object");
  return {sub, [f]() { return RunFly(*f); }};
}

static const bool kRegistered = RegisterCommand(90, &AddFlyCommand);

}  // namespace
}  // namespace fly_command
}  // namespace flapkit
