// The margins report shared by `flapkit margins` and `flapkit analyze` (docs/margins.md).
#ifndef FLAPKIT_MARGINS_REPORT_H_
#define FLAPKIT_MARGINS_REPORT_H_

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "sysid/margins.h"
#include "sysid/state_space.h"

namespace flapkit {

/// A number, or null when absent or not finite.
nlohmann::json OptionalNumber(const std::optional<double>& v);

/// The `margins` command's JSON keys (docs/cli.md) for the loop gain L.
nlohmann::json MarginsJson(const sysid::Margins& m, const sysid::StateSpace& L);

/// The human-readable report; `title` starts its first line (e.g. "loop: FILE").
std::string MarginsText(const sysid::Margins& m, const sysid::StateSpace& L,
                        const std::string& title);

}  // namespace flapkit

#endif  // FLAPKIT_MARGINS_REPORT_H_
