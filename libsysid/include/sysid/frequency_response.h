// Fast evaluation of G(z) = D + C (zI - A)^{-1} B at many points.
//
// Two representations, chosen once per model:
//  - modal: G(z) = D + sum_l r_l / (z - p_l) with the eigen-decomposition A = V diag(p) V^{-1};
//    O(n) per point. Used when the eigenvector matrix is well conditioned (cond(V) <= 1e6, so
//    that the residues r_l = (C V)_l (V^{-1} B)_l lose at most 6 digits; measured: the paper's
//    plants and identified 48th-order models have cond(V) below 1e4).
//  - Hessenberg: A = Q H Q^T once, then (zI - H) x = Q^T B by Gaussian elimination on the
//    Hessenberg matrix, O(n^2) per point and backward stable whatever the eigenvectors.
#ifndef SYSID_FREQUENCY_RESPONSE_H_
#define SYSID_FREQUENCY_RESPONSE_H_

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "sysid/state_space.h"

namespace sysid {

class FrequencyEvaluator {
 public:
  explicit FrequencyEvaluator(const StateSpace& sys);

  /// G at the complex point z.
  std::complex<double> AtZ(std::complex<double> z) const;

  /// G at z and, in *rounding, the rounding level of that value: eps times the sum of the
  /// magnitudes of the terms whose sum is G, |D| + sum_l |r_l / (z - p_l)| (modal), or the
  /// first-order bound of the solve's backward error, eps (|D| + n ||H|| ||x||_inf ||y||_1)
  /// with x = (zI - H)^{-1} b and y = c (zI - H)^{-1} (Hessenberg; an extra O(n^3) solve). A
  /// |G| far below it is a cancellation of rounding errors (a zero of G on the circle), not a
  /// value.
  std::complex<double> AtZ(std::complex<double> z, double* rounding) const;
  /// G(e^{j 2 pi hz / fs}).
  std::complex<double> AtHz(double hz) const;
  /// G at each frequency (Hz).
  Eigen::VectorXcd AtHz(const std::vector<double>& hz) const;

  bool modal() const { return modal_; }
  double sample_rate_hz() const { return fs_; }

 private:
  double fs_ = 1.0;
  double d_ = 0.0;
  bool modal_ = false;
  Eigen::VectorXcd poles_, residues_;  // modal
  Eigen::MatrixXd H_;                  // Hessenberg
  Eigen::VectorXd b_;
  Eigen::RowVectorXd c_;
};

/// Logarithmically spaced frequencies from `from_hz` to `to_hz` inclusive (points >= 2).
std::vector<double> LogGrid(double from_hz, double to_hz, int points);

}  // namespace sysid

#endif  // SYSID_FREQUENCY_RESPONSE_H_
