// flapkit simulate --plant MODEL.json --afc CONFIG.json [--model MODEL_HAT.json] [--amplitude A]
//                  [--seconds T] [--csv OUT.csv] [--psd PSD.csv] [--params-csv P.csv]
//                  [--plot-prefix P [--plot-format svg|png]] [--json] ...
//
// The time-domain loops of Fig. 5 (AFC), eqs. (16)-(18) (HRS) and Fig. 6 (model-based) of
// [PerezArancibia2011]: afc/simulate.h, docs/simulation.md. The flags and the rendering; the
// options, the typed run (simulate_run.cc) and the figures: flapkit/simulate.h.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/run_support.h"
#include "flapkit/simulate.h"

namespace flapkit {
namespace simulate_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<SimulateOptions>* flags) {
  SimulateOptions& o = flags->options;
  sub->add_option("--plant", o.plant, "Plant P the loop runs on (flapkit.statespace/1)")
      ->required();
  sub->add_option("--afc", o.afc, "Controller (flapkit.afc/1)")->required();
  sub->add_option("--model", o.model,
                  "Model P_hat whose output drives the law (scheme model-based, Fig. 6)");
  sub->add_option("--amplitude", o.amplitude, "Reference amplitude A_r (default 1)");
  sub->add_option("--seconds", o.seconds, "Duration in seconds (default 1)");
  sub->add_option("--amplitude-step", o.amplitude_steps,
                  "T:A: from T seconds on A_r = A (repeatable; e.g. 0.347:0.95)");
  sub->add_option("--frequency-step", o.frequency_steps,
                  "T:HZ: from T seconds on f_r = HZ, phase continuous (repeatable; e.g. 5:135)");
  sub->add_option("--disturbance", o.disturbance,
                  "I:AMP[:PHASE]: output disturbance AMP sin(I theta + PHASE) (repeatable)");
  sub->add_option("--noise-std", o.noise_std, "White noise added to the output (std)");
  sub->add_option("--seed", o.seed, "Seed of the noise (default 1)");
  sub->add_option("--u-limit", o.u_limit,
                  "Clip |u| to this (overrides the config's u_limit; \"none\" for no limit)");
  sub->add_option("--steady-window", o.steady_window,
                  "FROM:TO seconds for the RMS values (default: the last half after the last "
                  "schedule change)");
  AddCsvFlags(sub, &o.csv, "Write the time series (columns t,y_d,r,u,y,e)");
  sub->add_option("--psd", o.psd, "Write the Welch PSD of y (columns hz,density)");
  sub->add_option("--psd-segment", o.psd_segment,
                  "Welch segment length in samples (default 8192, halved until the run holds "
                  "one; Hann, 50 % overlap)");
  sub->add_option("--scheme", o.scheme,
                  "afc, hrs or model-based (Fig. 6, with --model): overrides the config's scheme");
  sub->add_option("--params-csv", o.params_csv,
                  "Write alpha_i, beta_i (columns t,alpha_1,beta_1,...)");
  sub->add_option("--params-stride", o.params_stride,
                  "Keep every STRIDE-th sample in --params-csv (default 10)");
  CLI::Option* prefix = sub->add_option(
      "--plot-prefix", o.plot_prefix,
      "Draw Ptime.svg (y_d, y and e over time), Pparams.svg (alpha_i, beta_i; not with --lti) "
      "and Ppsd.svg (PSD of y with and without the controller); P is prepended as given");
  sub->add_option("--plot-format", o.plot_format,
                  "Format of the --plot-prefix files: svg (default) or png")
      ->needs(prefix);
  sub->add_option("--max-samples", o.max_samples,
                  "Refuse runs longer than this many samples (default 2e7, ~2.2 GB; at most 1e9)");
  sub->add_flag("--lti", o.lti,
                "Simulate the LTI equivalent loop with Q(z) instead of the adaptive law");
  AddJsonFlag(sub, flags);
  sub->add_flag("--quiet", o.quiet,
                "No progress lines on stderr (shown only on a terminal, for long runs)");
}

const bool kRegistered = RegisterRendered<&Flags, &RunSimulate, &SimulateJson, &SimulateText>(
    60, "simulate",
    "Time-domain simulation of the AFC loop (Fig. 5), HRS (eqs. 16-18) or the model-based scheme "
    "(Fig. 6): RMS of e_y, RMS of u, time series, PSD");

}  // namespace
}  // namespace simulate_command

nlohmann::json SimulateJson(const SimulateOutcome& out) {
  const afc::SimulationResult& res = out.result;
  const afc::AfcConfig& config = out.config;
  const double fs = config.sample_rate_hz;
  nlohmann::json hs = nlohmann::json::array();
  for (size_t i = 0; i < config.harmonics.size(); ++i) {
    const bool have = !out.lti && res.alpha.rows() > 0;
    const double a = have ? res.alpha(res.alpha.rows() - 1, static_cast<long>(i)) : NAN;
    const double b = have ? res.beta(res.beta.rows() - 1, static_cast<long>(i)) : NAN;
    hs.push_back({{"index", config.harmonics[i].index},
                  {"alpha_final", FiniteOrNull(a)},
                  {"beta_final", FiniteOrNull(b)},
                  {"amplitude_final", FiniteOrNull(std::hypot(a, b))}});
  }
  nlohmann::json j = {
      {"rms_error", FiniteOrNull(res.rms_error)},
      {"rms_u", FiniteOrNull(res.rms_u)},
      {"u_saturated_samples", res.u_saturated_samples},
      {"rms_error_without_control", res.rms_error_without_control},
      {"max_abs_u", res.max_abs_u},
      {"samples", static_cast<long>(res.t.size())},
      {"samples_requested", static_cast<long>(std::llround(config.simulation.seconds * fs))},
      {"window_s", {res.window_begin / fs, res.window_end / fs}},
      {"scheme", afc::ToString(config.scheme)},
      {"loop", out.lti ? "lti-equivalent" : "adaptive-law"},
      {"harmonics", hs},
      {"u_limit", config.u_limit ? nlohmann::json(*config.u_limit) : nullptr},
      {"warnings", res.warnings},
      {"outputs", out.outputs},
      {"plots", out.plots},
      {"simulation_seconds", res.seconds},
      {"seconds", out.seconds}};
  if (out.psd) {
    const afc::Psd& psd = *out.psd;
    size_t kmax = 1;
    for (size_t k = 1; k < psd.density.size(); ++k)
      if (psd.density[k] > psd.density[kmax]) kmax = k;
    j["psd_peak_hz"] = psd.hz[kmax];
    j["psd_resolution_hz"] = fs / out.psd_segment;
  }
  return j;
}

std::string SimulateText(const SimulateOutcome& out) {
  const afc::SimulationResult& res = out.result;
  const afc::AfcConfig& config = out.config;
  const double fs = config.sample_rate_hz;
  const long K = static_cast<long>(res.t.size());
  std::ostringstream o;
  o << "simulated " << Fmt(K / fs, 6) << " s (" << K << " samples at " << Fmt(fs) << " Hz), "
    << (out.lti ? "LTI loop with Q(z)"
                : std::string("adaptive law, scheme ") + afc::ToString(config.scheme))
    << ", " << config.harmonics.size() << " harmonic(s), A_r = " << Fmt(config.simulation.amplitude)
    << ", f_r = " << Fmt(config.reference_hz(), 10) << " Hz\n";
  o << "steady-state window: " << Fmt(res.window_begin / fs, 6) << " - "
    << Fmt(res.window_end / fs, 6) << " s\n";
  o << "RMS of e_y: " << Fmt(res.rms_error, 6) << " (without control "
    << Fmt(res.rms_error_without_control, 6) << ")\nRMS of u:   " << Fmt(res.rms_u, 6)
    << ", max |u| " << Fmt(res.max_abs_u, 6);
  if (config.u_limit) {
    o << ", clipped to +-" << Fmt(*config.u_limit) << " on " << res.u_saturated_samples
      << " samples";
  }
  o << "\n";
  if (!out.lti && res.alpha.rows() > 0) {
    for (size_t i = 0; i < config.harmonics.size(); ++i) {
      const double a = res.alpha(res.alpha.rows() - 1, static_cast<long>(i));
      const double b = res.beta(res.beta.rows() - 1, static_cast<long>(i));
      o << "  harmonic " << config.harmonics[i].index << ": alpha " << Fmt(a, 6) << ", beta "
        << Fmt(b, 6) << " (amplitude " << Fmt(std::hypot(a, b), 6) << ")\n";
    }
  }
  for (const std::string& p : out.outputs) o << "wrote " << p << "\n";
  for (const std::string& p : out.plots) o << "wrote " << p << "\n";
  return o.str();
}

}  // namespace flapkit
