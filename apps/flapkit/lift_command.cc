// `flapkit lift`: the lift lookup lines of Fig. 17 and the feasibility of Table II of
// [PerezArancibia2011], or eq. (2) on a raw force record: afc/lift.h, docs/lift_and_flight.md.
// The flags and the rendering; the options, the typed run (lift_run.cc): flapkit/lift.h.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/lift.h"
#include "flapkit/run_support.h"

namespace flapkit {
namespace lift_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<LiftOptions>* flags) {
  LiftOptions& o = flags->options;
  sub->add_option("LIFT.csv", o.lift, "Rows frequency_hz,amplitude,lift_mg (lift per wing)");
  sub->add_option("--plant", o.plant, "Plant P (flapkit.statespace/1) for |P(f)|");
  sub->add_option("--target-mg", o.target_mg, "Target average lift per wing, mg");
  sub->add_option("--u-limit", o.u_limit, "Input limit |u| <= U (default 1; none: no limit)");
  sub->add_option("--wings", o.wings, "Wings (for the mass that can be carried; default 2)");
  sub->add_option("--force", o.force,
                  "Raw force record (columns t,force_mg: force in column 2): eq. (2)");
  sub->add_option("--nl", o.nl, "N_L of eq. (2), samples (default 1000)");
  AddCsvFlags(sub, &o.csv, "With --force: write k,force_mg,average_mg");
  sub->add_option("--plot", o.plot,
                  "Draw FILE.svg or FILE.png: the points and fitted lines per frequency with the "
                  "target (Fig. 17); with --force the record and its moving average");
  AddJsonFlag(sub, flags);
}

const bool kRegistered = RegisterRendered<&Flags, &RunLift, &LiftJson, &LiftText>(
    80, "lift",
    "Lift lookup lines per frequency (Fig. 17), feasibility and RMS of u for a target lift "
    "(Table II), or eq. (2) on a raw force record");

nlohmann::json ForceJson(const LiftOutcome& r) {
  const Eigen::VectorXd& full = r.full_average;
  return {{"nl", r.nl},
          {"samples", r.samples},
          {"full_windows", full.size()},
          {"average_lift_mg", full.mean()},
          {"last_average_mg", full(full.size() - 1)},
          {"min_average_mg", full.minCoeff()},
          {"max_average_mg", full.maxCoeff()},
          {"outputs", r.outputs},
          {"plots", r.plots}};
}

std::string ForceText(const LiftOutcome& r) {
  const Eigen::VectorXd& full = r.full_average;
  std::ostringstream o;
  o << "eq. (2) with N_L = " << r.nl << " on " << r.samples << " samples: average lift "
    << Fmt(full.mean()) << " mg (last window " << Fmt(full(full.size() - 1)) << " mg, range "
    << Fmt(full.minCoeff()) << " to " << Fmt(full.maxCoeff()) << " mg)\n";
  for (const std::string& p : r.outputs) o << "wrote " << p << "\n";
  for (const std::string& p : r.plots) o << "wrote " << p << "\n";
  return o.str();
}

}  // namespace
}  // namespace lift_command

nlohmann::json LiftJson(const LiftOutcome& r) {
  if (r.force_mode) return lift_command::ForceJson(r);
  nlohmann::json jl = nlohmann::json::array(), jf = nlohmann::json::array();
  for (const afc::LiftLine& l : r.lines.lines) {
    jl.push_back({{"frequency_hz", l.frequency_hz},
                  {"slope", l.slope},
                  {"intercept", l.intercept},
                  {"r_squared", l.r_squared},
                  {"points", l.points},
                  {"slope_std_error", FiniteOrNull(l.slope_std_error)},
                  {"intercept_std_error", FiniteOrNull(l.intercept_std_error)},
                  {"amplitude_range", {l.min_amplitude, l.max_amplitude}}});
  }
  for (const afc::LiftFeasibility& fe : r.plan.feasibility) {
    jf.push_back({{"frequency_hz", fe.frequency_hz},
                  {"plant_gain", fe.plant_gain},
                  {"max_amplitude", fe.max_amplitude},
                  {"max_lift_mg", fe.max_lift_mg},
                  {"max_mass_mg", fe.max_lift_mg * r.wings},
                  {"amplitude_for_target", FiniteOrNull(fe.amplitude_for_target)},
                  {"rms_u", fe.rms_u ? nlohmann::json(*fe.rms_u) : nlohmann::json()},
                  {"feasible", fe.feasible}});
  }
  return {
      {"lines", jl},
      {"feasibility", jf},
      {"recommended_hz", *r.plan.recommended_hz},
      {"runner_up_hz",
       r.plan.runner_up_hz ? nlohmann::json(*r.plan.runner_up_hz) : nlohmann::json()},
      {"target_mg", r.target_mg},
      {"u_limit", std::isfinite(r.u_limit) ? nlohmann::json(r.u_limit) : nlohmann::json(nullptr)},
      {"wings", r.wings},
      {"warnings", r.lines.warnings},
      {"plots", r.plots}};
}

std::string LiftText(const LiftOutcome& r) {
  if (r.force_mode) return lift_command::ForceText(r);
  std::ostringstream o;
  o << "lift lines (" << r.record.points.size()
    << " points), lift = slope * amplitude + intercept:\n";
  for (const afc::LiftLine& l : r.lines.lines) {
    o << "  " << Fmt(l.frequency_hz) << " Hz: slope " << Fmt(l.slope) << " +- "
      << Fmt(l.slope_std_error, 3) << " mg, intercept " << Fmt(l.intercept) << " +- "
      << Fmt(l.intercept_std_error, 3) << " mg, R^2 " << Fmt(l.r_squared, 5) << ", " << l.points
      << " points\n";
  }
  o << "target " << Fmt(r.target_mg) << " mg per wing (" << Fmt(r.target_mg * r.wings) << " mg on "
    << r.wings << " wings), "
    << (std::isfinite(r.u_limit) ? "|u| <= " + Fmt(r.u_limit) : std::string("no input limit"))
    << ":\n";
  for (const afc::LiftFeasibility& fe : r.plan.feasibility) {
    o << "  " << Fmt(fe.frequency_hz) << " Hz: |P| " << Fmt(fe.plant_gain, 5)
      << ", largest amplitude " << Fmt(fe.max_amplitude, 5) << " (lift " << Fmt(fe.max_lift_mg, 4)
      << " mg), ";
    if (fe.feasible) {
      o << "amplitude " << Fmt(fe.amplitude_for_target, 5) << ", RMS of u " << Fmt(*fe.rms_u, 4)
        << "\n";
    } else {
      o << "infeasible\n";
    }
  }
  o << "recommended: " << Fmt(*r.plan.recommended_hz) << " Hz";
  if (r.plan.runner_up_hz) o << " (runner-up " << Fmt(*r.plan.runner_up_hz) << " Hz)";
  o << "\n";
  for (const std::string& p : r.plots) o << "wrote " << p << "\n";
  return o.str();
}

}  // namespace flapkit
