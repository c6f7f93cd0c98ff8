// flapkit margins LOOP.json [--json]
//
// Margins of the loop gain L (a flapkit.statespace/1 model) in negative feedback, closed loop
// 1/(1 + L): docs/cli.md ("margins" row and "Definitions used throughout"), method in
// docs/margins.md and sysid/margins.h. Options, typed run and rendering: flapkit/margins.h.
#include <iostream>
#include <memory>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/margins.h"
#include "flapkit/margins_report.h"

namespace flapkit {

void MarginsOptions::Validate() const {
  if (loop.empty()) throw UsageError("loop is empty: give LOOP.json (flapkit.statespace/1)");
}

MarginsOutcome RunMargins(const MarginsOptions& options) {
  options.Validate();
  MarginsOutcome out;
  WarningsOnError warn_on_error(&out.warnings);
  out.loop_path = options.loop;
  out.loop = sysid::ReadStateSpace(options.loop);
  try {
    out.margins = sysid::ComputeMargins(out.loop);
  } catch (const std::invalid_argument& e) {
    // The model itself is the problem (e.g. D = -1): name the file.
    throw UsageError(options.loop + ": " + e.what());
  }
  out.warnings = out.margins.warnings;
  if (!out.margins.summary.ok()) {
    throw NumericalError(options.loop + ": margins not computed reliably (" +
                         std::string(sysid::ToString(out.margins.status)) +
                         "): " + out.margins.message);
  }
  return out;
}

nlohmann::json MarginsJson(const MarginsOutcome& outcome) {
  return MarginsJson(outcome.margins, outcome.loop);
}

std::string MarginsText(const MarginsOutcome& outcome) {
  return MarginsText(outcome.margins, outcome.loop, "loop: " + outcome.loop_path);
}

namespace margins_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<MarginsOptions>* flags) {
  sub->add_option("loop", flags->options.loop, "Loop gain L (flapkit.statespace/1 JSON)")
      ->required();
  AddJsonFlag(sub, flags);
}

// The renderings of the Outcome, of the overloads (margins_report.h renders the Margins).
constexpr nlohmann::json (*kJson)(const MarginsOutcome&) = &MarginsJson;
constexpr std::string (*kText)(const MarginsOutcome&) = &MarginsText;

const bool kRegistered = RegisterRendered<&Flags, &RunMargins, kJson, kText>(
    40, "margins",
    "Gain, phase, modulus and delay margins of a loop gain L (flapkit.statespace/1) in negative "
    "feedback, 1/(1 + L), with closed-loop stability");

}  // namespace
}  // namespace margins_command
}  // namespace flapkit
