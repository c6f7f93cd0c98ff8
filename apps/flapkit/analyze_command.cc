// flapkit analyze --plant MODEL.json --afc CONFIG.json [--model MODEL_HAT.json] [--band-hz B]
//                 [--csv-prefix PREFIX] [--loop-out L.json] [-o CONFIG_OUT.json] [--json]
// (--notch-half-width-hz B is --band-hz's clearer name; without either, the band the config
// was tuned with, predicted.tuned.band_hz, else the default f_r / 210.)
//
// The LTI-equivalent analysis of an AFC/HRS design (Section IV-B of [PerezArancibia2011]):
// Q(z), L(z) = -P Q, S_e = 1/(1 + L), margins, notch depths, time constants. docs/analysis.md.
// The flags and the rendering; the options, the typed run (analyze_run.cc): flapkit/analyze.h.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/analyze.h"
#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/margins_report.h"

namespace flapkit {
namespace analyze_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<AnalyzeOptions>* flags) {
  AnalyzeOptions& o = flags->options;
  sub->add_option("--plant", o.plant, "Plant P (flapkit.statespace/1 JSON)")->required();
  sub->add_option("--afc", o.afc, "Controller (flapkit.afc/1 JSON)")->required();
  sub->add_option("--model", o.model,
                  "Model P_hat that drives the law (scheme model-based, Fig. 6)");
  sub->add_option("--max-harmonics", o.max_harmonics,
                  "Refuse controllers with more harmonics (default 100; the analysis is cubic "
                  "in their number)");
  AddNotchBandFlags(sub, &o.band_hz,
                    "Half-width B of the notch band |f - i f_r| <= B, Hz (default: the config's "
                    "tuned band, predicted.tuned.band_hz, else f_r / 210, 0.5 Hz at 105 Hz)");
  sub->add_option("--csv-prefix", o.csv_prefix,
                  "Write PREFIXq.csv, PREFIXse.csv, PREFIXl.csv: Q, S_e, L on a grid "
                  "(columns hz,magnitude_db,phase_deg,re,im)");
  sub->add_option("--points", o.points,
                  "Points of the CSV's logarithmic grid (default 4000; +-5 Hz around each "
                  "harmonic are added at 0.01 Hz)");
  sub->add_option("--loop-out", o.loop_out,
                  "Write the loop gain L = -P Q as flapkit.statespace/1 (for flapkit margins)");
  sub->add_option("-o,--out", o.output,
                  "Write the controller with \"predicted\" filled in (flapkit.afc/1)");
  sub->add_option("--plot-prefix", o.plot_prefix,
                  "Draw PREFIXsensitivity.svg (|S_e| and |Q|, Figs. 12 and 14) and PREFIXloop.svg "
                  "(L with the margins marked, Figs. 13 and 15)");
  sub->add_option("--plot-format", o.plot_format, "svg (default) or png");
  AddJsonFlag(sub, flags);
}

const bool kRegistered = RegisterRendered<&Flags, &RunAnalyze, &AnalyzeJson, &AnalyzeText>(
    50, "analyze",
    "LTI-equivalent analysis of an AFC/HRS design on a plant: Q(z), S_e(z), L(z) (eqs. 22-25), "
    "margins, notch depths and time constants");

std::string TauText(double tau) {
  if (!std::isfinite(tau)) return "infinite";
  if (tau < 0) return "grows, e-fold " + Fmt(-tau, 4) + " s";
  return Fmt(tau, 4) + " s";
}

}  // namespace
}  // namespace analyze_command

nlohmann::json AnalyzeJson(const AnalyzeOutcome& out) {
  const afc::Analysis& a = out.analysis;
  const afc::AfcConfig& config = out.config;
  nlohmann::json j = MarginsJson(a.margins, a.loop);
  nlohmann::json depth = nlohmann::json::array(), tau = nlohmann::json::array(),
                 hs = nlohmann::json::array();
  for (size_t i = 0; i < a.harmonics.size(); ++i) {
    const afc::HarmonicAnalysis& h = a.harmonics[i];
    const afc::Harmonic& c = config.harmonics[i];
    const nlohmann::json t =
        std::isfinite(h.time_constant_s) ? nlohmann::json(h.time_constant_s) : nullptr;
    depth.push_back(h.notch_depth_db);
    tau.push_back(t);
    hs.push_back({{"index", h.index},
                  {"hz", h.hz},
                  {"gamma", c.gamma},
                  {"phi_rad", c.phi_rad},
                  {"plant_gain_db", 20 * std::log10(std::abs(h.plant))},
                  {"plant_phase_deg", std::arg(h.plant) * 180 / M_PI},
                  {"notch_depth_db", h.notch_depth_db},
                  {"notch_worst_hz", h.notch_worst_hz},
                  {"time_constant_s", t},
                  {"pole_radius", h.pole_radius},
                  {"pole_hz", std::arg(h.nearest_pole) * config.sample_rate_hz / (2 * M_PI)}});
  }
  j["notch_depth_db"] = depth;
  j["time_constant_s"] = tau;
  j["harmonics"] = hs;
  j["band_hz"] = out.band_hz;
  j["band_source"] = out.band_source;
  j["peak_sensitivity_db"] = a.peak_sensitivity_db;
  j["peak_sensitivity_hz"] = a.peak_sensitivity_hz;
  j["scheme"] = afc::ToString(config.scheme);
  j["samples_per_cycle"] = config.samples_per_cycle;
  j["reference_hz"] = config.reference_hz();
  j["plant"] = out.plant_path;
  j["plant_order"] = out.plant_order;
  j["model"] = out.model_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(out.model_path);
  j["warnings"] = a.warnings;
  j["outputs"] = out.outputs;
  j["plots"] = out.plots;
  j["analysis_seconds"] = a.seconds;
  j["seconds"] = out.seconds;
  return j;
}

std::string AnalyzeText(const AnalyzeOutcome& out) {
  using analyze_command::TauText;
  const afc::Analysis& a = out.analysis;
  const afc::AfcConfig& config = out.config;
  std::ostringstream o;
  o << "design: " << out.afc_path << ", scheme " << afc::ToString(config.scheme)
    << ", N = " << Fmt(config.samples_per_cycle, 10) << " (f_r = " << Fmt(config.reference_hz(), 10)
    << " Hz), " << config.harmonics.size() << " harmonic(s)\n";
  o << "plant:  " << out.plant_path << ", " << out.plant_order << " states";
  if (!out.model_path.empty()) {
    o << "; law driven by the model " << out.model_path << " (" << out.model_order << " states)";
  }
  o << "\n";
  o << MarginsText(a.margins, a.loop, "loop L = -P Q");
  o << "peak |S_e|: " << Fmt(a.peak_sensitivity_db, 6) << " dB at " << Fmt(a.peak_sensitivity_hz, 8)
    << " Hz\n";
  o << "per harmonic (notch: largest |S_e| within +-" << Fmt(out.band_hz) << " Hz, "
    << (out.band_source == "flag"    ? std::string("as given")
        : out.band_source == "tuned" ? "the band " + out.afc_path + " was tuned with"
                                     : std::string("the default f_r / 210"))
    << "):\n";
  char buf[256];
  for (size_t i = 0; i < a.harmonics.size(); ++i) {
    const afc::HarmonicAnalysis& h = a.harmonics[i];
    const afc::Harmonic& c = config.harmonics[i];
    std::snprintf(buf, sizeof buf,
                  "  i=%-2d %9.4f Hz  gamma %-11.4g phi %7.4f rad  |P| %7.2f dB  notch %8.2f dB"
                  "  pole radius %.8f  tau %s\n",
                  h.index, h.hz, c.gamma, c.phi_rad, 20 * std::log10(std::abs(h.plant)),
                  h.notch_depth_db, h.pole_radius, TauText(h.time_constant_s).c_str());
    o << buf;
  }
  for (const std::string& n : out.outputs) o << "wrote " << n << "\n";
  for (const std::string& n : out.plots) o << "wrote " << n << "\n";
  return o.str();
}

}  // namespace flapkit
