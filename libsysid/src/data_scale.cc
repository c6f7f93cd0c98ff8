#include "sysid/data_scale.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "sysid/state_space.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sysid {
namespace {

// The largest |x_k| (0 when there is none above 0) and the smallest |x_k| above 0 (infinity when
// there is none), NaN samples ignored: the same two numbers as the loop
//   a = |x_k|; if (a > max) max = a; if (a > 0 && a < min) min = a;
// in one vectorised pass (SSE2, the x86-64 baseline): maxpd(a, max) returns its second operand
// when the first is NaN, and so does minpd, in which a zero sample enters as infinity. max and min
// are exact operations, so the order of the lanes changes nothing.
void MagnitudeRange(const double* x, Eigen::Index n, double* max_abs, double* min_abs) {
  double mx = 0, mn = INFINITY;
  Eigen::Index k = 0;
#if defined(__SSE2__)
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d zero = _mm_setzero_pd();
  const __m128d inf = _mm_set1_pd(INFINITY);
  __m128d mx0 = zero, mx1 = zero, mn0 = inf, mn1 = inf;  // two accumulators: no stall on one
  auto step = [&](__m128d v, __m128d* hi, __m128d* lo) {
    const __m128d a = _mm_andnot_pd(sign, v);  // |v|
    *hi = _mm_max_pd(a, *hi);                  // NaN in a: *hi kept
    // A zero becomes infinity (0 | the bits of inf); NaN stays NaN, and minpd(NaN, lo) is lo.
    *lo = _mm_min_pd(_mm_or_pd(a, _mm_and_pd(_mm_cmpeq_pd(a, zero), inf)), *lo);
  };
  for (; k + 4 <= n; k += 4) {
    step(_mm_loadu_pd(x + k), &mx0, &mn0);
    step(_mm_loadu_pd(x + k + 2), &mx1, &mn1);
  }
  const __m128d hi = _mm_max_pd(mx0, mx1), lo = _mm_min_pd(mn0, mn1);
  double h[2], l[2];
  _mm_storeu_pd(h, hi);
  _mm_storeu_pd(l, lo);
  mx = std::max(h[0], h[1]);
  mn = std::min(l[0], l[1]);
#endif
  for (; k < n; ++k) {
    const double a = std::abs(x[k]);
    if (a > mx) mx = a;
    if (a > 0 && a < mn) mn = a;
  }
  *max_abs = mx;
  *min_abs = mn;
}

}  // namespace

double MaxDynamicRange() { return 1.0 / std::sqrt(DBL_MIN); }

double PowerOfTwoScale(const Eigen::VectorXd& x) {
  if (x.size() == 0) return 1.0;
  const double m = x.cwiseAbs().maxCoeff();
  if (!(m > 0) || !std::isfinite(m)) return 1.0;
  int e = 0;
  std::frexp(m, &e);  // m = f 2^e, f in [0.5, 1): m / 2^(e-1) in [1, 2), and e - 1 <= 1023
  return std::ldexp(1.0, e - 1);
}

double ScaledMean(const Eigen::VectorXd& x) {
  if (x.size() == 0) return 0.0;
  const double s = PowerOfTwoScale(x);
  return (x / s).mean() * s;
}

DynamicRangeViolation FindDynamicRangeViolation(const Eigen::VectorXd& x) {
  DynamicRangeViolation v;
  const Eigen::Index n = x.size();
  double max_abs = 0, min_abs = INFINITY;
  MagnitudeRange(x.data(), n, &max_abs, &min_abs);
  const double limit = MaxDynamicRange();
  // Cheap exit: no sample above 0, or the range fits.
  if (!(max_abs > 0) || !(max_abs > limit * min_abs)) return v;
  Eigen::Index arg = 0;  // the first sample of the largest magnitude
  while (!(std::abs(x(arg)) == max_abs)) ++arg;
  std::vector<double> mags;
  mags.reserve(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k)
    if (x(k) != 0 && !std::isnan(x(k))) mags.push_back(std::abs(x(k)));  // NaN: no magnitude
  std::nth_element(mags.begin(), mags.begin() + mags.size() / 2, mags.end());
  const double median = mags[mags.size() / 2];
  if (!(max_abs > limit * median)) return v;
  v.index = arg;
  v.value = x(arg);
  v.median = median;
  v.ratio = max_abs / median;
  return v;
}

std::string DescribeDynamicRangeViolation(const DynamicRangeViolation& v, const std::string& name) {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s = %.6g in data row %ld is %.3g times the median magnitude %.6g of %s: "
                "beyond %.3g times its typical sample, a signal's sums of squares overflow "
                "double precision at any scaling (a corrupt cell? fix or remove this row)",
                name.c_str(), v.value, v.index + 1, v.ratio, v.median, name.c_str(),
                MaxDynamicRange());
  return buf;
}

void CheckDynamicRange(const Eigen::VectorXd& x, const std::string& name) {
  if (const DynamicRangeViolation v = FindDynamicRangeViolation(x); v.found()) {
    throw std::invalid_argument(DescribeDynamicRangeViolation(v, name));
  }
}

Eigen::VectorXd ScaledSignal(const Eigen::VectorXd& x, double s, bool detrend) {
  Eigen::VectorXd v = x / s;
  if (detrend) v.array() -= v.mean();
  return v;
}

StateSpace ScaledModel(const StateSpace& model, double su, double sy) {
  StateSpace scaled = model;
  scaled.B *= su;
  scaled.C /= sy;
  scaled.D = model.D * su / sy;
  return scaled;
}

}  // namespace sysid
