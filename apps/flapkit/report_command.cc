// flapkit report --data DATA.csv [--validate VAL.csv] --order 48 --reduce 12,4
//                --reference-hz F --harmonics n --out DIR [--force] [--quiet] ...
//
// The whole pipeline (identify, reduce, bode, tune, analyze, simulate; lift and fly with --lift)
// run in this process through the commands' typed runs, and one self-contained HTML page,
// DIR/index.html, with the summary tables and every plot embedded (data: URIs, no network), the
// models, the controller and the plots as files beside it. Everything is written to a temporary
// folder next to DIR and renamed into place at the end, so a failure leaves nothing behind.
// The flags and the rendering; the run is report_pipeline.cc, the page report_html.cc
// (flapkit/report.h).
#include <iostream>
#include <memory>
#include <string>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/margins_report.h"
#include "flapkit/report.h"
#include "flapkit/run_support.h"

namespace flapkit {

nlohmann::json ReportJson(const ReportOutcome& o) {
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& [name, s] : o.stage_seconds) stages[name] = s;
  const sysid::Margins& m = o.analysis.analysis.margins;
  return {
      {"out", o.out},
      {"index", o.index},
      {"fit_percent", FiniteOrNull(o.identify.report.fit())},
      {"rms_error", FiniteOrNull(o.simulation.result.rms_error)},
      {"rms_error_without_control", FiniteOrNull(o.simulation.result.rms_error_without_control)},
      {"gain_margin_db", OptionalNumber(m.gain_margin_db)},
      {"phase_margin_deg", OptionalNumber(m.phase_margin_deg)},
      {"stage_seconds", stages},
      {"seconds", o.seconds}};
}

std::string ReportText(const ReportOutcome& o) {
  return "wrote " + o.index + " (" + Fmt(o.seconds, 3) + " s)\n";
}

namespace report_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<ReportOptions>* flags) {
  ReportOptions* f = &flags->options;
  sub->add_option("--data", f->data, "Identification record (CSV)");
  sub->add_option("--validate", f->validate, "Validation record (CSV): fit percent");
  sub->add_option("--order", f->order, "Order of the identified model (default 48)");
  sub->add_option("--reduce", f->reduce, "Reduced orders, comma-separated (default 12,4)");
  sub->add_option("--band", f->band, "LO:HI in Hz: band-weighted reduction (see reduce --band)");
  sub->add_option("--reference-hz", f->reference_hz, "Drive frequency f_r, Hz");
  sub->add_option("--harmonics", f->harmonics, "Harmonics 1..n to tune");
  sub->add_option("--min-gm-db", f->min_gm_db, "Passed to tune (default 6)");
  sub->add_option("--min-pm-deg", f->min_pm_deg, "Passed to tune (default 45)");
  sub->add_option("--min-modulus-margin", f->min_modulus_margin, "Passed to tune (default none)");
  sub->add_option("--max-notch-db", f->max_notch_db, "Passed to tune (default -3; none)");
  AddNotchBandFlags(sub, &f->notch_half_width_hz,
                    "Passed to tune: notch half-width, Hz (default f_r / 210)");
  sub->add_option("--max-pole-radius", f->max_pole_radius, "Passed to tune (default 1 - 1e-6)");
  sub->add_option("--seconds", f->seconds, "Simulated time, s (default 2)");
  sub->add_option("--lift", f->lift,
                  "Lift record (frequency_hz,amplitude,lift_mg): adds lift "
                  "and fly");
  sub->add_option("--mass-mg", f->mass_mg, "Robot mass for fly, mg (with --lift)");
  sub->add_option("--lift-plant", f->lift_plant,
                  "Plant of the lift record (default: the identified model)");
  sub->add_option("--u-limit", f->u_limit, "Input limit for lift and fly (default 1)");
  sub->add_option("--out", f->out, "Report folder (created; DIR/index.html)");
  sub->add_flag("--force", f->force, "Replace an existing non-empty --out folder");
  sub->add_flag("--quiet", f->quiet, "No progress lines on stderr");
  AddJsonFlag(sub, flags, "Print a summary as one JSON object");
}

const bool kRegistered = RegisterRendered<&Flags, &RunReport, &ReportJson, &ReportText>(
    100, "report",
    "The whole pipeline (identify, reduce, bode, tune, analyze, simulate) and one HTML report "
    "with the tables and plots");

}  // namespace
}  // namespace report_command
}  // namespace flapkit
