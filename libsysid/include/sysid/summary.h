// The one outcome summary of every library result (issue 17, item 6), after Ceres's
// Solver::Summary: how the computation ended (status), why in one line (message), what the
// caller should know although it succeeded (warnings), and its wall time (seconds).
//
// Every result struct of libsysid and libafc embeds one as `summary` (IdentifyResult,
// ArxResult, RefineResult, ReduceResult, SparseReduceResult, Margins, afc::Analysis,
// afc::TuneResult, afc::SimulationResult, afc::FlightResult, afc::LiftPlan), filled by the
// library from the result's own fields (its older status enum, `converged` or `feasible`, its
// `message`, `warnings` and `seconds`, which stay as they are), so that a caller can judge any
// result the same way:
//
//   const sysid::ReduceResult r = sysid::ReduceModel(sys, options);
//   if (!r.summary.ok()) Fail(r.summary.message);
//   for (const std::string& w : r.summary.warnings) Note(w);
//
// Caller mistakes (invalid options, wrong sizes, NaN) are not statuses: they throw
// std::invalid_argument (docs/architecture.md, "One result shape").
#ifndef SYSID_SUMMARY_H_
#define SYSID_SUMMARY_H_

#include <string>
#include <vector>

namespace sysid {

enum class SummaryStatus {
  kOk,            ///< the result holds what was asked (warnings may still say something)
  kNotConverged,  ///< an iteration stopped at its budget or without improving: see message
  kInfeasible,    ///< the computation ran, but no result meets the requirements (tune, lift)
  kFailed,        ///< a numerical failure: the result's main output is not valid
};

/// "ok", "not_converged", "infeasible", "failed".
const char* ToString(SummaryStatus status);

struct Summary {
  SummaryStatus status = SummaryStatus::kOk;
  std::string message;                ///< empty when kOk; else what went wrong, one line
  std::vector<std::string> warnings;  ///< the result's warnings (the same as its `warnings`)
  double seconds = 0.0;               ///< wall time of the call

  bool ok() const { return status == SummaryStatus::kOk; }
};

/// The summary of a result: `message` is kept only when status is not kOk (a kOk result has no
/// message, as Summary::message says).
Summary MakeSummary(SummaryStatus status, const std::string& message,
                    const std::vector<std::string>& warnings, double seconds);

}  // namespace sysid

#endif  // SYSID_SUMMARY_H_
