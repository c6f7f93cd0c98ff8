// The numerical scale of a data record: exact power-of-two scaling, means and norms that do not
// overflow, and the check that a signal's dynamic range fits in double precision.
//
// A record's sums of squares (the Gram matrices of identification, the norms of validation)
// overflow a double when the samples are near sqrt(DBL_MAX) = 1.34e154 or larger. Scaling by a
// power of two changes no digit of any sample, so the identifiers scale every signal to a largest
// magnitude in [1, 2) and scale the model back (G = (s_y / s_u) G_s), which makes any finite
// record's scale harmless. What no scaling can fix is a dynamic range beyond 1/sqrt(DBL_MIN)
// = 6.7e153 inside one signal: once the largest sample is scaled to 1, the squares of the typical
// ones underflow to zero (and unscaled, the largest one's square overflows). Such a sample is a
// corrupt cell, not a measurement; FindDynamicRangeViolation finds it so that the caller can name
// its data row (1-based sample index: row 1 is the first data row after any header).
#ifndef SYSID_DATA_SCALE_H_
#define SYSID_DATA_SCALE_H_

#include <Eigen/Dense>
#include <string>

namespace sysid {

/// Largest ratio of a sample's magnitude to the median nonzero magnitude of its signal that
/// double precision can hold in sums of squares: 1/sqrt(DBL_MIN), about 6.7e153.
double MaxDynamicRange();

/// A power of two s with max |x| / s in [1, 2) (so s <= 2^1023 for any finite x: no overflow);
/// 1 for an all-zero, empty or non-finite signal. Dividing by s is exact.
double PowerOfTwoScale(const Eigen::VectorXd& x);

/// The mean of x, computed on x / PowerOfTwoScale(x) so that it cannot overflow.
double ScaledMean(const Eigen::VectorXd& x);

/// A sample too large for the signal's dynamic range, if there is one.
struct DynamicRangeViolation {
  long index = -1;       ///< 0-based sample, -1 when none
  double value = 0;      ///< the sample
  double median = 0;     ///< the median nonzero magnitude of the signal
  double ratio = 0;      ///< |value| / median
  bool found() const { return index >= 0; }
};

/// The largest-magnitude sample of x when |x| / (median nonzero |x|) exceeds MaxDynamicRange(),
/// else none. O(N): one vectorised pass for max |x| and the smallest nonzero |x| (NaN samples
/// ignored); the median (and the sample's index) only when max / min nonzero exceeds the limit.
DynamicRangeViolation FindDynamicRangeViolation(const Eigen::VectorXd& x);

/// "u = 1e+300 in data row 1001 is 1.3e+300 times the median magnitude 0.8 of u: ..." (the
/// message the identifiers and ValidateModel throw with; `name` is the signal's name).
std::string DescribeDynamicRangeViolation(const DynamicRangeViolation& v, const std::string& name);

/// Throws std::invalid_argument with DescribeDynamicRangeViolation when x has such a sample.
void CheckDynamicRange(const Eigen::VectorXd& x, const std::string& name);

/// The working copy of a signal: x / s (s = PowerOfTwoScale(x): exact), without its mean when
/// `detrend`.
Eigen::VectorXd ScaledSignal(const Eigen::VectorXd& x, double s, bool detrend);

struct StateSpace;
/// The model of the scaled record u / s_u -> y / s_y, with the same state: B s_u, C / s_y,
/// D s_u / s_y (exact for powers of two).
StateSpace ScaledModel(const StateSpace& model, double su, double sy);

}  // namespace sysid

#endif  // SYSID_DATA_SCALE_H_
