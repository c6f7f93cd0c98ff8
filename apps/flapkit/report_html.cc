// The page of `flapkit report` (flapkit/report.h, ReportHtml): one self-contained HTML file with
// the summary tables of the stages' Outcomes and every plot embedded (data: URIs, no network).
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/margins_report.h"
#include "flapkit/report.h"
#include "flapkit/report_html_elements.h"

namespace flapkit {
namespace report_html {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using namespace report_html_elements;  // HtmlEscape, Text, Num, YesNo, Row, Figure, PageStart

// The margins table's cells of one analysis.
std::vector<std::string> MarginsCells(const std::string& name, const AnalyzeOutcome& a) {
  const sysid::Margins& m = a.analysis.margins;
  return {name,
          YesNo(m.closed_loop_stable),
          Num(m.max_pole_radius, 8),
          Num(m.gain_margin_db, 4),
          Num(m.gain_margin_hz, 5),
          Num(m.phase_margin_deg, 4),
          Num(m.phase_margin_hz, 5),
          Num(m.modulus_margin, 4),
          Num(a.analysis.peak_sensitivity_db, 4)};
}

std::string Head(const ReportOptions& f) {
  std::ostringstream h;
  h << PageStart("flapkit report: " + fs::path(f.data).filename().string())
    << "<body>\n<h1>flapkit report</h1>\n";
  h << "<p>Identification record <code>" << HtmlEscape(f.data) << "</code>"
    << (f.validate.empty() ? std::string()
                           : ", validation record <code>" + HtmlEscape(f.validate) + "</code>")
    << "; f<sub>r</sub> = " << Fmt(f.reference_hz, 8) << " Hz, " << f.harmonics
    << " harmonic(s). flapkit " << kVersion << ". The models, the controller and the plots are "
    << "files beside this page.</p>\n";
  return h.str();
}

// 1. The identified model: its order, fit and poles (identify).
std::string IdentifiedModel(const IdentifyOutcome& id) {
  std::ostringstream h;
  h << "<h2>1. Identified model</h2>\n<table>\n"
    << Row({"order", "method", "samples", "fit (%)", "fit on", "stable", "largest pole radius",
            "poles reflected"},
           true)
    << Row({Num(id.order), Text(id.method), Num(static_cast<double>(id.samples), 8),
            Num(id.report.fit(), 5), id.validate.empty() ? "identification" : "validation",
            YesNo(id.stable), Num(id.max_pole_radius, 8), Num(id.reflected_poles)})
    << "</table>\n";
  if (!id.identify_warnings.empty()) {
    h << "<p class=\"note\">";
    for (const std::string& w : id.identify_warnings) h << "Warning: " << Text(w) << "<br>";
    h << "</p>\n";
  }
  return h.str();
}

// 2. The reduced models (reduce, bode): error bounds, DC gains, peaks, the Hankel singular values.
std::string ReducedModels(const ReportOutcome& o, const std::string& folder) {
  const std::string order = std::to_string(o.options.order);
  std::ostringstream h;
  h << "<h2>2. Reduced models</h2>\n<table>\n"
    << Row({"order", "error bound ||G - G<sub>r</sub>||<sub>&infin;</sub>", "largest pole radius",
            "DC gain", "peak (dB)", "peak (Hz)"},
           true);
  const sysid::BodeSummary& full = o.bode.summary;
  h << Row({order + " (identified)", "&ndash;", Num(o.identify.max_pole_radius, 8),
            Num(full.dc_gain, 6), Num(full.peak_db, 5), Num(full.peak_hz, 6)});
  for (size_t k = 0; k < o.orders.size(); ++k) {
    const ReduceOutcome& r = o.reductions[k];
    const sysid::BodeSummary& s = o.bodes[k].summary;
    // Band-weighted truncation has no error bound (reduce --json: null).
    h << Row({std::to_string(o.orders[k]), r.band_hz ? "&ndash;" : Num(r.dense.error_bound, 4),
              Num(r.dense.model.MaxPoleRadius(), 8), Num(s.dc_gain, 6), Num(s.peak_db, 5),
              Num(s.peak_hz, 6)});
  }
  h << "</table>\n<p>Hankel singular values of the " << order << "th-order model (first 12"
    << (o.options.band.empty() ? "" : ", band-weighted") << "):</p>\n"
    << "<table>\n";
  const Eigen::VectorXd& hsv = o.reductions.front().dense.hankel_singular_values;
  std::vector<std::string> head = {"i"}, vals = {"&sigma;<sub>i</sub>"};
  for (Eigen::Index i = 0; i < hsv.size() && i < 12; ++i) {
    head.push_back(std::to_string(i + 1));
    vals.push_back(Num(hsv(i), 3));
  }
  h << Row(head, true) << Row(vals) << "</table>\n";
  h << Figure(folder, "bode.svg", "Bode plot of the identified and reduced models (Fig. 4)");
  for (int r : o.orders) {
    h << Figure(folder, "hsv_" + std::to_string(r) + ".svg",
                "Hankel singular values with the cut at order " + std::to_string(r));
  }
  return h.str();
}

// 3. The tuned controller (tune, analyze): the harmonics and the margins on every model.
std::string TunedController(const ReportOutcome& o, const std::string& folder) {
  const AnalyzeOutcome& analysis = o.analysis;
  std::ostringstream h;
  h << "<h2>3. Tuned controller</h2>\n";
  h << "<p>Scheme " << Text(afc::ToString(analysis.config.scheme))
    << ", N = " << Num(analysis.config.samples_per_cycle, 8)
    << ". Controller: <a href=\"controller.json\">controller.json</a> (flapkit.afc/1, with the "
       "predicted values in <a href=\"controller_analyzed.json\">controller_analyzed.json</a>), "
       "C99 header for the target: <a href=\"afc_controller.h\">afc_controller.h</a>.</p>\n";
  h << "<table>\n"
    << Row({"harmonic", "frequency (Hz)", "&gamma;<sub>i</sub>", "&phi;<sub>i</sub> (rad)",
            "notch depth (dB)", "time constant (s)"},
           true);
  for (size_t i = 0; i < analysis.analysis.harmonics.size(); ++i) {
    const afc::HarmonicAnalysis& hm = analysis.analysis.harmonics[i];
    const afc::Harmonic& c = analysis.config.harmonics[i];
    h << Row({Num(hm.index), Num(hm.hz, 6), Num(c.gamma, 5), Num(c.phi_rad, 5),
              Num(hm.notch_depth_db, 4), Num(hm.time_constant_s, 4)});
  }
  h << "</table>\n<table>\n"
    << Row({"plant", "closed loop stable", "largest pole radius", "gain margin (dB)", "at (Hz)",
            "phase margin (deg)", "at (Hz)", "modulus margin", "peak |S_e| (dB)"},
           true);
  h << Row(MarginsCells(std::to_string(o.options.order) + "th order (tuned on)", analysis));
  for (size_t k = 0; k < o.orders.size(); ++k) {
    h << Row(MarginsCells(std::to_string(o.orders[k]) + "th order", o.analyses_reduced[k]));
  }
  h << "</table>\n";
  h << Figure(folder, "analyze_sensitivity.svg",
              "|S_e| and |Q| of the tuned design (Figs. 12, 14)");
  h << Figure(folder, "analyze_loop.svg", "Loop gain L = -PQ with the margins (Figs. 13, 15)");
  return h.str();
}

// 4. The simulations, Table I style (simulate): open loop, the tuned scheme, model-based.
std::string Simulation(const ReportOutcome& o, const std::string& folder) {
  const SimulateOutcome& sim = o.simulation;
  std::ostringstream h;
  h << "<h2>4. Simulation</h2>\n<p>" << Fmt(o.options.seconds, 6)
    << " s at the record's sample rate on "
    << "the identified model, A<sub>r</sub> = 1; RMS of e<sub>y</sub> = y - y<sub>d</sub> over "
    << "the steady window (as in Table I).</p>\n<table>\n"
    << Row({"scheme", "RMS of e<sub>y</sub>", "RMS of u", "max |u|"}, true)
    << Row({"open loop, u = y<sub>d</sub> (case 1)", Num(sim.result.rms_error_without_control, 5),
            "&ndash;", "&ndash;"})
    << Row({"tuned " + Text(afc::ToString(sim.config.scheme)) + " (cases 2, 3)",
            Num(sim.result.rms_error, 5), Num(sim.result.rms_u, 5), Num(sim.result.max_abs_u, 5)});
  for (size_t k = 0; k < o.orders.size(); ++k) {
    const afc::SimulationResult& s = o.simulations_model_based[k].result;
    h << Row({"model-based, P&#770; = " + std::to_string(o.orders[k]) + "th order (case 4)",
              Num(s.rms_error, 5), Num(s.rms_u, 5), Num(s.max_abs_u, 5)});
  }
  h << "</table>\n";
  const char* captions[] = {"y_d and y over time", "alpha_i and beta_i (Fig. 20)",
                            "PSD of y with and without the controller (Figs. 7-10)"};
  size_t k = 0;
  for (const std::string& pth : sim.plots) {
    const std::string name = fs::path(pth).filename().string();
    h << Figure(folder, name, k < 3 ? captions[k] : name);
    ++k;
  }
  return h.str();
}

// 5. Lift and flight (lift, fly), with --lift.
std::string LiftAndFlight(const ReportOutcome& o, const std::string& folder) {
  // The recommended frequency is always set (an infeasible target fails the stage).
  const double hz = *o.lift->plan.recommended_hz;
  std::ostringstream h;
  h << "<h2>5. Lift and flight</h2>\n<p>Lift record <code>" << HtmlEscape(o.options.lift)
    << "</code>; recommended drive frequency " << (std::isfinite(hz) ? Fmt(hz, 5) : "inf")
    << " Hz.</p>\n";
  h << Figure(folder, "lift.svg", "Average lift against amplitude per frequency (Fig. 17)");
  h << Figure(folder, "fly.svg", "Simulated flight (Figs. 21-22)");
  return h.str();
}

std::string Timing(const ReportOutcome& o) {
  std::ostringstream h;
  h << "<h2>Timing</h2>\n<table>\n" << Row({"stage", "seconds"}, true);
  for (const auto& [name, s] : o.stage_seconds) h << Row({HtmlEscape(name), Fmt(s, 3)});
  h << "</table>\n<p class=\"note\">Generated by <code>flapkit report</code>. The sample record in "
       "data/ is synthetic (data/PROVENANCE.md), not measured.</p>\n</body></html>\n";
  return h.str();
}

}  // namespace
}  // namespace report_html

std::string ReportHtml(const ReportOutcome& o, const std::string& folder) {
  using namespace report_html;
  std::string page = Head(o.options) + IdentifiedModel(o.identify) + ReducedModels(o, folder) +
                     TunedController(o, folder) + Simulation(o, folder);
  if (o.lift) page += LiftAndFlight(o, folder);
  return page + Timing(o);
}

}  // namespace flapkit
