// flapkit analyze --plant MODEL.json --afc CONFIG.json [--model MODEL_HAT.json] [--band-hz B]
//                 [--csv-prefix PREFIX] [--loop-out L.json] [-o CONFIG_OUT.json] [--json]
// (--notch-half-width-hz B is --band-hz's clearer name; without either, the band the config
// was tuned with, predicted.tuned.band_hz, else the default f_r / 210.)
//
// The LTI-equivalent analysis of an AFC/HRS design (Section IV-B of [PerezArancibia2011]):
// Q(z), L(z) = -P Q, S_e = 1/(1 + L), margins, notch depths, time constants. docs/analysis.md.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "afc/analyze.h"
#include "afc/lti_equivalent.h"
#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/margins_report.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/mat_file.h"

namespace flapkit {
namespace analyze_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct AnalyzeFlags {
  std::string plant, afc, model, csv_prefix, loop_out, output;
  std::string plot_prefix, plot_format = "svg";  // --plot-prefix P: P + "sensitivity.svg", "loop.svg"
  std::optional<double> band_hz;  // --notch-half-width-hz / --band-hz
  int points = 4000;
  int max_harmonics = 100;
  bool json = false;
};

// The CSV grid: logarithmic from f_s * 1e-4 to Nyquist, plus +-5 Hz around every harmonic with
// 0.01 Hz spacing (so the notches show), never at a harmonic itself (Q and L are infinite
// there).
std::vector<double> CsvGrid(const afc::AfcConfig& c, int points) {
  return HarmonicGrid(c, c.sample_rate_hz * 1e-4, points);
}

// `hz,magnitude_db,phase_deg,re,im` (the bode columns), phase unwrapped along the grid.
std::string ResponseCsv(const std::vector<double>& hz, const std::vector<std::complex<double>>& g) {
  std::string s = "hz,magnitude_db,phase_deg,re,im\n";
  double prev = 0.0;
  for (size_t k = 0; k < hz.size(); ++k) {
    double ph = std::arg(g[k]) * 180.0 / M_PI;
    if (k > 0) ph += 360.0 * std::round((prev - ph) / 360.0);
    prev = ph;
    s += Shortest(hz[k]) + "," + Shortest(20.0 * std::log10(std::abs(g[k]))) + "," +
         Shortest(ph) + "," + Shortest(g[k].real()) + "," + Shortest(g[k].imag()) + "\n";
  }
  return s;
}

std::string TauText(double tau) {
  if (!std::isfinite(tau)) return "infinite";
  if (tau < 0) return "grows, e-fold " + Fmt(-tau, 4) + " s";
  return Fmt(tau, 4) + " s";
}

int RunAnalyze(const AnalyzeFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  if (f.band_hz && (!(*f.band_hz > 0) || !std::isfinite(*f.band_hz))) {
    throw UsageError("--band-hz is " + Shortest(*f.band_hz) +
                     ": give a positive notch half-width in Hz (--notch-half-width-hz)");
  }
  if (f.max_harmonics < 1) {
    throw UsageError("--max-harmonics is " + std::to_string(f.max_harmonics) + ": give 1 or more");
  }
  if (f.points < 16 || f.points > 1000000) {
    throw UsageError("--points is " + std::to_string(f.points) + ": give 16 to 1000000");
  }
  const std::vector<std::string> csv_names =
      f.csv_prefix.empty() ? std::vector<std::string>()
                           : std::vector<std::string>{f.csv_prefix + "q.csv", f.csv_prefix + "se.csv",
                                                      f.csv_prefix + "l.csv"};
  for (const std::string& n : csv_names) CheckWritable(n, "--csv-prefix");
  if (!f.loop_out.empty()) CheckWritable(f.loop_out, "--loop-out");
  std::vector<std::string> plot_names;
  if (!f.plot_prefix.empty()) {
    const std::string ext = PlotExtension(f.plot_format, "--plot-format");
    plot_names = {f.plot_prefix + "sensitivity" + ext, f.plot_prefix + "loop" + ext};
    for (const std::string& n : plot_names) CheckPlotPath(n, "--plot-prefix");
  }
  if (!f.output.empty()) CheckWritable(f.output, "-o");
  {
    std::vector<std::string> outs = csv_names;
    outs.insert(outs.end(), plot_names.begin(), plot_names.end());
    if (!f.loop_out.empty()) outs.push_back(f.loop_out);
    if (!f.output.empty()) outs.push_back(f.output);
    for (size_t a = 0; a < outs.size(); ++a)
      for (size_t b = a + 1; b < outs.size(); ++b)
        if (outs[a] == outs[b]) {
          throw UsageError(outs[a] + " is given for two outputs (--csv-prefix, --loop-out, -o): "
                           "give each its own file");
        }
  }
  {
    std::vector<std::pair<std::string, std::string>> outs;
    for (const std::string& n : csv_names) outs.emplace_back("--csv-prefix", n);
    for (const std::string& n : plot_names) outs.emplace_back("--plot-prefix", n);
    outs.emplace_back("--loop-out", f.loop_out);
    outs.emplace_back("-o", f.output);
    CheckOutputs({f.plant, f.afc, f.model}, outs);
  }

  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  afc::AfcConfig config = afc::ReadAfcConfig(f.afc);
  std::optional<sysid::StateSpace> model;
  if (!f.model.empty()) model = sysid::ReadStateSpace(f.model);
  if (model && config.scheme != afc::Scheme::kModelBased) {
    throw UsageError("--model is for the model-based scheme (Fig. 6), but " + f.afc +
                     " has \"scheme\": \"" + afc::ToString(config.scheme) + "\"");
  }
  if (!model && config.scheme == afc::Scheme::kModelBased) {
    Warn(f.afc + " is model-based (Fig. 6) but no --model is given: analyzing the nominal case "
         "P_hat = P, which equals the plain AFC loop");
  }
  auto check_rate = [&](const sysid::StateSpace& m, const std::string& path) {
    if (!sysid::SameSampleRate(m.sample_rate_hz, config.sample_rate_hz)) {
      throw UsageError(path + ": sampled at " + Shortest(m.sample_rate_hz) + " Hz, but " + f.afc +
                       " runs at " + Shortest(config.sample_rate_hz) +
                       " Hz (use a model identified at the controller's rate)");
    }
  };
  check_rate(plant, f.plant);
  if (model) check_rate(*model, f.model);

  // The notch half-width: the flag; else the band the config was tuned with (tune writes it to
  // predicted.tuned.band_hz), so that analyze reports the notches tune reported; else the
  // default, which scales with f_r.
  afc::AnalyzeOptions options;
  options.max_harmonics = f.max_harmonics;
  std::string band_source;
  const nlohmann::json* tuned_band = nullptr;
  if (config.predicted.is_object() && config.predicted.contains("tuned") &&
      config.predicted["tuned"].is_object() && config.predicted["tuned"].contains("band_hz") &&
      config.predicted["tuned"]["band_hz"].is_number()) {
    tuned_band = &config.predicted["tuned"]["band_hz"];
  }
  if (f.band_hz) {
    options.band_hz = *f.band_hz;
    band_source = "flag";
  } else if (tuned_band && tuned_band->get<double>() > 0 &&
             std::isfinite(tuned_band->get<double>())) {
    options.band_hz = tuned_band->get<double>();
    band_source = "tuned";
  } else {
    options.band_hz = afc::DefaultBandHz(config.reference_hz());
    band_source = "default";
  }
  const afc::Analysis a = afc::Analyze(plant, config, options, model ? &*model : nullptr);
  for (const std::string& w : a.warnings) Warn(w);
  if (a.margins.status != sysid::MarginsStatus::kSuccess) {
    throw NumericalError("margins not computed reliably (" +
                         std::string(sysid::ToString(a.margins.status)) + "): " +
                         a.margins.message);
  }

  // Outputs (each atomic; all computed before the first is written).
  std::vector<std::pair<std::string, std::string>> files;
  if (!csv_names.empty()) {
    const std::vector<double> hz = CsvGrid(config, f.points);
    const sysid::FrequencyEvaluator p(plant);
    std::optional<sysid::FrequencyEvaluator> pm;
    if (model) pm.emplace(*model);
    std::vector<std::complex<double>> q(hz.size()), se(hz.size()), l(hz.size());
    for (size_t k = 0; k < hz.size(); ++k) {
      const std::complex<double> z = std::polar(1.0, 2 * M_PI * hz[k] / config.sample_rate_hz);
      q[k] = afc::EquivalentQAt(config, z);
      const std::complex<double> pz = p.AtZ(z);
      if (pm) {
        const std::complex<double> mz = pm->AtZ(z);
        l[k] = -mz * q[k];
        se[k] = (1.0 - q[k] * (mz - pz)) / (1.0 - q[k] * mz);
      } else {
        l[k] = -pz * q[k];
        se[k] = 1.0 / (1.0 + l[k]);
      }
    }
    files.emplace_back(csv_names[0], ResponseCsv(hz, q));
    files.emplace_back(csv_names[1], ResponseCsv(hz, se));
    files.emplace_back(csv_names[2], ResponseCsv(hz, l));
  }
  std::optional<sysid::StateSpace> loop_mat;  // --loop-out L.mat
  if (!f.loop_out.empty()) {
    sysid::StateSpace loop = a.loop;
    loop.provenance["plant"] = model ? f.model : f.plant;
    loop.provenance["afc"] = f.afc;
    if (sysid::IsMatPath(f.loop_out)) {
      loop_mat = loop;  // written with the other files, below
    } else {
      files.emplace_back(f.loop_out, sysid::DumpJson(sysid::ToJson(loop)));
    }
  }
  if (!f.output.empty()) {
    // The predictions replace the old ones; what the design was tuned for stays.
    const nlohmann::json tuned =
        config.predicted.is_object() && config.predicted.contains("tuned") ? config.predicted["tuned"]
                                                                           : nlohmann::json();
    config.predicted = afc::PredictedJson(a);
    if (!tuned.is_null()) config.predicted["tuned"] = tuned;
    files.emplace_back(f.output, sysid::DumpJson(afc::ToJson(config)));
  }
  // The figures are built before anything is written (building evaluates the models).
  std::vector<plot::Figure> figures;
  if (!plot_names.empty()) {
    const std::string what = afc::ToString(config.scheme) + std::string(" ") +
                             std::filesystem::path(f.afc).filename().string();
    figures.push_back(
        SensitivityFigure(a, config, "|S#de#u| and |Q| of " + what, options.band_hz));
    figures.push_back(LoopFigure(a, config, "loop gain L = -P Q of " + what));
  }
  for (const auto& [name, text] : files) {
    try {
      sysid::WriteFileAtomic(name, text);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  if (loop_mat) {
    try {
      sysid::WriteStateSpaceMat(*loop_mat, f.loop_out);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
    }
  }
  for (size_t k = 0; k < figures.size(); ++k) RenderPlot(figures[k], plot_names[k]);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (f.json) {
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
    j["band_hz"] = options.band_hz;
    j["band_source"] = band_source;
    j["peak_sensitivity_db"] = a.peak_sensitivity_db;
    j["peak_sensitivity_hz"] = a.peak_sensitivity_hz;
    j["scheme"] = afc::ToString(config.scheme);
    j["samples_per_cycle"] = config.samples_per_cycle;
    j["reference_hz"] = config.reference_hz();
    j["plant"] = f.plant;
    j["plant_order"] = plant.order();
    j["model"] = model ? nlohmann::json(f.model) : nullptr;
    j["warnings"] = a.warnings;
    nlohmann::json outs = nlohmann::json::array();
    for (const auto& fl : files) outs.push_back(fl.first);
    j["outputs"] = outs;
    j["plots"] = plot_names;
    j["analysis_seconds"] = a.seconds;
    j["seconds"] = seconds;
    PrintJson(j);
    return 0;
  }
  std::ostringstream o;
  o << "design: " << f.afc << ", scheme " << afc::ToString(config.scheme) << ", N = "
    << Fmt(config.samples_per_cycle, 10) << " (f_r = " << Fmt(config.reference_hz(), 10)
    << " Hz), " << config.harmonics.size() << " harmonic(s)\n";
  o << "plant:  " << f.plant << ", " << plant.order() << " states";
  if (model) o << "; law driven by the model " << f.model << " (" << model->order() << " states)";
  o << "\n";
  o << MarginsText(a.margins, a.loop, "loop L = -P Q");
  o << "peak |S_e|: " << Fmt(a.peak_sensitivity_db, 6) << " dB at " << Fmt(a.peak_sensitivity_hz, 8)
    << " Hz\n";
  o << "per harmonic (notch: largest |S_e| within +-" << Fmt(options.band_hz) << " Hz, "
    << (band_source == "flag"    ? std::string("as given")
        : band_source == "tuned" ? "the band " + f.afc + " was tuned with"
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
  for (const auto& fl : files) o << "wrote " << fl.first << "\n";
  for (const std::string& n : plot_names) o << "wrote " << n << "\n";
  std::cout << o.str();
  return 0;
}

Command AddAnalyzeCommand(CLI::App& root) {
  auto flags = std::make_shared<AnalyzeFlags>();
  CLI::App* sub = root.add_subcommand(
      "analyze",
      "LTI-equivalent analysis of an AFC/HRS design on a plant: Q(z), S_e(z), L(z) "
      "(eqs. 22-25), margins, notch depths and time constants");
  sub->add_option("--plant", flags->plant, "Plant P (flapkit.statespace/1 JSON)")->required();
  sub->add_option("--afc", flags->afc, "Controller (flapkit.afc/1 JSON)")->required();
  sub->add_option("--model", flags->model,
                  "Model P_hat that drives the law (scheme model-based, Fig. 6)");
  sub->add_option("--max-harmonics", flags->max_harmonics,
                  "Refuse controllers with more harmonics (default 100; the analysis is cubic "
                  "in their number)");
  sub->add_option("--notch-half-width-hz", flags->band_hz,
                  "Half-width B of the notch band |f - i f_r| <= B, Hz (default: the config's "
                  "tuned band, predicted.tuned.band_hz, else f_r / 210, 0.5 Hz at 105 Hz)");
  sub->add_option("--band-hz", flags->band_hz, "Alias of --notch-half-width-hz");
  sub->add_option("--csv-prefix", flags->csv_prefix,
                  "Write PREFIXq.csv, PREFIXse.csv, PREFIXl.csv: Q, S_e, L on a grid "
                  "(columns hz,magnitude_db,phase_deg,re,im)");
  sub->add_option("--points", flags->points,
                  "Points of the CSV's logarithmic grid (default 4000; +-5 Hz around each "
                  "harmonic are added at 0.01 Hz)");
  sub->add_option("--loop-out", flags->loop_out,
                  "Write the loop gain L = -P Q as flapkit.statespace/1 (for flapkit margins)");
  sub->add_option("-o,--out", flags->output,
                  "Write the controller with \"predicted\" filled in (flapkit.afc/1)");
  sub->add_option("--plot-prefix", flags->plot_prefix,
                  "Draw PREFIXsensitivity.svg (|S_e| and |Q|, Figs. 12 and 14) and PREFIXloop.svg "
                  "(L with the margins marked, Figs. 13 and 15)");
  sub->add_option("--plot-format", flags->plot_format, "svg (default) or png");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunAnalyze(*flags); }};
}

static const bool kRegistered = RegisterCommand(50, &AddAnalyzeCommand);

}  // namespace
}  // namespace analyze_command
}  // namespace flapkit
