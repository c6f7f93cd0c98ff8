// The number parsers of the flags (--fs, --band, --u-limit, lists such as --indices 1,2,3 and
// forms such as --path HEIGHT_M:SECONDS): each takes the whole text or throws UsageError with
// the command's message. Header-only: each is a few lines.
#ifndef FLAPKIT_NUMBER_FLAGS_H_
#define FLAPKIT_NUMBER_FLAGS_H_

#include <charconv>
#include <cmath>
#include <cstddef>
#include <exception>
#include <functional>
#include <limits>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "flapkit/errors.h"

namespace flapkit {

/// `text` as a finite decimal number (std::stod, the whole text); false otherwise.
inline bool ParseFinite(const std::string& text, double* v) {
  try {
    size_t pos = 0;
    *v = std::stod(text, &pos);
    return pos == text.size() && std::isfinite(*v);
  } catch (const std::exception&) {
    return false;
  }
}

/// A positive finite number, or UsageError "FLAG is 'TEXT': give WHAT".
inline double ParsePositive(const std::string& flag, const std::string& text,
                            const std::string& what) {
  double v = 0;
  if (ParseFinite(text, &v) && v > 0.0) return v;
  throw UsageError(flag + " is '" + text + "': give " + what);
}

/// "LO:HI" in Hz (--band), two finite numbers; UsageError otherwise.
inline std::pair<double, double> ParseBandHz(const std::string& text) {
  const auto colon = text.find(':');
  double lo = 0, hi = 0;
  if (colon == std::string::npos || !ParseFinite(text.substr(0, colon), &lo) ||
      !ParseFinite(text.substr(colon + 1), &hi)) {
    throw UsageError("--band is '" + text + "': give LO:HI in Hz, e.g. --band 50:500");
  }
  return {lo, hi};
}

/// `part` as a finite number (std::from_chars, the whole text); false otherwise.
inline bool FromCharsFinite(const std::string& part, double* v) {
  const auto r = std::from_chars(part.data(), part.data() + part.size(), *v);
  return !part.empty() && r.ec == std::errc() && r.ptr == part.data() + part.size() &&
         std::isfinite(*v);
}

/// --u-limit U|none: a positive number, or "none" (no input limit: +infinity). UsageError
/// naming `flag` otherwise.
inline double ParseULimit(const std::string& text, const std::string& flag) {
  if (text == "none") return std::numeric_limits<double>::infinity();
  double v = 0;
  if (!FromCharsFinite(text, &v) || !(v > 0)) {
    throw UsageError(flag + " is '" + text + "': give a limit > 0, or none (no limit)");
  }
  return v;
}

/// `s` split at `separator` into numbers, each finite and the whole of its part
/// (std::from_chars); UsageError(not_a_number(part)) for the first part that is not one.
inline std::vector<double> ParseNumbers(
    const std::string& s, char separator,
    const std::function<std::string(const std::string&)>& not_a_number) {
  std::vector<double> out;
  size_t pos = 0;
  while (true) {
    const size_t end = s.find(separator, pos);
    const std::string part =
        s.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    double v = 0;
    if (!FromCharsFinite(part, &v)) throw UsageError(not_a_number(part));
    out.push_back(v);
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  return out;
}

/// "a:b[:c]" -> the numbers, between `min` and `max` of them, each finite; UsageError otherwise,
/// starting with `what` (the flag and its expected form, e.g. "--path expects HEIGHT_M:SECONDS").
inline std::vector<double> SplitNumbers(const std::string& s, size_t min, size_t max,
                                        const std::string& what) {
  const std::vector<double> out = ParseNumbers(s, ':', [&](const std::string& part) {
    return what + ": \"" + s + "\" has \"" + part + "\", which is not a number";
  });
  if (out.size() < min || out.size() > max) throw UsageError(what + ": \"" + s + "\"");
  return out;
}

}  // namespace flapkit

#endif  // FLAPKIT_NUMBER_FLAGS_H_
