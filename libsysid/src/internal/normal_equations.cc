#include "internal/normal_equations.h"

#include <algorithm>
#include <cmath>

namespace sysid::internal {

// Solves the normal equations G x = g after scaling to unit diagonal, by a symmetric eigen-
// decomposition with eigenvalues below kRcond * max dropped (minimum-norm solution). The
// scaled Gram of an identified model's regressors can be ill-conditioned (nearby poles give
// nearly collinear regressors); dropping directions under 1e-13 keeps the fitted response,
// which depends only on the well-determined directions, accurate.
Eigen::VectorXd SolveNormalEquations(const Eigen::MatrixXd& G, const Eigen::VectorXd& g,
                                     double* condition, double rcond) {
  const double kRcond = rcond;
  const Eigen::Index m = G.rows();
  Eigen::VectorXd s(m);
  for (Eigen::Index i = 0; i < m; ++i) s(i) = G(i, i) > 0 ? 1.0 / std::sqrt(G(i, i)) : 0.0;
  const Eigen::MatrixXd Gs = s.asDiagonal() * G * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Gs);
  const Eigen::VectorXd lam = eig.eigenvalues();
  const double lmax = lam.cwiseAbs().maxCoeff();
  Eigen::VectorXd rhs = eig.eigenvectors().transpose() * (s.asDiagonal() * g);
  double lmin = lmax;
  for (Eigen::Index i = 0; i < m; ++i) {
    if (lam(i) > kRcond * lmax) {
      rhs(i) /= lam(i);
      lmin = std::min(lmin, lam(i));
    } else {
      rhs(i) = 0.0;
    }
  }
  if (condition) *condition = lmax > 0 ? lmax / lmin : INFINITY;
  return s.asDiagonal() * (eig.eigenvectors() * rhs);
}

}  // namespace sysid::internal
