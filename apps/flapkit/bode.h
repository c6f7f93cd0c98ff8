// `flapkit bode` in three parts (README "Layout"): its flags' values (BodeOptions), the typed run
// (RunBode: reads the model, summarizes its response, writes --csv and --plot; prints nothing on
// stdout) and the rendering of its Outcome as the --json object or the text (docs/cli.md). Two
// kinds of model: a flapkit.statespace/1 file (sysid::SummarizeResponse) or --mtx PREFIX, a
// sparse descriptor model evaluated by sparse LU solves (sysid::SummarizeSparseResponse; no
// poles).
#ifndef FLAPKIT_BODE_H_
#define FLAPKIT_BODE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/bode.h"

namespace flapkit {

/// The flags of `bode` (docs/cli.md), as given.
struct BodeOptions {
  std::string model;                 ///< MODEL.json, or "" with `mtx`
  std::string from, to, points;      ///< the --csv/--plot log grid, as text ("" the default)
  std::string csv, plot;             ///< outputs, "" none
  std::vector<std::string> overlay;  ///< more models drawn in the --plot figure
  bool normalize_dc = false;
  double damping_threshold = sysid::BodeSummaryOptions{}.damping_threshold;
  bool damping_given = false;        ///< --damping-threshold given (refused with --mtx)
  bool quiet = false;                ///< no progress lines (--mtx)
  std::string mtx, fs, peak_points;  ///< --mtx PREFIX and its flags, as text

  /// UsageError for flag values wrong before the model is read (MODEL.json or --mtx, exactly
  /// one; the grid's numbers; --damping-threshold; --peak-points and --fs with --mtx; --overlay
  /// without --plot; the output rules for --csv and --plot).
  void Validate() const;
};

/// What `bode` found and wrote.
struct BodeOutcome {
  bool sparse = false;  ///< --mtx
  std::string model;    ///< MODEL.json or the --mtx PREFIX
  int order = 0;
  double sample_rate_hz = 0, nyquist_hz = 0;
  double from_hz = 0, to_hz = 0;  ///< the grid
  long points = 0;
  bool normalized_dc = false;
  double dc_normalization_factor = 1.0;  ///< --normalize-dc: G was scaled by this
  double dc_gain_before = 0;             ///< DC gain before --normalize-dc
  /// A flapkit.statespace/1 model: the summary (of the normalized model with --normalize-dc).
  sysid::BodeSummary summary;
  double damping_threshold = 0;
  /// --mtx: the sparse summary (of the model as read) and its scaled values.
  sysid::SparseResponseSummary sparse_summary;
  bool identity_E = false;
  long peak_grid_points = 0;
  double dc_gain = 0;  ///< after --normalize-dc
  double peak_gain = 0, peak_db = 0;
  std::string csv, plot;  ///< written, "" none
  int plotted_models = 0;
  std::vector<std::string> warnings;  ///< for the caller to print ("warnings" in --json)
  double seconds = 0;
};

/// Reads the model, summarizes it and writes the outputs. Throws UsageError, sysid::InputError
/// (exit 2) and NumericalError (exit 1) with the command's messages.
BodeOutcome RunBode(const BodeOptions& options);

/// The --json object (docs/cli.md, "bode").
nlohmann::json BodeJson(const BodeOutcome& outcome);

/// The text report.
std::string BodeText(const BodeOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_BODE_H_
