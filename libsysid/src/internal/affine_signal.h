// A record's signal as the identification sees it, without a copy: x(k) / s - m, with s the
// power of two of data_scale.h (so the division is exact, and equal to a multiplication by
// 1 / s) and m the mean removed by detrending (0 without). The identification and validation
// used to copy u / s_u - m_u and y / s_y - m_y into new vectors: two more arrays of the
// record's length, which at 20,000,000 samples were 320 MB beyond the data (docs/
// identification.md, "Speed and memory").
#ifndef SYSID_INTERNAL_AFFINE_SIGNAL_H_
#define SYSID_INTERNAL_AFFINE_SIGNAL_H_

#include <Eigen/Dense>

namespace sysid::internal {

struct AffineSignal {
  const double* x = nullptr;
  Eigen::Index size = 0;
  double inv_scale = 1.0;  // 1 / s, a power of two
  double offset = 0.0;     // m

  double operator()(Eigen::Index k) const { return x[k] * inv_scale - offset; }

  /// Values begin .. begin + count - 1 into out.
  void CopyTo(Eigen::Index begin, Eigen::Index count, double* out) const {
    const double* p = x + begin;
    for (Eigen::Index k = 0; k < count; ++k) out[k] = p[k] * inv_scale - offset;
  }

  /// The signal itself.
  static AffineSignal Of(const Eigen::VectorXd& v) { return {v.data(), v.size(), 1.0, 0.0}; }

  /// v / s, minus the mean of v / s when `detrend` (the mean computed as Eigen computes the
  /// mean of the scaled vector, so that the values are those of the copy it replaces).
  static AffineSignal Scaled(const Eigen::VectorXd& v, double s, bool detrend) {
    AffineSignal a{v.data(), v.size(), 1.0 / s, 0.0};
    if (detrend && v.size() > 0) a.offset = (v.array() * a.inv_scale).mean();
    return a;
  }
};

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_AFFINE_SIGNAL_H_
