#include "sysid/data_scale.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "sysid/state_space.h"

namespace sysid {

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
  Eigen::Index arg = -1;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double a = std::abs(x(k));
    if (a > max_abs) {
      max_abs = a;
      arg = k;
    }
    if (a > 0 && a < min_abs) min_abs = a;
  }
  const double limit = MaxDynamicRange();
  if (arg < 0 || !(max_abs > limit * min_abs)) return v;  // cheap exit: the range fits
  std::vector<double> mags;
  mags.reserve(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k)
    if (x(k) != 0) mags.push_back(std::abs(x(k)));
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
