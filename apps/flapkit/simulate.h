// `flapkit simulate`: the options, the typed run and its two renderings (docs/cli.md,
// "simulate"; docs/simulation.md): the time-domain loops of Fig. 5 (AFC), eqs. (16)-(18) (HRS)
// and Fig. 6 (model-based) of [PerezArancibia2011], afc/simulate.h. simulate_command.cc binds
// the flags into SimulateOptions and prints SimulateText or SimulateJson of RunSimulate; the run
// is in simulate_run.cc, the options' checks and overrides in simulate_options.cc, the
// --plot-prefix figures in simulate_figures.cc.
#ifndef FLAPKIT_SIMULATE_H_
#define FLAPKIT_SIMULATE_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "afc/config.h"
#include "afc/psd.h"
#include "afc/simulate.h"
#include "flapkit/plot.h"
#include "sysid/state_space.h"

namespace flapkit {

struct SimulateOptions {
  std::string plant;                 ///< --plant MODEL.json: the plant P the loop runs on
  std::string afc;                   ///< --afc CONFIG.json
  std::string model;                 ///< --model MODEL_HAT.json (scheme model-based, Fig. 6)
  std::string csv, psd, params_csv;  ///< --csv / -o, --psd, --params-csv
  std::string plot_prefix;           ///< --plot-prefix P: Ptime, Pparams (not --lti), Ppsd
  std::string plot_format = "svg";   ///< --plot-format svg|png
  // Overrides of the config's "simulation" object and loop (empty / unset: the config's).
  std::optional<double> amplitude, seconds, noise_std;
  std::optional<long long> seed;
  std::vector<std::string> amplitude_steps;  ///< --amplitude-step T:A (repeatable)
  std::vector<std::string> frequency_steps;  ///< --frequency-step T:HZ (repeatable)
  std::vector<std::string> disturbance;      ///< --disturbance I:AMP[:PHASE] (repeatable)
  std::string steady_window;                 ///< --steady-window FROM:TO
  std::string u_limit;                       ///< --u-limit U|none
  std::string scheme;                        ///< --scheme afc|hrs|model-based
  std::optional<int> psd_segment;  ///< unset: 8192, or the largest power of 2 the run holds
  int params_stride = 10;
  long long max_samples = 20000000;  ///< 2e7 samples, ~2.2 GB (docs/reliability.md)
  bool lti = false;                  ///< --lti: the LTI equivalent loop with Q(z)
  bool quiet = false;                ///< --quiet: no progress line on stderr for long runs

  /// The checks before any file is read (plot format and paths, the outputs: writable, not an
  /// input, not given twice; --psd-segment, --params-stride, --max-samples). Throws UsageError
  /// with today's messages. The flags' texts (steps, window, scheme, seed) are checked by the
  /// run after the files are read, in today's order.
  void Validate() const;
  /// The --plot-prefix files: time, params (not with --lti), psd; empty without the flag.
  std::vector<std::string> PlotPaths() const;
  /// The flags' overrides of `config` (read from `afc`): its "simulation" object (amplitude,
  /// seconds, noise, seed, steps, disturbance, steady window), u_limit and scheme; then the
  /// config's own Validate(). UsageError naming the flag.
  void Apply(afc::AfcConfig* config) const;
  /// UsageError unless the loop's parts agree: the plant's and the model's sample rates with
  /// the config's, a model exactly for the model-based scheme, --lti not for that scheme nor
  /// with frequency steps.
  void CheckLoop(const sysid::StateSpace& plant_model, const sysid::StateSpace* model_hat,
                 const afc::AfcConfig& config) const;
};

struct SimulateOutcome {
  afc::AfcConfig config;  ///< as simulated: the file with the flags' overrides applied
  afc::SimulationResult result;
  bool lti = false;
  std::optional<afc::Psd> psd;        ///< --psd: the Welch PSD of y that was written
  int psd_segment = 0;                ///< Welch segment, samples
  std::vector<std::string> outputs;   ///< CSV files written (--csv, --psd, --params-csv)
  std::vector<std::string> plots;     ///< figures drawn
  std::vector<std::string> warnings;  ///< result.warnings, then the run's own
  double seconds = 0.0;               ///< wall time of the run
};

/// Validates `options`, reads the inputs, applies the overrides, simulates
/// (afc::SimulateAdaptive or afc::SimulateLti) and writes the CSV files and the figures;
/// prints nothing on stdout (a progress line on a terminal's stderr for long runs, unless
/// quiet). Throws UsageError, sysid::InputError, NumericalError.
SimulateOutcome RunSimulate(const SimulateOptions& options);

/// The --json object and the text of `simulate` (docs/cli.md).
nlohmann::json SimulateJson(const SimulateOutcome& outcome);
std::string SimulateText(const SimulateOutcome& outcome);

/// The --plot-prefix figures (simulate_figures.cc): y_d, y and the error envelope over time
/// (Figs. 7-10, 19, 23); alpha_i and beta_i (Fig. 20); the PSD of e with and without the
/// controller (Figs. 7-10). `loop` names the loop in the titles.
plot::Figure SimulationTimeFigure(const afc::SimulationResult& result, const std::string& loop,
                                  double samples_per_cycle);
plot::Figure SimulationParamsFigure(const afc::SimulationResult& result,
                                    const afc::AfcConfig& config);
plot::Figure SimulationPsdFigure(const afc::Psd& with, const afc::Psd& without,
                                 const afc::AfcConfig& config, const std::string& loop);

}  // namespace flapkit

#endif  // FLAPKIT_SIMULATE_H_
