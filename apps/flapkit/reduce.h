// `flapkit reduce` in three parts (README "Layout"): its flags' values (ReduceOptions), the typed
// run (RunReduce: reads the model, reduces it, writes -o and --plot; prints nothing on stdout)
// and the rendering of its Outcome as the --json object or the text (docs/cli.md). Two kinds of
// model: a flapkit.statespace/1 file (balanced truncation, sysid/balanced_truncation.h) or
// --mtx PREFIX, a sparse descriptor model (low-rank balanced truncation, sysid/sparse_model.h).
#ifndef FLAPKIT_REDUCE_H_
#define FLAPKIT_REDUCE_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sysid/balanced_truncation.h"
#include "sysid/sparse_model.h"

namespace flapkit {

/// The flags of `reduce` (docs/cli.md), as given.
struct ReduceOptions {
  std::string model;  ///< MODEL.json, or "" with `mtx`
  int order = 0;      ///< --order R, the states to keep
  bool order_given = false;
  std::string method = "balanced";  ///< balanced or matchdc
  std::string band;                 ///< "LO:HI" Hz, "" none
  std::string out, plot;            ///< -o, --plot ("" none)
  bool normalize_dc = false;
  bool quiet = false;  ///< no progress lines (--mtx)
  /// --mtx PREFIX and its flags, as text ("" not given).
  std::string mtx, fs, tolerance, max_iterations, shifts;

  /// UsageError for flag values wrong before the model is read (MODEL.json or --mtx, exactly
  /// one; --order; --method; --band; the --mtx flags; the output rules for -o and --plot).
  void Validate() const;
};

/// What `reduce` found and wrote.
struct ReduceOutcome {
  bool sparse = false;                               ///< --mtx
  std::string source;                                ///< MODEL.json or the --mtx PREFIX
  std::string method;                                ///< --method (dense)
  int order = 0;                                     ///< --order
  int full_order = 0;                                ///< the model's states
  std::optional<std::pair<double, double>> band_hz;  ///< --band (dense)
  /// The dense reduction (its model as written: provenance, --normalize-dc).
  sysid::ReduceResult dense;
  double full_dc_gain = 0;  ///< G(1) of the full model (NaN when a sparse solve fails)
  /// The sparse reduction (--mtx), its model as written, and its settings.
  sysid::SparseReduceResult reduced_sparse;
  double sample_rate_hz = 0;  ///< --fs (sparse)
  bool identity_E = false;
  double tolerance = 0;
  int max_iterations = 0;
  std::string output, plot;           ///< written, "" none
  std::vector<std::string> warnings;  ///< for the caller to print ("warnings" in --json)
};

/// Reads the model, reduces it and writes the outputs. Throws UsageError, sysid::InputError
/// (exit 2) and NumericalError (exit 1) with the command's messages.
ReduceOutcome RunReduce(const ReduceOptions& options);

/// RunReduce's path for --mtx PREFIX (reduce_sparse.cc), after the model flags' check:
/// CheckSparseReduce is its part of ReduceOptions::Validate (the --mtx flags and the output
/// rules), RunSparseReduce its run (the Outcome's sparse fields).
void CheckSparseReduce(const ReduceOptions& options);
ReduceOutcome RunSparseReduce(const ReduceOptions& options);

/// The --json object (docs/cli.md, "reduce").
nlohmann::json ReduceJson(const ReduceOutcome& outcome);

/// The text report.
std::string ReduceText(const ReduceOutcome& outcome);

/// The LR-ADI iteration's keys of both the --json object and the reduced model's provenance:
/// "iterations", "residuals" and "ranks" (each {"controllability", "observability"}) and
/// "shifts" (their number).
nlohmann::json AdiJson(const sysid::LowRankAdiSummary& adi);

}  // namespace flapkit

#endif  // FLAPKIT_REDUCE_H_
