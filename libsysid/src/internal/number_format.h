// Numbers as text, for the libraries' messages and files: one definition of each form, so that
// every message and file writes a number the same way.
//   FormatG(v, digits)   printf's "%.<digits>g" (messages: 6 digits, "0.001", "1e-10", "inf")
//   FormatShortest(v)    the shortest text that reads back to the same double (std::to_chars;
//                        files and JSON: "0.1", "1e+300", "-0")
//   AppendShortest(s, v) the same, appended to s without a temporary (large CSV files)
//   FormatFixed(v, d)    printf's "%.<d>f" (percentages: "0.12")
// Header-only (inline): libafc's sources include it too (libafc/CMakeLists.txt).
#ifndef SYSID_INTERNAL_NUMBER_FORMAT_H_
#define SYSID_INTERNAL_NUMBER_FORMAT_H_

#include <charconv>
#include <cstdio>
#include <string>

namespace sysid::internal {

/// printf's %.<digits>g of v (digits >= 1).
inline std::string FormatG(double v, int digits = 6) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return std::string(buf, n < 0 ? 0 : (n < 63 ? static_cast<size_t>(n) : 63));
}

/// printf's %.<digits>f of v (digits >= 0).
inline std::string FormatFixed(double v, int digits) {
  char buf[512];  // %f of 1e308 has 309 digits before the point
  const int n = std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return std::string(buf, n < 0 ? 0 : (n < 511 ? static_cast<size_t>(n) : 511));
}

/// Appends the shortest round-trip form of v to s.
inline void AppendShortest(std::string& s, double v) {
  char buf[32];  // to_chars' shortest double is at most 24 characters
  s.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

/// The shortest round-trip form of v.
inline std::string FormatShortest(double v) {
  std::string s;
  AppendShortest(s, v);
  return s;
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_NUMBER_FORMAT_H_
