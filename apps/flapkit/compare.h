// `flapkit compare` in three parts (README "Layout"): its flags' values (CompareOptions), the
// typed run (RunCompare: reads both models, evaluates them on one log grid, writes --csv; prints
// nothing on stdout) and the rendering of its Outcome as the --json object or the text
// (docs/cli.md). The errors are those of compare_command.cc's header comment: relative
// |G_A - G_B| / |G_B| (B is the reference) and absolute |G_A - G_B|.
#ifndef FLAPKIT_COMPARE_H_
#define FLAPKIT_COMPARE_H_

#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace flapkit {

/// The flags of `compare` (docs/cli.md), as given.
struct CompareOptions {
  std::string model_a, model_b;  ///< MODEL.json or mtx:PREFIX; B is the reference
  std::string band;              ///< "LO:HI" Hz, "" none
  std::string from, to, points;  ///< the log grid, as text ("" the default)
  std::string fs;                ///< sample rate of mtx:PREFIX models, as text
  std::string csv;               ///< output, "" none
  bool quiet = false;            ///< no progress lines (mtx: models)

  /// UsageError for flag values wrong before the models are read (the grid's numbers, --band,
  /// --fs, the output rules for --csv).
  void Validate() const;
};

/// One side of the comparison.
struct CompareModel {
  std::string name;  ///< as given on the command line
  std::string kind;  ///< "dense" or "sparse"
  int order = 0;
  double sample_rate_hz = 0;
  bool modal = false;  ///< dense only: FrequencyEvaluator chose the modal path
  double max_pole_radius = std::numeric_limits<double>::quiet_NaN();  ///< dense only
};

/// The largest errors on one grid.
struct CompareErrors {
  double relative = 0, relative_hz = 0;
  double absolute = 0, absolute_hz = 0;
  double rms_relative = 0;  ///< over the grid's points (finite errors only)
};

/// What `compare` found and wrote.
struct CompareOutcome {
  CompareModel a, b;
  double sample_rate_hz = 0, nyquist_hz = 0;
  double from_hz = 0, to_hz = 0;
  long points = 0;
  /// The grid and, at each of its frequencies, both responses (dB, unwrapped degrees) and the
  /// relative error: the --csv columns.
  std::vector<double> hz, db_a, deg_a, db_b, deg_b, relative_error;
  CompareErrors all;
  std::optional<CompareErrors> band;  ///< --band: on a grid of `points` over the band
  double band_lo_hz = 0, band_hi_hz = 0;
  std::string csv;                    ///< written, "" none
  std::vector<std::string> warnings;  ///< for the caller to print ("warnings" in --json)
  double seconds = 0;
};

/// Reads both models, compares them and writes --csv. Throws UsageError, sysid::InputError
/// (exit 2) and NumericalError (exit 1) with the command's messages.
CompareOutcome RunCompare(const CompareOptions& options);

/// The --json object (docs/cli.md, "compare").
nlohmann::json CompareJson(const CompareOutcome& outcome);

/// The text report.
std::string CompareText(const CompareOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_COMPARE_H_
