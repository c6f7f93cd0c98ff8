#include "internal/hankel_gram.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "internal/lagged_products.h"

namespace sysid::internal {

Eigen::MatrixXd HankelGram(const AffineSignal& x, const AffineSignal& y, int rows,
                           Eigen::Index cols, bool symmetric) {
  if (rows < 1 || cols < 1 || x.size < rows - 1 + cols || y.size < rows - 1 + cols) {
    throw std::invalid_argument("HankelGram: signals of " + std::to_string(x.size) + " and " +
                                std::to_string(y.size) + " samples are too short for " +
                                std::to_string(rows) + " rows x " + std::to_string(cols) +
                                " columns");
  }
  Eigen::MatrixXd G(rows, rows);
  // First row and first column: 2 * rows lagged dot products of length cols, accumulated block
  // by block so that the x and y windows stay in cache (one pass over memory instead of 2 rows).
  // Each block's windows (len + rows - 1 samples) are copied, scaled and shifted, to buffers.
  // The products of a block go through the register-blocked kernel of lagged_products.h (its
  // summation order, four partial sums per lag), and the blocks' sums are added in order.
  constexpr Eigen::Index kBlock = 2048;
  std::vector<double> xw(static_cast<size_t>(kBlock + rows)), yw(xw.size());
  Eigen::VectorXd row0 = Eigen::VectorXd::Zero(rows), col0 = Eigen::VectorXd::Zero(rows);
  for (Eigen::Index k0 = 0; k0 < cols; k0 += kBlock) {
    const Eigen::Index len = std::min(kBlock, cols - k0);
    const Eigen::Index window = len + rows - 1;
    x.CopyTo(k0, window, xw.data());
    if (!symmetric) y.CopyTo(k0, window, yw.data());
    const double* yp = symmetric ? xw.data() : yw.data();
    // row0(b) += sum_k x(k0 + k) y(k0 + k + b), b < rows.
    LaggedProducts(xw.data(), yp, len, rows, row0.data());
    // col0(a) += sum_k y(k0 + k) x(k0 + k + a), 1 <= a < rows.
    if (!symmetric) LaggedProducts(yp, xw.data() + 1, len, rows - 1, col0.data() + 1);
  }
  G.row(0) = row0.transpose();
  if (!symmetric) G.col(0).tail(rows - 1) = col0.tail(rows - 1);
  // Column b + 1 from column b, down the column (contiguous in memory): the same operations
  // as row by row, so the same values.
  for (int b = 0; b + 1 < rows; ++b) {
    const double yb = y(b), ybc = y(b + cols);
    const int last = symmetric ? b : rows - 2;  // symmetric: the upper triangle a <= b
    for (int a = 0; a <= last; ++a) G(a + 1, b + 1) = G(a, b) - x(a) * yb + x(a + cols) * ybc;
  }
  if (symmetric) {
    for (int a = 1; a < rows; ++a)
      for (int b = 0; b < a; ++b) G(a, b) = G(b, a);
  }
  return G;
}

}  // namespace sysid::internal
