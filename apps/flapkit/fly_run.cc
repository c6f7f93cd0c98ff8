// The run of `flapkit fly` (flapkit/fly.h): options checked, the lift lookup planned, the AFC
// loop checked, the flight simulated (afc/flight.h) and --csv and --plot written.
#include <algorithm>
#include <charconv>
#include <cmath>

#include "afc/analyze.h"
#include "afc/lift.h"
#include "afc/tune.h"
#include "flapkit/common.h"
#include "flapkit/fly.h"
#include "sysid/file_io.h"
#include "sysid/state_space.h"

namespace flapkit {
namespace fly_run {  // one per file, like the command files (unity batches)
namespace {

// The mode and its trajectory from the flags (checked by FlyOptions::Validate).
void SetMode(const FlyOptions& f, afc::FlightOptions* o) {
  if (f.amplitude || !f.amplitude_steps.empty()) {
    o->mode = afc::FlightMode::kAmplitudeProfile;
    o->amplitude_profile.clear();
    o->amplitude_profile.push_back({0.0, f.amplitude.value_or(0.0)});
    for (const std::string& s : f.amplitude_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--amplitude-step expects T:AMPLITUDE (seconds:A_r)");
      o->amplitude_profile.push_back({v[0], v[1]});
    }
    std::stable_sort(o->amplitude_profile.begin(), o->amplitude_profile.end(),
                     [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  } else if (!f.path.empty()) {
    o->mode = afc::FlightMode::kPlannedPath;
    const auto v = SplitNumbers(f.path, 2, 2, "--path expects HEIGHT_M:SECONDS");
    o->path_height_m = v[0];
    o->path_seconds = v[1];
  } else {
    o->mode = afc::FlightMode::kHover;
    o->hover_m = f.hover_m.value_or(0.025);
  }
}

// The drive frequency (the flag, the config's, else the plan's recommendation) and its lift
// line: o->line and o->max_amplitude. Returns the AFC config read from --afc, if any.
std::optional<afc::AfcConfig> PickLine(const FlyOptions& f, const afc::LiftRecord& rec,
                                       const sysid::StateSpace& plant, double u_limit,
                                       afc::FlightOptions* o, double* hz,
                                       std::vector<std::string>* warnings) {
  const afc::LiftLines lines = afc::FitLiftLines(rec.points);
  warnings->insert(warnings->end(), lines.warnings.begin(), lines.warnings.end());
  const double per_wing = o->mass_mg / o->wings;
  afc::LiftPlan plan;
  try {
    plan = afc::PlanLift(lines, plant, per_wing, u_limit);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.lift + " with " + f.plant + ": " + e.what());
  }
  std::optional<afc::AfcConfig> config;
  std::optional<double> frequency_hz = f.frequency_hz;
  if (!f.afc.empty()) {
    config = afc::ReadAfcConfig(f.afc);
    if (!frequency_hz) frequency_hz = config->reference_hz();
  }
  if (!frequency_hz) {
    if (!plan.summary.ok()) {
      throw NumericalError(
          "hovering " + Fmt(o->mass_mg) + " mg needs " + Fmt(per_wing) +
          " mg per wing, infeasible at every frequency with |u| <= " + Fmt(u_limit) +
          ": the best is " + Fmt(plan.best_hz) + " Hz, with at most " + Fmt(plan.best_max_lift_mg) +
          " mg (lighten the robot or raise --u-limit)");
    }
    frequency_hz = *plan.recommended_hz;
  }
  warnings->insert(warnings->end(), plan.summary.warnings.begin(), plan.summary.warnings.end());
  size_t li = lines.lines.size();
  std::string available;
  for (size_t i = 0; i < lines.lines.size(); ++i) {
    available += (i ? ", " : "") + Fmt(lines.lines[i].frequency_hz);
    if (std::abs(lines.lines[i].frequency_hz - *frequency_hz) <= 1e-4 * *frequency_hz) li = i;
  }
  if (li == lines.lines.size()) {
    throw UsageError("no lift line at " + Fmt(*frequency_hz) + " Hz in " + f.lift + " (lines at " +
                     available + " Hz)");
  }
  o->line = lines.lines[li];
  o->max_amplitude = plan.feasibility[li].max_amplitude;
  *hz = *frequency_hz;
  return config;
}

// The AFC loop's time constant at the drive frequency: of --afc, else of a one-harmonic AFC
// whose closed-loop pole sits T_s / tau inside the unit circle (afc::StartingHarmonic,
// docs/tuning.md), so that its time constant is about tau.
double AfcTimeConstant(const FlyOptions& f, const sysid::StateSpace& plant, double u_limit,
                       double hz, std::optional<afc::AfcConfig> config) {
  if (!config) {
    afc::AfcConfig c;
    c.sample_rate_hz = plant.sample_rate_hz;
    c.samples_per_cycle = plant.sample_rate_hz / hz;
    if (!(f.tau_s > 0) || !std::isfinite(f.tau_s)) throw UsageError("--tau must be > 0 s");
    c.harmonics = {
        afc::StartingHarmonic(plant, c.samples_per_cycle, 1, plant.sample_time() / f.tau_s)};
    if (std::isfinite(u_limit)) {
      c.u_limit = u_limit;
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
    throw NumericalError("the AFC loop at " + Fmt(hz) + " Hz is not stable on " + f.plant +
                         " (time constant " + Fmt(tau) + " s): retune it");
  }
  return tau;
}

}  // namespace
}  // namespace fly_run

void FlyOptions::Validate() const {
  if (!mass_mg) throw UsageError("--mass-mg M is required (the robot's mass, mg)");
  if (!std::isfinite(*mass_mg) || !(*mass_mg > 0)) {
    throw UsageError("--mass-mg is " + Fmt(*mass_mg) + ": give a mass > 0 mg");
  }
  if (flight.wings < 1) {
    throw UsageError("--wings is " + std::to_string(flight.wings) + ": give >= 1");
  }
  ParseULimit(u_limit, "--u-limit");
  if (csv_stride < 1) throw UsageError("--csv-stride must be >= 1");
  if (seed < 0) throw UsageError("--seed must be a whole number >= 0");
  const int modes =
      (amplitude || !amplitude_steps.empty()) + !path.empty() + static_cast<bool>(hover_m);
  if (modes > 1) {
    throw UsageError(
        "give one of --amplitude/--amplitude-step (open loop), --path H:T (planned) "
        "or --hover-m X (feedback)");
  }
  if (!plot.empty()) CheckPlotPath(plot, "--plot");
  if (!csv.empty()) CheckWritable(csv, "--csv");
  if (!plot.empty() && plot == csv) {
    throw UsageError(plot + " is given for --csv and --plot: give each its own file");
  }
  CheckOutputs({lift, plant, afc}, {{"--csv", csv}, {"--plot", plot}});
}

FlyOutcome RunFly(const FlyOptions& f) {
  f.Validate();
  FlyOutcome out;
  WarningsOnError warn_on_error(&out.warnings);
  const double u_limit = ParseULimit(f.u_limit, "--u-limit");  // none: +infinity, no limit
  afc::FlightOptions& o = out.flight;
  o = f.flight;
  o.mass_mg = *f.mass_mg;
  o.seed = static_cast<std::uint64_t>(f.seed);
  fly_run::SetMode(f, &o);
  const afc::LiftRecord rec = afc::ReadLiftCsv(f.lift);
  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  double hz = 0.0;
  std::optional<afc::AfcConfig> config =
      fly_run::PickLine(f, rec, plant, u_limit, &o, &hz, &out.warnings);
  o.step_hz = plant.sample_rate_hz;
  o.amplitude_time_constant_s = fly_run::AfcTimeConstant(f, plant, u_limit, hz, config);
  if (const std::string p = o.Validate(); !p.empty()) throw UsageError(p);
  out.result = afc::SimulateFlight(o);
  out.warnings.insert(out.warnings.end(), out.result.summary.warnings.begin(),
                      out.result.summary.warnings.end());
  if (!f.csv.empty()) {
    WriteOutput(f.csv, afc::FlightCsv(out.result, f.csv_stride));
    out.outputs.push_back(f.csv);
  }
  out.mode = o.mode == afc::FlightMode::kHover         ? "hover"
             : o.mode == afc::FlightMode::kPlannedPath ? "planned-path"
                                                       : "amplitude-profile";
  if (!f.plot.empty()) {
    RenderPlot(FlightFigure(out.result, o, out.mode), f.plot);
    out.plots.push_back(f.plot);
  }
  return out;
}

}  // namespace flapkit
