// The C99 header `flapkit tune --header FILE.h` writes for a real-time target: the tuned
// parameters as an `afc_rt_params` initializer for libafc/rt/afc_rt.{h,c}, plus the
// precomputed oscillator coefficients cos/sin(w_i) and cos/sin(phi_i).
#ifndef AFC_CONTROLLER_HEADER_H_
#define AFC_CONTROLLER_HEADER_H_

#include <string>

#include "afc/config.h"

namespace afc {

/// The header's text. `prefix` names the symbols (a C identifier, e.g. "flapkit_afc"): the
/// header defines `static const afc_rt_params PREFIX_params` and the macros PREFIX_SAMPLE_RATE_HZ,
/// _REFERENCE_HZ, _SAMPLES_PER_CYCLE, _HARMONICS, _U_LIMIT and the array initializers _PHI_RAD,
/// _COS_W, _SIN_W (PREFIX upper-cased). Numbers are written with 17
/// significant digits (they read back to the same doubles). `comment` is put at the top.
/// Throws std::invalid_argument when `prefix` is not a C identifier or the config has more
/// harmonics than AFC_RT_MAX_HARMONICS (32).
std::string ControllerHeader(const AfcConfig& config, const std::string& prefix,
                             const std::string& comment);

/// True when `s` is a C identifier (letters, digits and '_', not starting with a digit; ASCII).
bool IsCIdentifier(const std::string& s);

}  // namespace afc

#endif  // AFC_CONTROLLER_HEADER_H_
