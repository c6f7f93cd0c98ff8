// `flapkit identify` in three parts (README "Layout"): its flags' values (IdentifyOptions), the
// typed run (RunIdentify: reads the records, identifies, validates, writes -o; prints nothing on
// stdout) and the rendering of its Outcome as the --json object or the text (docs/cli.md).
#ifndef FLAPKIT_IDENTIFY_H_
#define FLAPKIT_IDENTIFY_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sysid/csv.h"
#include "sysid/mat_file.h"
#include "sysid/refine.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"

namespace flapkit {

/// The flags of `identify` (docs/cli.md), as given.
struct IdentifyOptions {
  std::string data;              ///< the identification record (CSV, or MAT when it ends in .mat)
  std::string order;             ///< N, MIN:MAX (a scan) or "auto"; "" not given
  std::string method = "cva";    ///< n4sid, moesp, cva or arx
  std::string projection;        ///< "" or auto, gram, lq
  int horizon = 0;               ///< 0: the default
  int na = -1, nb = -1, nk = 1;  ///< ARX; -1: not given
  std::string validate;          ///< validation record, "" none
  std::string out;               ///< -o, "" none
  /// CSV columns (input_column, output_column, time_column; the other fields are set from
  /// `fs`) and MAT variables (input_var, output_var, time_var).
  sysid::CsvOptions csv;
  sysid::MatOptions mat;
  double fs = 0;  ///< --fs, 0: from the time column
  bool no_detrend = false;
  bool allow_unstable = false;
  bool normalize_dc = false;
  bool refine = false, noise_model = false;
  std::string refine_iterations;  ///< "" not given

  /// UsageError for flag values wrong before any input is read (--method, --order, the ARX
  /// flags, --horizon, the refine flags, --projection, the output rules for -o, the CSV and MAT
  /// options), with the message the command prints.
  void Validate() const;
};

/// One row of an order scan's table (--order MIN:MAX).
struct IdentifyScanRow {
  int order = 0;
  double fit = 0, fit_x0 = 0;  ///< on the validation record, else on the identification record
  double mdl = 0;              ///< on the identification record
  bool stable = false;
  int reflected = 0;
  bool failed = false;
  std::string message;
};

/// What `identify` found and wrote.
struct IdentifyOutcome {
  std::string data, validate;  ///< the records' paths as given
  std::string output;          ///< the model file written, "" none
  sysid::StateSpace model;     ///< as written: with its provenance, normalized with --normalize-dc
  std::string method;          ///< n4sid, moesp, cva or arx
  bool arx = false;
  int na = 0, nb = 0, nk = 0;  ///< ARX only
  int order = 0;
  bool order_auto = false;          ///< --order auto (the singular-value gap)
  Eigen::VectorXd singular_values;  ///< subspace methods
  int horizon = 0;                  ///< subspace methods
  sysid::SubspaceProjection projection = sysid::SubspaceProjection::kGram;
  bool stabilized = false;
  int reflected_poles = 0;
  double max_pole_radius_before = 0;  ///< before stabilization
  double max_pole_radius = 0;         ///< of the model
  bool stable = false;
  long samples = 0;  ///< of the identification record
  double sample_rate_hz = 0;
  int input_index = 0, output_index = 0;  ///< 1-based columns of u and y
  sysid::FitBasis fit_basis = sysid::FitBasis::kZeroState;
  sysid::ValidationReport report;  ///< on the validation record, else the identification record
  std::optional<sysid::RefineResult> refine;  ///< --refine
  sysid::RefineOptions refine_options;
  bool scan = false;  ///< --order MIN:MAX
  int scan_min = 0, scan_max = 0;
  std::vector<IdentifyScanRow> scan_rows;
  double fit_tolerance = 0;  ///< the scan's rule with --validate (points of fit_percent_x0)
  bool normalized_dc = false;
  double dc_normalization_factor = 1.0, dc_gain_before = 0;
  std::vector<std::string> identify_warnings;  ///< the identifier's ("warnings" in --json)
  std::vector<std::string> warnings;           ///< every warning, in order, for the caller to print
  double seconds = 0;                          ///< identification
  double total_seconds = 0;                    ///< the whole run
};

/// Reads the records, identifies, validates and writes -o. Throws UsageError, sysid::InputError
/// (bad input, exit 2) and NumericalError (exit 1) with the command's messages.
IdentifyOutcome RunIdentify(const IdentifyOptions& options);

/// The --json object (docs/cli.md, "identify").
nlohmann::json IdentifyJson(const IdentifyOutcome& outcome);

/// The text report.
std::string IdentifyText(const IdentifyOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_IDENTIFY_H_
