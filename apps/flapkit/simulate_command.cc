// flapkit simulate --plant MODEL.json --afc CONFIG.json [--model MODEL_HAT.json] [--amplitude A]
//                  [--seconds T] [--csv OUT.csv] [--psd PSD.csv] [--params-csv P.csv] [--json] ...
//
// The time-domain loops of Fig. 5 (AFC), eqs. (16)-(18) (HRS) and Fig. 6 (model-based) of
// [PerezArancibia2011]: afc/simulate.h, docs/simulation.md.
#include <charconv>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "afc/simulate.h"
#include "flapkit/common.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace {

struct SimulateFlags {
  std::string plant, afc, model, csv, psd, params_csv, u_limit, steady_window;
  std::optional<double> amplitude, seconds, noise_std;
  std::optional<long long> seed;
  std::vector<std::string> amplitude_steps, frequency_steps, disturbance;
  int psd_segment = 8192;
  int params_stride = 10;
  bool lti = false;
  bool json = false;
};

std::string Shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// "a:b[:c]" -> numbers; `what` names the flag and the expected form.
std::vector<double> SplitNumbers(const std::string& s, size_t min, size_t max,
                                 const std::string& what) {
  std::vector<double> out;
  size_t pos = 0;
  while (true) {
    const size_t colon = s.find(':', pos);
    const std::string part = s.substr(pos, colon == std::string::npos ? std::string::npos
                                                                       : colon - pos);
    double v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
        !std::isfinite(v)) {
      throw UsageError(what + ": \"" + s + "\" has \"" + part + "\", which is not a number");
    }
    out.push_back(v);
    if (colon == std::string::npos) break;
    pos = colon + 1;
  }
  if (out.size() < min || out.size() > max) throw UsageError(what + ": \"" + s + "\"");
  return out;
}

int RunSimulate(const SimulateFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& [path, flag] : {std::pair{f.csv, "--csv"}, std::pair{f.psd, "--psd"},
                                   std::pair{f.params_csv, "--params-csv"}}) {
    if (!path.empty()) CheckWritable(path, flag);
  }
  {
    std::vector<std::string> outs;
    for (const std::string* p : {&f.csv, &f.psd, &f.params_csv})
      if (!p->empty()) outs.push_back(*p);
    for (size_t a = 0; a < outs.size(); ++a)
      for (size_t b = a + 1; b < outs.size(); ++b)
        if (outs[a] == outs[b]) {
          throw UsageError(outs[a] + " is given for two outputs (--csv, --psd, --params-csv): "
                           "give each its own file");
        }
  }
  if (f.psd_segment < 16 || f.psd_segment > (1 << 24)) {
    throw UsageError("--psd-segment is " + std::to_string(f.psd_segment) + ": give 16 to 16777216");
  }
  if (f.params_stride < 1) throw UsageError("--params-stride must be >= 1");

  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  afc::AfcConfig config = afc::ReadAfcConfig(f.afc);
  std::optional<sysid::StateSpace> model;
  if (!f.model.empty()) model = sysid::ReadStateSpace(f.model);

  // Flags override the config's "simulation" object.
  afc::Simulation& sim = config.simulation;
  if (f.amplitude) sim.amplitude = *f.amplitude;
  if (f.seconds) sim.seconds = *f.seconds;
  if (f.noise_std) sim.noise_std = *f.noise_std;
  if (f.seed) {
    if (*f.seed < 0) throw UsageError("--seed must be a whole number >= 0");
    sim.seed = static_cast<std::uint64_t>(*f.seed);
  }
  if (!f.amplitude_steps.empty()) {
    sim.amplitude_steps.clear();
    for (const std::string& s : f.amplitude_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--amplitude-step expects T:AMPLITUDE (seconds:A_r)");
      sim.amplitude_steps.push_back({v[0], v[1]});
    }
  }
  if (!f.frequency_steps.empty()) {
    sim.frequency_steps.clear();
    for (const std::string& s : f.frequency_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--frequency-step expects T:HZ (seconds:f_r)");
      sim.frequency_steps.push_back({v[0], v[1]});
    }
  }
  auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  std::stable_sort(sim.amplitude_steps.begin(), sim.amplitude_steps.end(), by_time);
  std::stable_sort(sim.frequency_steps.begin(), sim.frequency_steps.end(), by_time);
  if (!f.disturbance.empty()) {
    sim.disturbance.clear();
    for (const std::string& s : f.disturbance) {
      const auto v =
          SplitNumbers(s, 2, 3, "--disturbance expects INDEX:AMPLITUDE[:PHASE_RAD]");
      if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 1e6) {
        throw UsageError("--disturbance \"" + s + "\": the harmonic index must be a whole "
                         "number >= 1");
      }
      sim.disturbance.push_back({static_cast<int>(v[0]), v[1], v.size() > 2 ? v[2] : 0.0});
    }
  }
  if (!f.steady_window.empty()) {
    const auto v = SplitNumbers(f.steady_window, 2, 2, "--steady-window expects FROM:TO (seconds)");
    sim.steady_from_s = v[0];
    sim.steady_to_s = v[1];
  }
  if (!f.u_limit.empty()) {
    if (f.u_limit == "none") {
      config.u_limit.reset();
    } else {
      config.u_limit = SplitNumbers(f.u_limit, 1, 1, "--u-limit expects a number or \"none\"")[0];
    }
  }
  if (const std::string problem = config.Validate(); !problem.empty()) {
    throw UsageError(f.afc + " with the flags given: " + problem);
  }
  if (sim.steady_to_s && *sim.steady_to_s > sim.seconds + 1e-12) {
    throw UsageError("--steady-window ends at " + Shortest(*sim.steady_to_s) +
                     " s, after the run (" + Shortest(sim.seconds) + " s)");
  }
  auto check_rate = [&](const sysid::StateSpace& m, const std::string& path) {
    if (std::abs(m.sample_rate_hz - config.sample_rate_hz) > 1e-9 * config.sample_rate_hz) {
      throw UsageError(path + ": sampled at " + Shortest(m.sample_rate_hz) + " Hz, but " + f.afc +
                       " runs at " + Shortest(config.sample_rate_hz) +
                       " Hz (use a model identified at the controller's rate)");
    }
  };
  check_rate(plant, f.plant);
  if (model) check_rate(*model, f.model);
  if (config.scheme == afc::Scheme::kModelBased && !model) {
    throw UsageError(f.afc + " has \"scheme\": \"model-based\" (Fig. 6): give the model that "
                     "drives the law with --model MODEL_HAT.json");
  }
  if (config.scheme != afc::Scheme::kModelBased && model) {
    throw UsageError("--model is for the model-based scheme (Fig. 6), but " + f.afc +
                     " has \"scheme\": \"" + afc::ToString(config.scheme) + "\"");
  }
  if (f.lti && config.scheme == afc::Scheme::kModelBased) {
    throw UsageError("--lti simulates the loop with Q(z) on the measured error; it is not "
                     "defined for the model-based scheme");
  }
  if (f.lti && !sim.frequency_steps.empty()) {
    throw UsageError("--lti: the LTI equivalent holds for a constant N; remove the frequency "
                     "steps");
  }

  afc::Scenario scenario;
  try {
    scenario = afc::MakeScenario(config);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.afc + ": " + e.what());
  }
  const afc::SimulationResult res =
      f.lti ? afc::SimulateLti(plant, config, scenario)
            : afc::SimulateAdaptive(plant, config, scenario, model ? &*model : nullptr);
  for (const std::string& w : res.warnings) Warn(w);

  const long K = static_cast<long>(res.t.size());
  std::optional<afc::Psd> psd;
  if (!f.psd.empty()) {
    if (K < f.psd_segment) {
      throw UsageError("--psd: the run has " + std::to_string(K) + " samples, fewer than one "
                       "segment (" + std::to_string(f.psd_segment) +
                       "); lengthen --seconds or lower --psd-segment");
    }
    psd = afc::WelchPsd(res.y, config.sample_rate_hz, f.psd_segment);
  }
  std::vector<std::pair<std::string, std::string>> files;
  if (!f.csv.empty()) files.emplace_back(f.csv, afc::TimeSeriesCsv(res));
  if (psd) files.emplace_back(f.psd, afc::PsdCsv(*psd));
  if (!f.params_csv.empty()) {
    if (f.lti) throw UsageError("--params-csv: the LTI loop has no alpha, beta (drop --lti)");
    files.emplace_back(f.params_csv, afc::ParametersCsv(res, config, f.params_stride));
  }
  for (const auto& [name, text] : files) {
    try {
      sysid::WriteFileAtomic(name, text);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
    }
  }
  const double fs = config.sample_rate_hz;
  // The error without control over the same window (u = 0: e = r + v), for comparison.
  double rms_open = 0;
  for (long k = res.window_begin; k < res.window_end; ++k) {
    const double e = res.r(k) + (k < scenario.v.size() ? scenario.v(k) : 0.0);
    rms_open += e * e;
  }
  const long wn = res.window_end - res.window_begin;
  rms_open = wn > 0 ? std::sqrt(rms_open / static_cast<double>(wn)) : 0.0;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };

  if (f.json) {
    nlohmann::json hs = nlohmann::json::array();
    for (size_t i = 0; i < config.harmonics.size(); ++i) {
      const bool have = !f.lti && res.alpha.rows() > 0;
      const double a = have ? res.alpha(res.alpha.rows() - 1, static_cast<long>(i)) : NAN;
      const double b = have ? res.beta(res.beta.rows() - 1, static_cast<long>(i)) : NAN;
      hs.push_back({{"index", config.harmonics[i].index},
                    {"alpha_final", num(a)},
                    {"beta_final", num(b)},
                    {"amplitude_final", num(std::hypot(a, b))}});
    }
    nlohmann::json outs = nlohmann::json::array();
    for (const auto& fl : files) outs.push_back(fl.first);
    nlohmann::json j = {
        {"rms_error", num(res.rms_error)},
        {"rms_u", num(res.rms_u)},
        {"u_saturated_samples", res.u_saturated_samples},
        {"rms_error_without_control", rms_open},
        {"max_abs_u", res.max_abs_u},
        {"samples", K},
        {"samples_requested", static_cast<long>(std::llround(sim.seconds * fs))},
        {"window_s", {res.window_begin / fs, res.window_end / fs}},
        {"scheme", afc::ToString(config.scheme)},
        {"loop", f.lti ? "lti-equivalent" : "adaptive-law"},
        {"harmonics", hs},
        {"u_limit", config.u_limit ? nlohmann::json(*config.u_limit) : nullptr},
        {"warnings", res.warnings},
        {"outputs", outs},
        {"simulation_seconds", res.seconds},
        {"seconds", seconds}};
    if (psd) {
      size_t kmax = 1;
      for (size_t k = 1; k < psd->density.size(); ++k)
        if (psd->density[k] > psd->density[kmax]) kmax = k;
      j["psd_peak_hz"] = psd->hz[kmax];
      j["psd_resolution_hz"] = fs / f.psd_segment;
    }
    PrintJson(j);
    return 0;
  }
  std::ostringstream o;
  o << "simulated " << Fmt(K / fs, 6) << " s (" << K << " samples at " << Fmt(fs) << " Hz), "
    << (f.lti ? "LTI loop with Q(z)" : std::string("adaptive law, scheme ") +
                                           afc::ToString(config.scheme))
    << ", " << config.harmonics.size() << " harmonic(s), A_r = " << Fmt(sim.amplitude) << ", f_r = "
    << Fmt(config.reference_hz(), 10) << " Hz\n";
  o << "steady-state window: " << Fmt(res.window_begin / fs, 6) << " - "
    << Fmt(res.window_end / fs, 6) << " s\n";
  o << "RMS of e_y: " << Fmt(res.rms_error, 6) << " (without control " << Fmt(rms_open, 6)
    << ")\nRMS of u:   " << Fmt(res.rms_u, 6) << ", max |u| " << Fmt(res.max_abs_u, 6);
  if (config.u_limit) {
    o << ", clipped to +-" << Fmt(*config.u_limit) << " on " << res.u_saturated_samples
      << " samples";
  }
  o << "\n";
  if (!f.lti && res.alpha.rows() > 0) {
    for (size_t i = 0; i < config.harmonics.size(); ++i) {
      const double a = res.alpha(res.alpha.rows() - 1, static_cast<long>(i));
      const double b = res.beta(res.beta.rows() - 1, static_cast<long>(i));
      o << "  harmonic " << config.harmonics[i].index << ": alpha " << Fmt(a, 6) << ", beta "
        << Fmt(b, 6) << " (amplitude " << Fmt(std::hypot(a, b), 6) << ")\n";
    }
  }
  for (const auto& fl : files) o << "wrote " << fl.first << "\n";
  std::cout << o.str();
  return 0;
}

Command AddSimulateCommand(CLI::App& root) {
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* sub = root.add_subcommand(
      "simulate",
      "Time-domain simulation of the AFC loop (Fig. 5), HRS (eqs. 16-18) or the model-based "
      "scheme (Fig. 6): RMS of e_y, RMS of u, time series, PSD");
  sub->add_option("--plant", flags->plant, "Plant P the loop runs on (flapkit.statespace/1)")
      ->required();
  sub->add_option("--afc", flags->afc, "Controller (flapkit.afc/1)")->required();
  sub->add_option("--model", flags->model,
                  "Model P_hat whose output drives the law (scheme model-based, Fig. 6)");
  sub->add_option("--amplitude", flags->amplitude, "Reference amplitude A_r (default 1)");
  sub->add_option("--seconds", flags->seconds, "Duration in seconds (default 1)");
  sub->add_option("--amplitude-step", flags->amplitude_steps,
                  "T:A: from T seconds on A_r = A (repeatable; e.g. 0.347:0.95)");
  sub->add_option("--frequency-step", flags->frequency_steps,
                  "T:HZ: from T seconds on f_r = HZ, phase continuous (repeatable; e.g. 5:135)");
  sub->add_option("--disturbance", flags->disturbance,
                  "I:AMP[:PHASE]: output disturbance AMP sin(I theta + PHASE) (repeatable)");
  sub->add_option("--noise-std", flags->noise_std, "White noise added to the output (std)");
  sub->add_option("--seed", flags->seed, "Seed of the noise (default 1)");
  sub->add_option("--u-limit", flags->u_limit,
                  "Clip |u| to this (overrides the config's u_limit; \"none\" for no limit)");
  sub->add_option("--steady-window", flags->steady_window,
                  "FROM:TO seconds for the RMS values (default: the last half after the last "
                  "schedule change)");
  sub->add_option("--csv", flags->csv, "Write the time series (columns t,y_d,r,u,y,e)");
  sub->add_option("--psd", flags->psd, "Write the Welch PSD of y (columns hz,density)");
  sub->add_option("--psd-segment", flags->psd_segment,
                  "Welch segment length in samples (default 8192, Hann, 50 % overlap)");
  sub->add_option("--params-csv", flags->params_csv,
                  "Write alpha_i, beta_i (columns t,alpha_1,beta_1,...)");
  sub->add_option("--params-stride", flags->params_stride,
                  "Keep every STRIDE-th sample in --params-csv (default 10)");
  sub->add_flag("--lti", flags->lti,
                "Simulate the LTI equivalent loop with Q(z) instead of the adaptive law");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunSimulate(*flags); }};
}

static const bool kRegistered = RegisterCommand(60, &AddSimulateCommand);

}  // namespace
}  // namespace flapkit
