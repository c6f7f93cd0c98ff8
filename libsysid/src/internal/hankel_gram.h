// Gram matrices of block-Hankel data matrices, formed from sample cross-products in O(N x rows)
// instead of from the (rows x N) Hankel matrices themselves.
//
// For signals x, y and a Hankel matrix with `rows` rows and `cols` columns,
//   X(a, k) = x(a + k),  Y(b, k) = y(b + k),  0 <= k < cols,
// the Gram matrix is G(a, b) = sum_k x(a + k) y(b + k). Only the first row and column are
// formed by dot products; the rest follows from the exact recursion
//   G(a + 1, b + 1) = G(a, b) - x(a) y(b) + x(a + cols) y(b + cols).
#ifndef SYSID_INTERNAL_HANKEL_GRAM_H_
#define SYSID_INTERNAL_HANKEL_GRAM_H_

#include <Eigen/Dense>

#include "internal/affine_signal.h"

namespace sysid::internal {

/// G(a, b) = sum_{k < cols} x(a + k) y(b + k) for 0 <= a, b < rows. Requires
/// x.size, y.size >= rows - 1 + cols. When `symmetric` (x and y the same signal) only one
/// triangle is computed and mirrored. The signals are read a block at a time into small
/// buffers (scaled and shifted there), so nothing of the record's length is allocated.
Eigen::MatrixXd HankelGram(const AffineSignal& x, const AffineSignal& y, int rows,
                           Eigen::Index cols, bool symmetric = false);

/// The same for plain vectors.
inline Eigen::MatrixXd HankelGram(const Eigen::VectorXd& x, const Eigen::VectorXd& y, int rows,
                                  Eigen::Index cols, bool symmetric = false) {
  return HankelGram(AffineSignal::Of(x), AffineSignal::Of(y), rows, cols, symmetric);
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_HANKEL_GRAM_H_
