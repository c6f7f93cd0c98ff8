#include "internal/hankel_gram.h"

#include <stdexcept>
#include <string>

namespace sysid::internal {

Eigen::MatrixXd HankelGram(const Eigen::VectorXd& x, const Eigen::VectorXd& y, int rows,
                           Eigen::Index cols, bool symmetric) {
  if (rows < 1 || cols < 1 || x.size() < rows - 1 + cols || y.size() < rows - 1 + cols) {
    throw std::invalid_argument("HankelGram: signals of " + std::to_string(x.size()) + " and " +
                                std::to_string(y.size()) + " samples are too short for " +
                                std::to_string(rows) + " rows x " + std::to_string(cols) +
                                " columns");
  }
  Eigen::MatrixXd G(rows, rows);
  // First row and first column: 2 * rows dot products of length cols.
  for (int b = 0; b < rows; ++b) G(0, b) = x.segment(0, cols).dot(y.segment(b, cols));
  if (!symmetric) {
    for (int a = 1; a < rows; ++a) G(a, 0) = x.segment(a, cols).dot(y.segment(0, cols));
  }
  for (int a = 0; a + 1 < rows; ++a) {
    for (int b = symmetric ? a : 0; b + 1 < rows; ++b) {
      G(a + 1, b + 1) = G(a, b) - x(a) * y(b) + x(a + cols) * y(b + cols);
    }
  }
  if (symmetric) {
    for (int a = 1; a < rows; ++a)
      for (int b = 0; b < a; ++b) G(a, b) = G(b, a);
  }
  return G;
}

}  // namespace sysid::internal
