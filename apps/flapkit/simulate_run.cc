// The run of `flapkit simulate` (flapkit/simulate.h): the plant, the design and the model read,
// the flags' overrides applied (simulate_options.cc), the loop simulated (afc/simulate.h) and the
// CSV files and figures written.
#include <algorithm>
#include <cmath>

#include "flapkit/common.h"
#include "flapkit/run_support.h"
#include "flapkit/simulate.h"
#include "sysid/file_io.h"
#include "sysid/state_space.h"

namespace flapkit {
namespace simulate_run {  // one per file, like the command files (unity batches)
namespace {

// The run's length in samples, held to --max-samples before anything is allocated (every
// sample keeps about 110 bytes: the time series, the parameters, the scenario; docs/
// reliability.md, "Numerical limits and judgements"), and the Welch segment: given, or 8192
// samples, halved until the run holds one (a 2 s run at 1 kHz gets 1024: 1 Hz resolution), not
// below 16.
long RequestedSamples(const SimulateOptions& f, const afc::AfcConfig& config, int* psd_segment) {
  const afc::Simulation& sim = config.simulation;
  const double samples = sim.seconds * config.sample_rate_hz;
  if (!(samples <= static_cast<double>(f.max_samples))) {
    throw UsageError("the run is " + Shortest(samples) + " samples (" + Shortest(sim.seconds) +
                     " s at " + Shortest(config.sample_rate_hz) + " Hz), above the limit of " +
                     std::to_string(f.max_samples) +
                     " samples (about 110 bytes each): shorten --seconds or raise --max-samples");
  }
  const long requested = static_cast<long>(std::llround(samples));
  *psd_segment = 8192;
  if (f.psd_segment) {
    *psd_segment = *f.psd_segment;
  } else {
    while (*psd_segment > 16 && *psd_segment > requested) *psd_segment /= 2;
  }
  if (!f.plot_prefix.empty() && requested < *psd_segment) {
    throw UsageError("--plot-prefix: the PSD plot needs one Welch segment (" +
                     std::to_string(*psd_segment) + " samples) but the run has " +
                     std::to_string(requested) + "; lengthen --seconds or lower --psd-segment");
  }
  return requested;
}

// The CSV files' contents, computed before the first is written.
std::vector<std::pair<std::string, std::string>> CsvFiles(const SimulateOptions& f,
                                                          SimulateOutcome* out) {
  const afc::SimulationResult& res = out->result;
  const long K = static_cast<long>(res.t.size());
  if (!f.psd.empty()) {
    if (K < out->psd_segment) {
      throw UsageError("--psd: the run has " + std::to_string(K) +
                       " samples, fewer than one "
                       "segment (" +
                       std::to_string(out->psd_segment) +
                       "); lengthen --seconds or lower --psd-segment");
    }
    out->psd = afc::WelchPsd(res.y, out->config.sample_rate_hz, out->psd_segment);
  }
  std::vector<std::pair<std::string, std::string>> files;
  if (!f.csv.empty()) files.emplace_back(f.csv, afc::TimeSeriesCsv(res));
  if (out->psd) files.emplace_back(f.psd, afc::PsdCsv(*out->psd));
  if (!f.params_csv.empty()) {
    if (f.lti) throw UsageError("--params-csv: the LTI loop has no alpha, beta (drop --lti)");
    files.emplace_back(f.params_csv, afc::ParametersCsv(res, out->config, f.params_stride));
  }
  return files;
}

// The --plot-prefix figures (built before anything is written, drawn after the CSV files, so
// that a failure leaves no plot behind); out->plots loses the PSD of a run that diverged too
// early for one.
std::vector<std::pair<std::string, plot::Figure>> Figures(const SimulateOptions& f,
                                                          const sysid::StateSpace& plant,
                                                          const afc::Scenario& scenario,
                                                          SimulateOutcome* out) {
  std::vector<std::pair<std::string, plot::Figure>> figures;
  out->plots = f.PlotPaths();
  if (out->plots.empty()) return figures;
  const afc::SimulationResult& res = out->result;
  const afc::AfcConfig& config = out->config;
  const std::string plot_time = out->plots.front(), plot_psd = out->plots.back();
  const std::string loop = f.lti ? std::string("LTI loop with Q(z)")
                                 : std::string("scheme ") + afc::ToString(config.scheme);
  figures.emplace_back(plot_time, SimulationTimeFigure(res, loop, config.samples_per_cycle));
  if (!f.lti) figures.emplace_back(out->plots[1], SimulationParamsFigure(res, config));
  // "Without the controller" is the paper's Case 1 (Fig. 7): afc::OpenLoopOutput.
  const Eigen::VectorXd y_open = afc::OpenLoopOutput(plant, scenario);
  // The PSD plot is of the error e = y - y_d (what the controller cancels), with and without.
  const Eigen::VectorXd e_open = y_open - scenario.y_d;
  // A diverged run is shorter than requested: the segment shrinks to fit (K >= 1 always).
  const long K = static_cast<long>(res.t.size());
  const int segment = static_cast<int>(std::min<long>(out->psd_segment, std::max<long>(K, 16)));
  if (K >= 16) {
    const afc::Psd with = afc::WelchPsd(res.e, config.sample_rate_hz, segment);
    const afc::Psd without = afc::WelchPsd(e_open, config.sample_rate_hz, segment);
    figures.emplace_back(plot_psd, SimulationPsdFigure(with, without, config, loop));
  } else {
    out->plots.pop_back();
    out->warnings.push_back("--plot-prefix: the loop diverged after " + std::to_string(K) +
                            " samples, too few for a PSD: " + plot_psd + " is not drawn");
  }
  return figures;
}

}  // namespace
}  // namespace simulate_run

SimulateOutcome RunSimulate(const SimulateOptions& f) {
  const Stopwatch clock;
  f.Validate();
  SimulateOutcome out;
  WarningsOnError warn_on_error(&out.warnings);
  out.lti = f.lti;
  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  out.config = afc::ReadAfcConfig(f.afc);
  std::optional<sysid::StateSpace> model;
  if (!f.model.empty()) model = sysid::ReadStateSpace(f.model);
  afc::AfcConfig& config = out.config;
  f.Apply(&config);
  f.CheckLoop(plant, model ? &*model : nullptr, config);
  const long requested = simulate_run::RequestedSamples(f, config, &out.psd_segment);
  afc::Scenario scenario;
  try {
    scenario = afc::MakeScenario(config);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.afc + ": " + e.what());
  }
  // About a second of work: a million samples of a small loop.
  if (!f.quiet &&
      requested * (plant.order() + 2 * static_cast<long>(config.harmonics.size())) > 20000000L) {
    Progress("simulate: " + std::to_string(requested) + " samples (--quiet hides this) ...");
  }
  out.result = f.lti ? afc::SimulateLti(plant, config, scenario)
                     : afc::SimulateAdaptive(plant, config, scenario, model ? &*model : nullptr);
  out.warnings = out.result.summary.warnings;
  const auto files = simulate_run::CsvFiles(f, &out);
  const auto figures = simulate_run::Figures(f, plant, scenario, &out);
  WriteOutputs(files, &out.outputs);
  for (const auto& [name, figure] : figures) RenderPlot(figure, name);
  out.seconds = clock.Seconds();
  return out;
}

}  // namespace flapkit
