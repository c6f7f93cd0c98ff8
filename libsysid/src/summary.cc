// sysid/summary.h
#include "sysid/summary.h"

#include "internal/enum_name.h"

namespace sysid {

const char* ToString(SummaryStatus status) {
  static constexpr const char* kNames[] = {"ok", "not_converged", "infeasible", "failed"};
  return internal::EnumName<SummaryStatus::kFailed>(status, kNames, "failed");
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
