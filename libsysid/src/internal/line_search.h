// One-dimensional searches shared by the library's refinements: header-only templates on a
// callable f(double) -> double.
//   GoldenSectionMaximum  golden-section search for a maximum of a unimodal f on [a, b]
//                         (J. Kiefer, "Sequential minimax search for a maximum", Proc. AMS 4,
//                         1953): the sparse peak of SummarizeSparseResponse.
#ifndef SYSID_INTERNAL_LINE_SEARCH_H_
#define SYSID_INTERNAL_LINE_SEARCH_H_

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sysid::internal {

/// Golden-section search for the maximum of f on [*a, *b]: at most `max_steps` steps, each
/// shrinking the bracket by (sqrt(5) - 1) / 2 = 0.618 with one evaluation, stopping early when
/// the bracket is 4 ulps of *b wide. Returns (x, f(x)) for the better of the two inner points;
/// on return [*a, *b] is the final bracket and *evaluations has been increased by the number of
/// evaluations (2 + steps).
template <typename F>
std::pair<double, double> GoldenSectionMaximum(const F& f, double* a, double* b, int max_steps,
                                               int* evaluations) {
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = *a, hi = *b;
  double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  *evaluations += 2;
  for (int i = 0; i < max_steps && hi - lo > 4 * std::numeric_limits<double>::epsilon() * hi; ++i) {
    if (f1 > f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - golden * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + golden * (hi - lo);
      f2 = f(x2);
    }
    ++*evaluations;
  }
  *a = lo;
  *b = hi;
  return {f1 > f2 ? x1 : x2, std::max(f1, f2)};
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_LINE_SEARCH_H_
