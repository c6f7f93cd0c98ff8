// The options of `flapkit simulate` (flapkit/simulate.h): the checks before any work, and the
// flags that override the config's "simulation" object and loop.
#include <algorithm>
#include <charconv>
#include <cmath>

#include "flapkit/common.h"
#include "flapkit/simulate.h"

namespace flapkit {
namespace simulate_options {  // one per file, like the command files (unity batches)
namespace {

// The flags that override the config's "simulation" object.
void OverrideSimulation(const SimulateOptions& f, afc::Simulation* sim) {
  if (f.amplitude) sim->amplitude = *f.amplitude;
  if (f.seconds) sim->seconds = *f.seconds;
  if (f.noise_std) sim->noise_std = *f.noise_std;
  if (f.seed) {
    if (*f.seed < 0) throw UsageError("--seed must be a whole number >= 0");
    sim->seed = static_cast<std::uint64_t>(*f.seed);
  }
  if (!f.amplitude_steps.empty()) {
    sim->amplitude_steps.clear();
    for (const std::string& s : f.amplitude_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--amplitude-step expects T:AMPLITUDE (seconds:A_r)");
      sim->amplitude_steps.push_back({v[0], v[1]});
    }
  }
  if (!f.frequency_steps.empty()) {
    sim->frequency_steps.clear();
    for (const std::string& s : f.frequency_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--frequency-step expects T:HZ (seconds:f_r)");
      sim->frequency_steps.push_back({v[0], v[1]});
    }
  }
  auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  std::stable_sort(sim->amplitude_steps.begin(), sim->amplitude_steps.end(), by_time);
  std::stable_sort(sim->frequency_steps.begin(), sim->frequency_steps.end(), by_time);
  if (!f.disturbance.empty()) {
    sim->disturbance.clear();
    for (const std::string& s : f.disturbance) {
      const auto v = SplitNumbers(s, 2, 3, "--disturbance expects INDEX:AMPLITUDE[:PHASE_RAD]");
      if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 1e6) {
        throw UsageError("--disturbance \"" + s +
                         "\": the harmonic index must be a whole "
                         "number >= 1");
      }
      sim->disturbance.push_back({static_cast<int>(v[0]), v[1], v.size() > 2 ? v[2] : 0.0});
    }
  }
  if (!f.steady_window.empty()) {
    const auto v = SplitNumbers(f.steady_window, 2, 2, "--steady-window expects FROM:TO (seconds)");
    sim->steady_from_s = v[0];
    sim->steady_to_s = v[1];
  }
}

// --u-limit and --scheme, then the config's own checks with the flags applied.
void OverrideLoop(const SimulateOptions& f, afc::AfcConfig* config) {
  if (!f.u_limit.empty()) {
    if (f.u_limit == "none") {
      config->u_limit.reset();
    } else {
      config->u_limit = SplitNumbers(f.u_limit, 1, 1, "--u-limit expects a number or \"none\"")[0];
    }
  }
  if (!f.scheme.empty()) {
    if (f.scheme == "afc") {
      config->scheme = afc::Scheme::kAfc;
    } else if (f.scheme == "hrs") {
      config->scheme = afc::Scheme::kHrs;
    } else if (f.scheme == "model-based") {
      config->scheme = afc::Scheme::kModelBased;
    } else {
      throw UsageError("--scheme is '" + f.scheme + "': give afc, hrs or model-based");
    }
  }
  if (const std::string problem = config->Validate(); !problem.empty()) {
    throw UsageError(f.afc + " with the flags given: " + problem);
  }
  const afc::Simulation& sim = config->simulation;
  if (sim.steady_to_s && *sim.steady_to_s > sim.seconds + 1e-12) {
    throw UsageError("--steady-window ends at " + Shortest(*sim.steady_to_s) +
                     " s, after the run (" + Shortest(sim.seconds) + " s)");
  }
}

}  // namespace
}  // namespace simulate_options

std::vector<std::string> SimulateOptions::PlotPaths() const {
  if (plot_prefix.empty()) return {};
  const std::string ext = PlotExtension(plot_format, "--plot-format");
  std::vector<std::string> paths = {plot_prefix + "time" + ext};
  if (!lti) paths.push_back(plot_prefix + "params" + ext);
  paths.push_back(plot_prefix + "psd" + ext);
  return paths;
}

void SimulateOptions::Validate() const {
  // --plot-prefix P: P + "time", "params" (not with --lti: no alpha, beta), "psd", each with
  // the extension of --plot-format; checked before any work like the CSV outputs.
  PlotExtension(plot_format, "--plot-format");
  const std::vector<std::string> plots = PlotPaths();
  for (const std::string& p : plots) CheckPlotPath(p, "--plot-prefix");
  for (const auto& [path, flag] :
       {std::pair{csv, "--csv"}, std::pair{psd, "--psd"}, std::pair{params_csv, "--params-csv"}}) {
    if (!path.empty()) CheckWritable(path, flag);
  }
  std::vector<std::string> outs = plots;
  for (const std::string* p : {&csv, &psd, &params_csv})
    if (!p->empty()) outs.push_back(*p);
  CheckDistinct(outs, "--csv, --psd, --params-csv, --plot-prefix");
  std::vector<std::pair<std::string, std::string>> named = {
      {"--csv", csv}, {"--psd", psd}, {"--params-csv", params_csv}};
  for (const std::string& p : plots) named.emplace_back("--plot-prefix", p);
  CheckOutputs({plant, afc, model}, named);
  if (psd_segment && (*psd_segment < 16 || *psd_segment > (1 << 24))) {
    throw UsageError("--psd-segment is " + std::to_string(*psd_segment) + ": give 16 to 16777216");
  }
  if (params_stride < 1) throw UsageError("--params-stride must be >= 1");
  if (max_samples < 1 || max_samples > 1000000000) {
    throw UsageError("--max-samples is " + std::to_string(max_samples) +
                     ": give 1 to 1000000000 (the config's own limit)");
  }
}

void SimulateOptions::Apply(afc::AfcConfig* config) const {
  simulate_options::OverrideSimulation(*this, &config->simulation);
  simulate_options::OverrideLoop(*this, config);
}

// The loop's parts agree: sample rates, the model with the model-based scheme only, --lti.
void SimulateOptions::CheckLoop(const sysid::StateSpace& plant_model,
                                const sysid::StateSpace* model_hat,
                                const afc::AfcConfig& config) const {
  auto check_rate = [&](const sysid::StateSpace& m, const std::string& path) {
    if (!sysid::SameSampleRate(m.sample_rate_hz, config.sample_rate_hz)) {
      throw UsageError(path + ": sampled at " + Shortest(m.sample_rate_hz) + " Hz, but " + afc +
                       " runs at " + Shortest(config.sample_rate_hz) +
                       " Hz (use a model identified at the controller's rate)");
    }
  };
  check_rate(plant_model, plant);
  if (model_hat) check_rate(*model_hat, model);
  if (config.scheme == afc::Scheme::kModelBased && !model_hat) {
    throw UsageError(afc +
                     " has \"scheme\": \"model-based\" (Fig. 6): give the model that "
                     "drives the law with --model MODEL_HAT.json");
  }
  if (config.scheme != afc::Scheme::kModelBased && model_hat) {
    throw UsageError("--model is for the model-based scheme (Fig. 6), but " + afc +
                     " has \"scheme\": \"" + afc::ToString(config.scheme) + "\"");
  }
  if (lti && config.scheme == afc::Scheme::kModelBased) {
    throw UsageError(
        "--lti simulates the loop with Q(z) on the measured error; it is not "
        "defined for the model-based scheme");
  }
  if (lti && !config.simulation.frequency_steps.empty()) {
    throw UsageError(
        "--lti: the LTI equivalent holds for a constant N; remove the frequency "
        "steps");
  }
}

}  // namespace flapkit
