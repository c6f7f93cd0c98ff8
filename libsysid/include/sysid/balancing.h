// Diagonal similarity scaling ("balancing") of a state-space realisation, as SLICOT's TB01ID and
// MATLAB's prescale do, and of a square matrix, as LAPACK's dgebal does before every eigenvalue
// problem (its scaling step; no permutations).
//
// The model is x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k) (state_space.h). A change of
// state x = T xs with T = diag(t), t_i powers of 2, gives the realisation
//   As = T^{-1} A T,  Bs = T^{-1} B,  Cs = C T,  Ds = D
// of the same transfer function, with the same poles, computed without rounding (powers of 2).
// The scaling makes the 1-norms of the off-diagonal part of each row and column of the system
// matrix [A B; C 0] (state rows and columns only) nearly equal, the iteration of Parlett and
// Reinsch (Numer. Math. 13, 1969) that dgebal and TB01ID implement.
//
// Why: a realisation whose entries span many decades (the controllable companion form that
// scipy's tf2ss and MATLAB's ss(tf) return, discretised: entries from 1e-11 to 2e8 for a
// 4th-order plant at 2 kHz) is a similarity transform away from a well-scaled one, but the
// backward error of every dense algorithm is relative to the largest entry: eigenvalues of A
// carry errors of eps ||A||, a pivot of I - A that is 1e-3 looks like zero next to 2e8, and
// L's closed-loop poles come out 1e-2 from where they are. After balancing those errors are
// relative to the model's own scale. Every frequency evaluation, DC gain, pole and stability
// judgement of libsysid (and so of libafc) works on the balanced realisation.
#ifndef SYSID_BALANCING_H_
#define SYSID_BALANCING_H_

#include <Eigen/Dense>

#include "sysid/state_space.h"

namespace sysid {

/// The scaling t (powers of 2, length n) that balances the system matrix [A B; C 0] over its
/// state rows and columns: T^{-1} A T, T^{-1} B, C T. B and C may be empty (size 0): then only
/// A is balanced (dgebal's scaling). A must be square and finite; B (n) and C (n) when given.
/// Stops when no row/column pair changes by more than 5 % in a sweep (at most 100 sweeps);
/// rows or columns that are zero off the diagonal are left alone.
Eigen::VectorXd BalancingScale(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                               const Eigen::RowVectorXd& C);

/// The realisation of `sys` scaled by BalancingScale(A, B, C): same transfer function, same
/// poles, same sample rate and provenance. Validates `sys` (StateSpace::Validate).
StateSpace Balance(const StateSpace& sys);

/// T^{-1} M T for the scaling of M alone (BalancingScale(M, {}, {})): the matrix whose
/// eigenvalues an eigensolver should be given. Eigen's EigenSolver does not balance.
Eigen::MatrixXd BalanceMatrix(const Eigen::MatrixXd& M);

/// The eigenvalues of M, computed on BalanceMatrix(M). Returns false when the QR iteration
/// does not converge or M is not finite.
bool BalancedEigenvalues(const Eigen::MatrixXd& M, Eigen::VectorXcd* eigenvalues);

}  // namespace sysid

#endif  // SYSID_BALANCING_H_
