// The run of `flapkit analyze` (flapkit/analyze.h): options checked, the plant, the design and
// the model read, afc::Analyze, and the CSV, loop, config and plot outputs written.
#include <cmath>
#include <complex>
#include <filesystem>
#include <optional>

#include "afc/lti_equivalent.h"
#include "flapkit/analyze.h"
#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/run_support.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/mat_file.h"

namespace flapkit {
namespace analyze_run {  // one per file, like the command files (unity batches)
namespace {

// `hz,magnitude_db,phase_deg,re,im` (the bode columns), phase unwrapped along the grid.
std::string ResponseCsv(const std::vector<double>& hz, const std::vector<std::complex<double>>& g) {
  std::string s = "hz,magnitude_db,phase_deg,re,im\n";
  double prev = 0.0;
  for (size_t k = 0; k < hz.size(); ++k) {
    double ph = std::arg(g[k]) * 180.0 / M_PI;
    if (k > 0) ph += 360.0 * std::round((prev - ph) / 360.0);
    prev = ph;
    s += Shortest(hz[k]) + "," + Shortest(20.0 * std::log10(std::abs(g[k]))) + "," + Shortest(ph) +
         "," + Shortest(g[k].real()) + "," + Shortest(g[k].imag()) + "\n";
  }
  return s;
}

struct Inputs {
  sysid::StateSpace plant;
  afc::AfcConfig config;
  std::optional<sysid::StateSpace> model;
};

// The plant, the design and the model, with the checks between them (scheme, sample rates).
Inputs ReadInputs(const AnalyzeOptions& f, std::vector<std::string>* warnings) {
  Inputs in;
  in.plant = sysid::ReadStateSpace(f.plant);
  in.config = afc::ReadAfcConfig(f.afc);
  if (!f.model.empty()) in.model = sysid::ReadStateSpace(f.model);
  const afc::AfcConfig& config = in.config;
  if (in.model && config.scheme != afc::Scheme::kModelBased) {
    throw UsageError("--model is for the model-based scheme (Fig. 6), but " + f.afc +
                     " has \"scheme\": \"" + afc::ToString(config.scheme) + "\"");
  }
  if (!in.model && config.scheme == afc::Scheme::kModelBased) {
    warnings->push_back(f.afc +
                        " is model-based (Fig. 6) but no --model is given: analyzing "
                        "the nominal case P_hat = P, which equals the plain AFC loop");
  }
  auto check_rate = [&](const sysid::StateSpace& m, const std::string& path) {
    if (!sysid::SameSampleRate(m.sample_rate_hz, config.sample_rate_hz)) {
      throw UsageError(path + ": sampled at " + Shortest(m.sample_rate_hz) + " Hz, but " + f.afc +
                       " runs at " + Shortest(config.sample_rate_hz) +
                       " Hz (use a model identified at the controller's rate)");
    }
  };
  check_rate(in.plant, f.plant);
  if (in.model) check_rate(*in.model, f.model);
  return in;
}

// The notch half-width: the flag; else the band the config was tuned with (tune writes it to
// predicted.tuned.band_hz), so that analyze reports the notches tune reported; else the
// default, which scales with f_r.
void ChooseBand(const AnalyzeOptions& f, const afc::AfcConfig& config, double* band_hz,
                std::string* source) {
  const nlohmann::json& predicted = config.predicted;  // tune's band: predicted.tuned.band_hz
  const nlohmann::json band =
      predicted.is_object() && predicted.contains("tuned") && predicted["tuned"].is_object()
          ? predicted["tuned"].value("band_hz", nlohmann::json())
          : nlohmann::json();
  if (f.band_hz) {
    *band_hz = *f.band_hz;
    *source = "flag";
  } else if (band.is_number() && band.get<double>() > 0 && std::isfinite(band.get<double>())) {
    *band_hz = band.get<double>();
    *source = "tuned";
  } else {
    *band_hz = afc::DefaultBandHz(config.reference_hz());
    *source = "default";
  }
}

// Q, S_e and L on the CSV grid (S_e of the model-based scheme with the model's mismatch).
void AddResponseFiles(const Inputs& in, int points, const std::vector<std::string>& names,
                      std::vector<std::pair<std::string, std::string>>* files) {
  const afc::AfcConfig& config = in.config;
  // The CSV grid: logarithmic from f_s * 1e-4 to Nyquist, plus +-5 Hz around every harmonic
  // with 0.01 Hz spacing (so the notches show), never at a harmonic (Q and L are infinite there).
  const std::vector<double> hz = HarmonicGrid(config, config.sample_rate_hz * 1e-4, points);
  const sysid::FrequencyEvaluator p(in.plant);
  std::optional<sysid::FrequencyEvaluator> pm;
  if (in.model) pm.emplace(*in.model);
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
  files->emplace_back(names[0], ResponseCsv(hz, q));
  files->emplace_back(names[1], ResponseCsv(hz, se));
  files->emplace_back(names[2], ResponseCsv(hz, l));
}

// --loop-out (JSON among `files`, MAT into `*loop_mat`) and -o (the config with the new
// predictions; what the design was tuned for stays).
void AddModelFiles(const AnalyzeOptions& f, const Inputs& in, const afc::Analysis& a,
                   std::vector<std::pair<std::string, std::string>>* files,
                   std::optional<sysid::StateSpace>* loop_mat) {
  if (!f.loop_out.empty()) {
    sysid::StateSpace loop = a.loop;
    loop.provenance["plant"] = in.model ? f.model : f.plant;
    loop.provenance["afc"] = f.afc;
    if (sysid::IsMatPath(f.loop_out)) {
      *loop_mat = loop;  // written with the other files
    } else {
      files->emplace_back(f.loop_out, sysid::DumpJson(sysid::ToJson(loop)));
    }
  }
  if (!f.output.empty()) {
    afc::AfcConfig config = in.config;
    const nlohmann::json tuned = config.predicted.is_object() && config.predicted.contains("tuned")
                                     ? config.predicted["tuned"]
                                     : nlohmann::json();
    config.predicted = afc::PredictedJson(a);
    if (!tuned.is_null()) config.predicted["tuned"] = tuned;
    files->emplace_back(f.output, sysid::DumpJson(afc::ToJson(config)));
  }
}

}  // namespace
}  // namespace analyze_run

std::vector<std::string> AnalyzeOptions::CsvPaths() const {
  if (csv_prefix.empty()) return {};
  return {csv_prefix + "q.csv", csv_prefix + "se.csv", csv_prefix + "l.csv"};
}

std::vector<std::string> AnalyzeOptions::PlotPaths() const {
  if (plot_prefix.empty()) return {};
  const std::string ext = PlotExtension(plot_format, "--plot-format");
  return {plot_prefix + "sensitivity" + ext, plot_prefix + "loop" + ext};
}

void AnalyzeOptions::Validate() const {
  if (band_hz && (!(*band_hz > 0) || !std::isfinite(*band_hz))) {
    throw UsageError("--band-hz is " + Shortest(*band_hz) +
                     ": give a positive notch half-width in Hz (--notch-half-width-hz)");
  }
  if (max_harmonics < 1) {
    throw UsageError("--max-harmonics is " + std::to_string(max_harmonics) + ": give 1 or more");
  }
  if (points < 16 || points > 1000000) {
    throw UsageError("--points is " + std::to_string(points) + ": give 16 to 1000000");
  }
  const std::vector<std::string> csv_names = CsvPaths();
  for (const std::string& n : csv_names) CheckWritable(n, "--csv-prefix");
  if (!loop_out.empty()) CheckWritable(loop_out, "--loop-out");
  const std::vector<std::string> plot_names = PlotPaths();
  for (const std::string& n : plot_names) CheckPlotPath(n, "--plot-prefix");
  if (!output.empty()) CheckWritable(output, "-o");
  std::vector<std::string> outs = csv_names;
  outs.insert(outs.end(), plot_names.begin(), plot_names.end());
  if (!loop_out.empty()) outs.push_back(loop_out);
  if (!output.empty()) outs.push_back(output);
  CheckDistinct(outs, "--csv-prefix, --loop-out, -o");
  std::vector<std::pair<std::string, std::string>> named;
  for (const std::string& n : csv_names) named.emplace_back("--csv-prefix", n);
  for (const std::string& n : plot_names) named.emplace_back("--plot-prefix", n);
  named.emplace_back("--loop-out", loop_out);
  named.emplace_back("-o", output);
  CheckOutputs({plant, afc, model}, named);
}

AnalyzeOutcome RunAnalyze(const AnalyzeOptions& f) {
  const Stopwatch clock;
  f.Validate();
  AnalyzeOutcome out;
  WarningsOnError warn_on_error(&out.warnings);
  const analyze_run::Inputs in = analyze_run::ReadInputs(f, &out.warnings);
  out.plant_path = f.plant;
  out.afc_path = f.afc;
  out.model_path = f.model;
  out.plant_order = in.plant.order();
  out.model_order = in.model ? in.model->order() : 0;
  out.config = in.config;
  afc::AnalyzeOptions options;
  options.max_harmonics = f.max_harmonics;
  analyze_run::ChooseBand(f, in.config, &options.band_hz, &out.band_source);
  out.band_hz = options.band_hz;
  out.analysis = afc::Analyze(in.plant, in.config, options, in.model ? &*in.model : nullptr);
  const afc::Analysis& a = out.analysis;
  out.warnings.insert(out.warnings.end(), a.summary.warnings.begin(), a.summary.warnings.end());
  // The summary fails when the margins do; the message keeps the margins' own status name.
  if (!a.summary.ok()) {
    throw NumericalError("margins not computed reliably (" +
                         std::string(sysid::ToString(a.margins.status)) +
                         "): " + a.margins.message);
  }

  // Outputs (each atomic; all computed before the first is written).
  std::vector<std::pair<std::string, std::string>> files;
  const std::vector<std::string> csv_names = f.CsvPaths();
  if (!csv_names.empty()) analyze_run::AddResponseFiles(in, f.points, csv_names, &files);
  std::optional<sysid::StateSpace> loop_mat;  // --loop-out L.mat
  analyze_run::AddModelFiles(f, in, a, &files, &loop_mat);
  // The figures are built before anything is written (building evaluates the models).
  const std::vector<std::string> plot_names = f.PlotPaths();
  std::vector<plot::Figure> figures;
  if (!plot_names.empty()) {
    const std::string what = afc::ToString(in.config.scheme) + std::string(" ") +
                             std::filesystem::path(f.afc).filename().string();
    figures.push_back(
        SensitivityFigure(a, in.config, "|S#de#u| and |Q| of " + what, options.band_hz));
    figures.push_back(LoopFigure(a, in.config, "loop gain L = -P Q of " + what));
  }
  WriteOutputs(files, &out.outputs);
  if (loop_mat) {
    try {
      sysid::WriteStateSpaceMat(*loop_mat, f.loop_out);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
    }
  }
  for (size_t k = 0; k < figures.size(); ++k) RenderPlot(figures[k], plot_names[k]);
  out.plots = plot_names;
  out.seconds = clock.Seconds();
  return out;
}

}  // namespace flapkit
