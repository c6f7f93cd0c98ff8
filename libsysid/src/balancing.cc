#include "sysid/balancing.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sysid {
namespace {

// A sweep that changes no row/column pair's combined norm by more than this fraction ends the
// iteration (dgebal's 0.95).
constexpr double kConvergence = 0.95;
// A bound on the sweeps: each sweep that changes anything reduces the sum of the norms by 5 %
// at least, so the count is logarithmic in the initial imbalance; 100 sweeps are never reached
// in practice and only guarantee termination.
constexpr int kMaxSweeps = 100;
// Scale factors stay within 2^-500 .. 2^500, far from overflow of any scaled entry that is
// finite to begin with... and from denormals.
constexpr int kMaxExponent = 500;

}  // namespace

Eigen::VectorXd BalancingScale(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                               const Eigen::RowVectorXd& C) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || (B.size() != 0 && B.size() != n) || (C.size() != 0 && C.size() != n)) {
    throw std::invalid_argument("BalancingScale: A is " + std::to_string(A.rows()) + " x " +
                                std::to_string(A.cols()) + ", B has " +
                                std::to_string(B.size()) + " and C " + std::to_string(C.size()) +
                                " entries (A must be square, B and C empty or of length n)");
  }
  // Work on a copy scaled as we go, so that the norms are always those of the current scaling.
  Eigen::MatrixXd M = A;
  Eigen::VectorXd b = B;
  Eigen::RowVectorXd c = C;
  Eigen::VectorXi exponent = Eigen::VectorXi::Zero(n);
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      // Column i of [A; C] and row i of [A B], without the (invariant) diagonal.
      double col = 0, row = 0;
      for (Eigen::Index k = 0; k < n; ++k) {
        if (k == i) continue;
        col += std::abs(M(k, i));
        row += std::abs(M(i, k));
      }
      if (c.size()) col += std::abs(c(i));
      if (b.size()) row += std::abs(b(i));
      if (!(col > 0) || !(row > 0) || !std::isfinite(col) || !std::isfinite(row)) continue;
      // Find the power of 2, f, that brings col * f and row / f closest (dgebal's loops).
      const double sum = col + row;
      int e = 0;
      double cf = col, rf = row;
      while (cf < rf / 2 && exponent(i) + e < kMaxExponent) {
        cf *= 2;
        rf /= 2;
        ++e;
      }
      while (cf / 2 >= rf && exponent(i) + e > -kMaxExponent) {
        cf /= 2;
        rf *= 2;
        --e;
      }
      if (e == 0 || cf + rf >= kConvergence * sum) continue;
      changed = true;
      exponent(i) += e;
      const double f = std::ldexp(1.0, e);
      // x_i = f xs_i: column i (of A and C) times f, row i (of A and B) divided by f.
      M.col(i) *= f;
      M.row(i) /= f;
      if (c.size()) c(i) *= f;
      if (b.size()) b(i) /= f;
    }
    if (!changed) break;
  }
  Eigen::VectorXd t(n);
  for (Eigen::Index i = 0; i < n; ++i) t(i) = std::ldexp(1.0, exponent(i));
  return t;
}

StateSpace Balance(const StateSpace& sys) {
  sys.Validate();
  StateSpace s = sys;
  if (sys.order() == 0) return s;
  const Eigen::VectorXd t = BalancingScale(sys.A, sys.B, sys.C);
  s.A = t.cwiseInverse().asDiagonal() * sys.A * t.asDiagonal();
  s.B = sys.B.cwiseQuotient(t);
  s.C = sys.C.cwiseProduct(t.transpose());
  return s;
}

Eigen::MatrixXd BalanceMatrix(const Eigen::MatrixXd& M) {
  if (M.rows() == 0) return M;
  const Eigen::VectorXd t = BalancingScale(M, Eigen::VectorXd(), Eigen::RowVectorXd());
  return t.cwiseInverse().asDiagonal() * M * t.asDiagonal();
}

bool BalancedEigenvalues(const Eigen::MatrixXd& M, Eigen::VectorXcd* eigenvalues) {
  if (M.rows() == 0) {
    eigenvalues->resize(0);
    return true;
  }
  if (!M.allFinite()) return false;
  Eigen::EigenSolver<Eigen::MatrixXd> es(BalanceMatrix(M), false);
  if (es.info() != Eigen::Success) return false;
  *eigenvalues = es.eigenvalues();
  return true;
}

}  // namespace sysid
