// The frequency grid recipe over [0, pi] rad/sample that ComputeMargins (margins.cc, step 2)
// and the AFC tuner's loop grid (libafc/src/tune.cc, GridLoop) share (issue 17, item 5): a
// linear base grid, a logarithmic one for the low frequencies, and geometric offsets around
// each critical frequency (a pole near or on the unit circle), where the response changes on
// the scale of the pole's distance from the circle (sysid/margins.h, "Method"). Each caller
// passes its own numbers. (The tuner writes its logarithmic points as a power, pow(pi / from,
// k / (n - 1)), not as AppendLogGrid's exponential: the two differ in the last bit at most
// points, and the tuner's grid, hence its designs, stay what they were.)
// Header-only (inline): libafc's sources include it too (libafc/CMakeLists.txt).
#ifndef SYSID_INTERNAL_FREQUENCY_GRID_H_
#define SYSID_INTERNAL_FREQUENCY_GRID_H_

#include <algorithm>
#include <cmath>
#include <vector>

namespace sysid::internal {

/// Appends 0, pi and the linear grid pi k / points, k = 1 .. points - 1 (unsorted).
inline void AppendLinearGrid(int points, std::vector<double>* w) {
  w->push_back(0.0);
  w->push_back(M_PI);  // exactly: pi k / k need not round back to pi
  for (int k = 1; k < points; ++k) w->push_back(M_PI * k / points);
}

/// Appends log_points points from log_from to pi in geometric progression,
/// log_from exp(ln(pi / log_from) k / (log_points - 1)), k = 0 .. log_points - 1.
inline void AppendLogGrid(double log_from, int log_points, std::vector<double>* w) {
  const double log_span = std::log(M_PI / log_from);
  for (int k = 0; k < log_points; ++k) {
    w->push_back(log_from * std::exp(log_span * k / (log_points - 1)));
  }
}

/// Appends centre - d and centre + d, those inside (0, pi), for d = first, first ratio,
/// first ratio^2, ... below last (ratio > 1).
inline void AppendAround(double centre, double first, double last, double ratio,
                         std::vector<double>* w) {
  for (double d = first; d < last; d *= ratio) {
    if (centre - d > 0) w->push_back(centre - d);
    if (centre + d < M_PI) w->push_back(centre + d);
  }
}

/// Sorts the grid and removes repeated frequencies.
inline void SortUnique(std::vector<double>* w) {
  std::sort(w->begin(), w->end());
  w->erase(std::unique(w->begin(), w->end()), w->end());
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_FREQUENCY_GRID_H_
