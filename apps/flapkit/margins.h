// `flapkit margins LOOP.json`: the options, the typed run and its two renderings (docs/cli.md,
// "margins"). The command file (margins_command.cc) binds the flags into MarginsOptions and
// prints MarginsText or MarginsJson of RunMargins; other code (the report) calls RunMargins.
#ifndef FLAPKIT_MARGINS_H_
#define FLAPKIT_MARGINS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/margins.h"
#include "sysid/state_space.h"

namespace flapkit {

struct MarginsOptions {
  std::string loop;  ///< LOOP.json: the loop gain L (flapkit.statespace/1)

  /// UsageError for an empty path (nothing else can be checked before reading it).
  void Validate() const;
};

struct MarginsOutcome {
  std::string loop_path;  ///< as given
  sysid::StateSpace loop;
  sysid::Margins margins;             ///< status kSuccess (anything else throws NumericalError)
  std::vector<std::string> warnings;  ///< margins.warnings, for the caller to print
};

/// Reads LOOP.json and computes its margins (sysid::ComputeMargins). Throws sysid::InputError
/// for an unreadable file, UsageError when the model itself is unfit (e.g. D = -1), and
/// NumericalError when the margins are not computed reliably. Prints nothing.
MarginsOutcome RunMargins(const MarginsOptions& options);

/// The --json object (docs/cli.md keys) and the text report of `margins`.
nlohmann::json MarginsJson(const MarginsOutcome& outcome);
std::string MarginsText(const MarginsOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_MARGINS_H_
