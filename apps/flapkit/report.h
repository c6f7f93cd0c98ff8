// `flapkit report` in three parts (README "Layout", docs/architecture.md): its flags' values
// (ReportOptions), the typed run (RunReport, report_pipeline.cc: the pipeline identify, reduce,
// bode, tune, analyze, simulate, and lift and fly with --lift, each stage by its command's typed
// run; the page DIR/index.html and the files beside it, written in a staging folder and moved
// into place whole; prints nothing on stdout) and the rendering of its Outcome: the page
// (ReportHtml, report_html.cc), the --json object and the text (report_command.cc).
#ifndef FLAPKIT_REPORT_H_
#define FLAPKIT_REPORT_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/analyze.h"
#include "flapkit/bode.h"
#include "flapkit/fly.h"
#include "flapkit/identify.h"
#include "flapkit/lift.h"
#include "flapkit/reduce.h"
#include "flapkit/simulate.h"
#include "flapkit/tune.h"

namespace flapkit {

/// The flags of `report` (docs/cli.md), as given.
struct ReportOptions {
  std::string data;             ///< --data, the identification record (CSV)
  std::string validate;         ///< --validate, "" none
  int order = 48;               ///< --order of the identified model
  std::string reduce = "12,4";  ///< --reduce, the reduced orders, comma-separated
  std::string band;             ///< --band LO:HI (band-weighted reduction), "" none
  double reference_hz = 0.0;    ///< --reference-hz f_r (required)
  int harmonics = 0;            ///< --harmonics n (required)
  double seconds = 2.0;         ///< --seconds of the simulations
  std::string lift;             ///< --lift record, "" none (no lift and fly stages)
  std::string lift_plant;       ///< --lift-plant, "" the identified model
  std::string u_limit;          ///< --u-limit for lift and fly, "" their default
  double mass_mg = 0.0;         ///< --mass-mg (with --lift)
  /// Passed on to tune as given; tune's parser reads them (a text that is not a number is
  /// refused with tune's message, naming the stage): --min-gm-db, --min-pm-deg,
  /// --min-modulus-margin, --max-notch-db, --notch-half-width-hz (alias --band-hz) and
  /// --max-pole-radius. "" not given.
  std::string min_gm_db, min_pm_deg, min_modulus_margin, max_notch_db, notch_half_width_hz,
      max_pole_radius;
  std::string out;     ///< --out DIR, the report folder
  bool force = false;  ///< --force: replace a folder a previous report wrote
  bool quiet = false;  ///< --quiet: no progress lines

  /// UsageError for what is wrong before any record is read, in this order: --data, --out,
  /// --reference-hz, --harmonics, --order, --seconds, --reduce (a list of orders below
  /// --order), --lift without --mass-mg; then the folder --out (not the working folder or one
  /// holding an input; an existing non-empty one only with --force and only when a report wrote
  /// it) and its parent (exists, writable).
  void Validate() const;
  /// The orders of --reduce; UsageError when it is not a comma-separated list of orders >= 1.
  std::vector<int> ReducedOrders() const;
  /// The tune stage's options: `plant` at --reference-hz for --harmonics, writing `controller`
  /// and `header`, with the flags passed on read as tune's parser reads them. UsageError with
  /// tune's message ("--min-gm-db is 'x': give a number: ... (see 'flapkit help tune')") for a
  /// text that is not a number.
  TuneOptions TuneStageOptions(const std::string& plant, const std::string& controller,
                               const std::string& header) const;
};

/// What `report` ran and wrote: every stage's Outcome, as its typed run returned it. The stages
/// ran in a staging folder next to `out`, so the paths inside the stages' Outcomes (their
/// outputs and plots) name that folder, which is gone: the files are in `out` under the same
/// names.
struct ReportOutcome {
  ReportOptions options;                  ///< as given
  std::string out;                        ///< the report folder (absolute, normal)
  std::string index;                      ///< out/index.html
  std::vector<int> orders;                ///< the reduced orders, as in --reduce
  IdentifyOutcome identify;               ///< the identified model (model_N.json)
  std::vector<ReduceOutcome> reductions;  ///< one per order (model_R.json, hsv_R.svg)
  BodeOutcome bode;                ///< the identified model, reduced ones overlaid (bode.svg)
  std::vector<BodeOutcome> bodes;  ///< one per reduced model
  TuneOutcome tune;                ///< controller.json, afc_controller.h
  AnalyzeOutcome analysis;         ///< the tuned design on the identified model
  std::vector<AnalyzeOutcome> analyses_reduced;  ///< ... on each reduced model
  SimulateOutcome simulation;                    ///< the tuned scheme on the identified model
  /// The same gains in the model-based scheme (controller_model_based.json), driven by each
  /// reduced model (Table I's case 4).
  std::vector<SimulateOutcome> simulations_model_based;
  std::optional<LiftOutcome> lift;  ///< with --lift
  std::optional<FlyOutcome> fly;    ///< with --lift
  /// The stages' names and wall times, in the order they ran (the page's timing table).
  std::vector<std::pair<std::string, double>> stage_seconds;
  double seconds = 0.0;  ///< the whole run, the page and the move into place included
};

/// Validates `options`, runs the stages, writes the page and moves the folder into place.
/// A stage's failure is rethrown naming it ("report: stage 'tune' failed: ..."), with its exit
/// code kept: UsageError (2) or NumericalError (1); nothing is left behind. Prints the stages'
/// warnings (Warn) and, on a terminal, progress lines; nothing on stdout.
ReportOutcome RunReport(const ReportOptions& options);

/// The page (index.html) of `outcome`: the tables, and the figures read from `folder` (where the
/// stages wrote them: the staging folder while the report runs, `outcome.out` afterwards) and
/// embedded as data: URIs.
std::string ReportHtml(const ReportOutcome& outcome, const std::string& folder);

/// The --json object (docs/cli.md, "report").
nlohmann::json ReportJson(const ReportOutcome& outcome);

/// The text: "wrote DIR/index.html (S s)".
std::string ReportText(const ReportOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_REPORT_H_
