// flapkit identify DATA.csv --order N|MIN:MAX|auto [--method n4sid|moesp|cva|arx] [--horizon I]
//                  [--validate VAL.csv] -o MODEL.json
// The flags and the rendering; the run is identify_run.cc (flapkit/identify.h).
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/identify.h"
#include "flapkit/refine_report.h"
#include "flapkit/run_support.h"

namespace flapkit {
namespace identify_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<IdentifyOptions>* flags) {
  IdentifyOptions& f = flags->options;
  sub->add_option("data", f.data, "Identification record (CSV, or a MAT file: .mat)")->required();
  sub->add_option("--order", f.order,
                  "Model order N, a scan MIN:MAX (one table, the best order written), or 'auto' "
                  "(largest singular-value gap)");
  sub->add_option("--method", f.method, "n4sid, moesp, cva (default) or arx");
  sub->add_option("--projection", f.projection,
                  "auto (default: lq for short records), gram or lq (docs/identification.md)");
  sub->add_option("--horizon", f.horizon,
                  "Block rows i of past and future (default max(N+1, 1.25 N, 30), shorter for short records)");
  sub->add_option("--na", f.na, "ARX: number of poles");
  sub->add_option("--nb", f.nb, "ARX: number of numerator coefficients");
  sub->add_option("--nk", f.nk, "ARX: input delay in samples (default 1)");
  sub->add_option("--validate", f.validate, "Validation record: fit percent and residual tests");
  sub->add_option("-o,--out", f.out,
                  "Write the model here (flapkit.statespace/1 JSON, a MAT file if it ends in .mat)");
  sub->add_option("--input-column", f.csv.input_column,
                  "Input column: name or 1-based index (default u)");
  sub->add_option("--input", f.csv.input_column, "Alias of --input-column");
  sub->add_option("--output-column", f.csv.output_column,
                  "Output column: name or 1-based index (default y)");
  sub->add_option("--output", f.csv.output_column,
                  "Alias of --output-column (the output *column*; the model file is -o/--out)");
  sub->add_option("--time", f.csv.time_column, "Time column: name or 1-based index (default t/time)");
  sub->add_option("--fs", f.fs, "Sample rate in Hz (instead of a time column)");
  sub->add_option("--input-var", f.mat.input_var, "MAT file: the input vector (default u)");
  sub->add_option("--output-var", f.mat.output_var, "MAT file: the output vector (default y)");
  sub->add_option("--time-var", f.mat.time_var, "MAT file: a time vector (default t/time)");
  sub->add_flag("--no-detrend", f.no_detrend, "Keep the means of u and y");
  sub->add_flag("--allow-unstable", f.allow_unstable,
                "Keep poles on or outside the unit circle (the fit is then from the estimated "
                "initial state)");
  sub->add_flag("--normalize-dc", f.normalize_dc,
                "Scale the model to 0 dB DC gain (C and D divided by G(1)), as the paper does");
  sub->add_flag("--refine", f.refine,
                "Refine by the simulation error over A, B, C, D and x0 (Levenberg-Marquardt)");
  sub->add_flag("--noise-model", f.noise_model,
                "With --refine: then estimate a Kalman gain K by one-step prediction errors");
  sub->add_option("--refine-iterations", f.refine_iterations,
                  "With --refine: iterations per stage, 1 to 10000 (default 20)");
  AddJsonFlag(sub, flags);
}

const bool kRegistered = RegisterRendered<&Flags, &RunIdentify, &IdentifyJson, &IdentifyText>(
    10, "identify", "Fit a discrete SISO state-space model to an input/output record (CSV)");

nlohmann::json ScanJson(const std::vector<IdentifyScanRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const IdentifyScanRow& r : rows) {
    nlohmann::json j = {{"order", r.order}};
    if (r.failed) {
      j["error"] = r.message;
    } else {
      j["fit_percent"] = r.fit;
      j["fit_percent_x0"] = r.fit_x0;
      j["mdl"] = r.mdl;
      j["stable"] = r.stable;
      j["reflected_poles"] = r.reflected;
    }
    a.push_back(std::move(j));
  }
  return a;
}

std::string ScanTable(const std::vector<IdentifyScanRow>& rows, int chosen) {
  std::ostringstream o;
  o << "  order    fit %  fit_x0 %          MDL  stable  reflected\n";
  char buf[160];
  for (const IdentifyScanRow& r : rows) {
    if (r.failed) {
      std::snprintf(buf, sizeof buf, "  %5d  failed: %s\n", r.order, r.message.c_str());
    } else {
      std::snprintf(buf, sizeof buf, "  %5d %8.3f  %8.3f %12.2f  %6s  %9d%s\n", r.order, r.fit,
                    r.fit_x0, r.mdl, r.stable ? "yes" : "no", r.reflected,
                    r.order == chosen ? "  <- chosen" : "");
    }
    o << buf;
  }
  return o.str();
}

nlohmann::json TestJson(const sysid::CorrelationTest& t) {
  return {{"lags", t.lags.size()},
          {"bound", t.bound},
          {"false_alarm_rate", t.false_alarm_rate},
          {"outside", t.outside},
          {"max_abs", t.max_abs},
          {"passed", t.passed()},
          {"correlation", t.correlation}};
}

// The method's lines: ARX's orders, or the scan's table, the horizon and the singular values.
std::string MethodText(const IdentifyOutcome& r) {
  std::ostringstream o;
  const bool has_val = !r.validate.empty();
  if (r.arx) {
    o << "method: arx, na " << r.na << ", nb " << r.nb << ", nk " << r.nk << " -> order "
      << r.order << "\n";
    return o.str();
  }
  if (r.scan) {
    const std::string chosen_by =
        has_val ? "the lowest order within " + Fmt(r.fit_tolerance, 2) +
                      " points of the largest fit_percent_x0 on the validation record"
                : "the smallest MDL";
    o << "order scan " << r.scan_min << "-" << r.scan_max << " (" << r.method << ", horizon "
      << r.horizon << ", one projection): fit on "
      << (has_val ? "validation record " + r.validate : "identification data")
      << " from zero state and from the estimated initial state; MDL = N ln(RSS/N) + d ln N "
         "on the identification data, d = 3n + 1 (poles, residues, D, initial state)\n"
      << ScanTable(r.scan_rows, r.order) << "chosen: order " << r.order << ", " << chosen_by
      << "\n";
  }
  o << "method: " << r.method << ", horizon " << r.horizon << ", order " << r.order
    << (r.order_auto ? " (largest singular-value gap)" : "") << ", projections "
    << sysid::ToString(r.projection) << "\n";
  o << "singular values (| marks the order):\n" << MarkedValueTable(r.singular_values, r.order);
  return o.str();
}

// The fit and the residual tests.
std::string FitText(const IdentifyOutcome& r) {
  std::ostringstream o;
  const sysid::ValidationReport& report = r.report;
  o << "fit on " << (!r.validate.empty() ? "validation record " + r.validate : "identification data")
    << ": " << Fmt(report.fit_percent, 5) << " % from zero state, "
    << Fmt(report.fit_percent_x0, 5) << " % from the estimated initial state\n";
  if (r.fit_basis == sysid::FitBasis::kInitialState) {
    o << "  (--allow-unstable: the fit and the residual tests below are from the estimated "
         "initial state; a zero-state simulation of an unstable model means nothing)\n";
  }
  const auto& w = report.whiteness;
  o << "residual whiteness (lags 1-25, band +-" << Fmt(w.bound, 3) << ": "
    << Fmt(100 * w.false_alarm_rate, 2) << "% false alarms over all lags): "
    << (w.passed() ? "white" : "not white") << ", " << w.outside << " of 25 lags outside, max |r| "
    << Fmt(w.max_abs, 3) << "\n";
  const auto& c = report.input_correlation;
  o << "residual-input correlation (lags -25..25, band +-" << Fmt(c.bound, 3) << ": "
    << Fmt(100 * c.false_alarm_rate, 2) << "% false alarms over all lags): "
    << (c.passed() ? "independent" : "correlated") << ", " << c.outside << " of 51 outside, max |r| "
    << Fmt(c.max_abs, 3) << "\n";
  if (!w.passed() && c.passed()) {
    o << "  (coloured residuals uncorrelated with u: the output noise is coloured; the plant "
         "dynamics are captured)\n";
  }
  return o.str();
}

}  // namespace
}  // namespace identify_command

nlohmann::json IdentifyJson(const IdentifyOutcome& r) {
  using identify_command::TestJson;
  const Eigen::VectorXd& sv = r.singular_values;
  nlohmann::json j = {{"order", r.order},
                      {"method", r.method},
                      {"singular_values", std::vector<double>(sv.data(), sv.data() + sv.size())},
                      {"stable", r.stable},
                      {"max_pole_radius", r.max_pole_radius},
                      {"fit_percent", r.report.fit()},
                      {"fit_percent_x0", r.report.fit_percent_x0},
                      {"fit_percent_zero_state", r.report.fit_percent},
                      {"fit_basis", sysid::ToString(r.fit_basis)},
                      {"fit_on", !r.validate.empty() ? "validation" : "identification"},
                      {"samples", r.samples},
                      {"sample_rate_hz", r.sample_rate_hz},
                      {"stabilized", r.stabilized},
                      {"reflected_poles", r.reflected_poles},
                      {"max_pole_radius_before_stabilization", r.max_pole_radius_before},
                      {"residual_whiteness", TestJson(r.report.whiteness)},
                      {"residual_input_correlation", TestJson(r.report.input_correlation)},
                      {"warnings", r.identify_warnings},
                      {"seconds", r.seconds},
                      {"total_seconds", r.total_seconds},
                      {"output", PathOrNull(r.output)}};
  if (!r.arx) {
    j["horizon"] = r.horizon;
    j["projection"] = sysid::ToString(r.projection);
  }
  j["refine"] = r.refine ? RefineJson(*r.refine, r.refine_options) : nlohmann::json(nullptr);
  if (r.scan) {
    j["order_scan"] = identify_command::ScanJson(r.scan_rows);
    j["order_chosen_by"] = !r.validate.empty() ? "fit_percent_x0" : "mdl";
  }
  j["normalized_dc"] = r.normalized_dc;
  if (r.normalized_dc) j["dc_normalization_factor"] = r.dc_normalization_factor;
  return j;
}

std::string IdentifyText(const IdentifyOutcome& r) {
  std::ostringstream o;
  o << "data: " << r.data << ", " << r.samples << " samples at " << Fmt(r.sample_rate_hz)
    << " Hz (u = column " << r.input_index << ", y = column " << r.output_index << ")\n";
  o << identify_command::MethodText(r);
  o << "model: " << (r.stable ? "stable" : "UNSTABLE") << ", largest pole radius "
    << Fmt(r.max_pole_radius, 8)
    << (r.stabilized ? " (after reflecting " + std::to_string(r.reflected_poles) + " pole(s))"
                     : "")
    << "\n";
  if (r.refine) o << RefineText(*r.refine);
  o << identify_command::FitText(r);
  o << "time: " << Fmt(r.seconds, 3) << " s identification, " << Fmt(r.total_seconds, 3)
    << " s in all\n";
  if (r.normalized_dc) {
    o << "normalized to 0 dB DC gain: C and D scaled by " << Fmt(r.dc_normalization_factor, 10)
      << " (DC gain was " << Fmt(r.dc_gain_before, 10)
      << "; the fit above is of the model before scaling)\n";
  }
  if (!r.output.empty()) o << "wrote " << r.output << "\n";
  return o.str();
}

}  // namespace flapkit
