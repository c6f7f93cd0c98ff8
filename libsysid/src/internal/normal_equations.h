// Least squares through its normal equations, with a minimum-norm answer on an ill-conditioned
// Gram matrix (the B, D and x0 fits of input_matrices.cc, the initial state of validation.cc).
#ifndef SYSID_INTERNAL_NORMAL_EQUATIONS_H_
#define SYSID_INTERNAL_NORMAL_EQUATIONS_H_

#include <Eigen/Dense>

namespace sysid::internal {

/// Solves G x = g after scaling G to unit diagonal, by a symmetric eigen-decomposition with the
/// eigenvalues below rcond times the largest dropped (the minimum-norm solution in the scaled
/// coordinates). `condition` (optional) receives the condition of what was kept.
Eigen::VectorXd SolveNormalEquations(const Eigen::MatrixXd& G, const Eigen::VectorXd& g,
                                     double* condition = nullptr, double rcond = 1e-13);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_NORMAL_EQUATIONS_H_
