// `flapkit analyze`: the options, the typed run and its two renderings (docs/cli.md, "analyze";
// docs/analysis.md): the LTI-equivalent analysis of an AFC/HRS design (Section IV-B of
// [PerezArancibia2011]): Q(z), L(z) = -P Q, S_e = 1/(1 + L), margins, notch depths, time
// constants. analyze_command.cc binds the flags into AnalyzeOptions and prints AnalyzeText or
// AnalyzeJson of RunAnalyze; the run is in analyze_run.cc.
#ifndef FLAPKIT_ANALYZE_H_
#define FLAPKIT_ANALYZE_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"

namespace flapkit {

struct AnalyzeOptions {
  std::string plant;                ///< --plant MODEL.json
  std::string afc;                  ///< --afc CONFIG.json
  std::string model;                ///< --model MODEL_HAT.json (scheme model-based, Fig. 6)
  std::string csv_prefix;           ///< --csv-prefix P: Pq.csv, Pse.csv, Pl.csv
  std::string loop_out;             ///< --loop-out L.json|L.mat
  std::string output;               ///< -o CONFIG_OUT.json: the config with "predicted" filled in
  std::string plot_prefix;          ///< --plot-prefix P: Psensitivity.svg, Ploop.svg
  std::string plot_format = "svg";  ///< --plot-format svg|png
  std::optional<double> band_hz;    ///< --notch-half-width-hz / --band-hz
  int points = 4000;                ///< --points of the CSV grid
  int max_harmonics = 100;          ///< --max-harmonics

  /// The checks before any file is read (band, harmonics, points, the outputs: writable, not an
  /// input, not given twice). Throws UsageError with today's messages.
  void Validate() const;
  /// The --csv-prefix files (q, se, l) and the --plot-prefix files (sensitivity, loop); empty
  /// without the flag.
  std::vector<std::string> CsvPaths() const;
  std::vector<std::string> PlotPaths() const;
};

struct AnalyzeOutcome {
  std::string plant_path, afc_path, model_path;  ///< as given (model_path empty: none)
  int plant_order = 0, model_order = 0;          ///< model_order 0 without --model
  afc::AfcConfig config;                         ///< as read from --afc
  afc::Analysis analysis;   ///< margins.status kSuccess (anything else throws NumericalError)
  double band_hz = 0.0;     ///< the notch half-width used
  std::string band_source;  ///< "flag", "tuned" (predicted.tuned.band_hz) or "default"
  std::vector<std::string> outputs, plots;  ///< files written, in the order written
  std::vector<std::string> warnings;        ///< the run's and analysis.warnings
  double seconds = 0.0;                     ///< wall time of the run
};

/// Validates `options`, reads the inputs, analyzes (afc::Analyze) and writes the CSV, loop,
/// config and plot outputs; prints nothing. Throws UsageError, sysid::InputError, and
/// NumericalError when the margins are not computed reliably.
AnalyzeOutcome RunAnalyze(const AnalyzeOptions& options);

/// The --json object and the text of `analyze` (docs/cli.md).
nlohmann::json AnalyzeJson(const AnalyzeOutcome& outcome);
std::string AnalyzeText(const AnalyzeOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_ANALYZE_H_
