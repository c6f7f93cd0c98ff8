// Time-domain simulation of a discrete SISO model at O(n) cost per sample: the time-domain twin
// of FrequencyEvaluator (sysid/frequency_response.h).
//
//   x(k+1) = A x(k) + B u(k),   y(k) = C x(k) + D u(k)
//
// (A n x n, B n x 1, C 1 x n, D scalar: the symbols of sysid/state_space.h). The model is
// transformed once, x = S z, to a realisation whose step is cheap:
//  - A already block diagonal with 1 x 1 and 2 x 2 blocks (the modal form identification
//    returns, Q(z) of the AFC analysis): used as it is, S a permutation. No rounding at all.
//  - Otherwise, on the balanced realisation (sysid/balancing.h), the real block-diagonal modal
//    form (1 x 1 blocks for real poles, [[Re p, Im p], [-Im p, Re p]] for complex pairs) when
//    the eigenvector matrix T has cond(T) <= 1e6 (FrequencyEvaluator's threshold: the modal
//    form loses about log10 cond(T) digits) and ||A T - T Lambda||_F <= 1e-10 ||A||_F ||T||_F
//    (a backward-stable eigensolver leaves ~n eps; this only rejects a failed decomposition).
//    O(n) per step.
//  - Else the upper Hessenberg form Q^T A Q (backward stable whatever the eigenvectors),
//    O(n^2 / 2) per step.
// The input-output map is that of the original realisation up to rounding: relative errors of
// ~cond(S) eps.
#ifndef SYSID_FAST_SIMULATOR_H_
#define SYSID_FAST_SIMULATOR_H_

#include <Eigen/Dense>
#include <vector>

#include "sysid/state_space.h"

namespace sysid {

class FastSimulator {
 public:
  /// Validates `sys` (StateSpace::Validate: std::invalid_argument) and transforms it. Zero
  /// state. Cost O(n^3) once (an eigen- or Hessenberg decomposition).
  explicit FastSimulator(const StateSpace& sys);

  /// True for the O(n) forms (block diagonal or modal), false for the Hessenberg form.
  bool modal() const { return modal_; }
  int order() const { return static_cast<int>(z_.size()); }

  /// Sets x(k) in the original coordinates (x.size() == order(), else std::invalid_argument).
  void SetState(const Eigen::VectorXd& x);

  /// y(k) = C x(k) + D u(k).
  double Output(double u) const { return (z_.size() ? c_.dot(z_) : 0.0) + d_ * u; }

  /// x <- A x + B u.
  void Advance(double u);

  /// y(k) for k = 0 .. u.size() - 1 from the current state; the state is advanced past them.
  Eigen::VectorXd Run(const Eigen::VectorXd& u);

 private:
  bool TryBlockDiagonal(const StateSpace& sys);
  bool TryModal(const StateSpace& balanced);
  void UseHessenberg(const StateSpace& balanced);

  double d_ = 0.0;
  bool modal_ = false;
  std::vector<double> real_, p11_, p12_, p21_, p22_;  // the blocks, real poles first
  Eigen::MatrixXd H_;                                 // the Hessenberg form
  Eigen::VectorXd b_, z_, tmp_;
  Eigen::RowVectorXd c_;
  // x = S z: a permutation (block diagonal: z(k) = x(perm_[k])), or diag(scale_) T_ with T_
  // the modal basis (by its LU) or the Hessenberg form's Q.
  std::vector<Eigen::Index> perm_;
  Eigen::VectorXd scale_;
  Eigen::PartialPivLU<Eigen::MatrixXd> modal_basis_;
  Eigen::MatrixXd hessenberg_q_;
};

}  // namespace sysid

#endif  // SYSID_FAST_SIMULATOR_H_
