// sysid/summary.h
#include "sysid/summary.h"

namespace sysid {

const char* ToString(SummaryStatus status) {
  switch (status) {
    case SummaryStatus::kOk:
      return "ok";
    case SummaryStatus::kNotConverged:
      return "not_converged";
    case SummaryStatus::kInfeasible:
      return "infeasible";
    case SummaryStatus::kFailed:
      return "failed";
  }
  return "failed";
}

Summary MakeSummary(SummaryStatus status, const std::string& message,
                    const std::vector<std::string>& warnings, double seconds) {
  Summary s;
  s.status = status;
  if (status != SummaryStatus::kOk) s.message = message;
  s.warnings = warnings;
  s.seconds = seconds;
  return s;
}

}  // namespace sysid
