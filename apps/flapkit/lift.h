// `flapkit lift`: the options, the typed run and its two renderings (docs/cli.md, "lift";
// docs/lift_and_flight.md). Two modes: LIFT.csv with --plant and --target-mg (the lookup lines
// of Fig. 17 and the feasibility of Table II of [PerezArancibia2011]), or --force FORCE.csv
// (eq. (2) on a raw force record). lift_command.cc binds the flags into LiftOptions and prints
// LiftText or LiftJson of RunLift; the run is in lift_run.cc.
#ifndef FLAPKIT_LIFT_H_
#define FLAPKIT_LIFT_H_

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "afc/lift.h"

namespace flapkit {

struct LiftOptions {
  std::string lift;                 ///< LIFT.csv (frequency_hz,amplitude,lift_mg), the lookup mode
  std::string plant;                ///< --plant MODEL.json, with LIFT.csv
  std::string force;                ///< --force FORCE.csv: eq. (2) mode
  std::string csv;                  ///< --csv / -o, with --force: k,force_mg,average_mg
  std::string plot;                 ///< --plot FILE.svg|png
  std::optional<double> target_mg;  ///< --target-mg, lift per wing
  std::string u_limit = "1";        ///< --u-limit U|none
  int wings = 2;                    ///< --wings
  long nl = 1000;                   ///< --nl: N_L of eq. (2), samples

  /// The checks before any file is read: the mode's required flags and ranges, the outputs
  /// (writable, not an input, not given twice). Throws UsageError with today's messages.
  void Validate() const;
};

struct LiftOutcome {
  bool force_mode = false;  ///< --force: the eq. (2) fields; else the lookup fields
  // Eq. (2) on a force record (force_mode).
  long nl = 0, samples = 0;
  Eigen::VectorXd full_average;  ///< the moving average over the full windows k >= N_L - 1
  // The lookup (Fig. 17, Table II).
  afc::LiftRecord record;
  afc::LiftLines lines;
  afc::LiftPlan plan;  ///< plan.recommended_hz is set (an infeasible target throws)
  double target_mg = 0.0;
  double u_limit = 1.0;  ///< +infinity for --u-limit none
  int wings = 2;
  // Both.
  std::vector<std::string> outputs, plots;  ///< files written
  std::vector<std::string> warnings;        ///< lines.warnings then plan.warnings
};

/// Validates `options`, reads the inputs, computes and writes --csv / --plot; prints nothing.
/// Throws UsageError (bad flags or inputs), sysid::InputError (a file), NumericalError (an
/// infeasible target: exit 1).
LiftOutcome RunLift(const LiftOptions& options);

/// The --json object and the text of `lift` (docs/cli.md).
nlohmann::json LiftJson(const LiftOutcome& outcome);
std::string LiftText(const LiftOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_LIFT_H_
