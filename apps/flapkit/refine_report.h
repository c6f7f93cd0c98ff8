// `identify --refine`: its flags as sysid::RefineOptions, and its report (the `refine` JSON
// object of the summary and of the model's provenance, and the summary's lines; docs/cli.md).
#ifndef FLAPKIT_REFINE_REPORT_H_
#define FLAPKIT_REFINE_REPORT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "sysid/refine.h"

namespace flapkit {

/// The options of `--refine [--noise-model] [--refine-iterations N]`; `iterations` is the flag's
/// text ("" when not given). Throws UsageError (exit 2) for a bad count, or for --noise-model or
/// --refine-iterations without --refine.
sysid::RefineOptions RefineOptionsFromFlags(bool refine, bool noise_model,
                                            const std::string& iterations, bool allow_unstable,
                                            bool detrend);

/// The `refine` object: the options, status, iterations, costs, fits, K, time.
nlohmann::json RefineJson(const sysid::RefineResult& r, const sysid::RefineOptions& o);

/// The summary's lines (each ending in '\n').
std::string RefineText(const sysid::RefineResult& r);

}  // namespace flapkit

#endif  // FLAPKIT_REFINE_REPORT_H_
