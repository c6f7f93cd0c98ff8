// flapkit margins LOOP.json [--json]
//
// Margins of the loop gain L (a flapkit.statespace/1 model) in negative feedback, closed loop
// 1/(1 + L): docs/cli.md ("margins" row and "Definitions used throughout"), method in
// docs/margins.md and sysid/margins.h.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/common.h"
#include "flapkit/margins_report.h"
#include "sysid/margins.h"

namespace flapkit {
namespace margins_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct MarginsFlags {
  std::string loop;
  bool json = false;
};

int RunMargins(const MarginsFlags& f) {
  const sysid::StateSpace L = sysid::ReadStateSpace(f.loop);
  sysid::Margins m;
  try {
    m = sysid::ComputeMargins(L);
  } catch (const std::invalid_argument& e) {
    // The model itself is the problem (e.g. D = -1): name the file.
    std::string what = e.what();
    const std::string prefix = "ComputeMargins: ";
    if (what.compare(0, prefix.size(), prefix) == 0) what = what.substr(prefix.size());
    throw UsageError(f.loop + ": " + what);
  }
  for (const std::string& w : m.warnings) Warn(w);
  if (m.status != sysid::MarginsStatus::kSuccess) {
    throw NumericalError(f.loop + ": margins not computed reliably (" +
                         std::string(sysid::ToString(m.status)) + "): " + m.message);
  }
  if (f.json) {
    PrintJson(MarginsJson(m, L));
  } else {
    std::cout << MarginsText(m, L, "loop: " + f.loop);
  }
  return 0;
}

Command AddMarginsCommand(CLI::App& root) {
  auto flags = std::make_shared<MarginsFlags>();
  CLI::App* sub = root.add_subcommand(
      "margins",
      "Gain, phase, modulus and delay margins of a loop gain L (flapkit.statespace/1) in "
      "negative feedback, 1/(1 + L), with closed-loop stability");
  sub->add_option("loop", flags->loop, "Loop gain L (flapkit.statespace/1 JSON)")->required();
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunMargins(*flags); }};
}

static const bool kRegistered = RegisterCommand(40, &AddMarginsCommand);

}  // namespace
}  // namespace margins_command
}  // namespace flapkit
