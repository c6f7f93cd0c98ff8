// Model reduction of discrete-time SISO models: square-root balanced truncation, singular-
// perturbation truncation that keeps the DC gain, additive stable/unstable decomposition and
// band-weighted balanced truncation.
//
// Gramians of a stable x(k+1) = A x(k) + B u(k), y = C x + D u:
//   P = A P A^T + B B^T (controllability),  Q = A^T Q A + C^T C (observability).
// Hankel singular values sigma_i = sqrt(lambda_i(P Q)) = singular values of L_Q^T L_P for
// factors P = L_P L_P^T, Q = L_Q L_Q^T. The factors are computed directly, never from P and Q:
// the squared Smith iteration in factored form,
//   L_0 = B, A_0 = A;  L_{k+1} = R^T with [L_k, A_k L_k]^T = Q R;  A_{k+1} = A_k^2,
// sums the series P = sum_j A^j B B^T A^jT in doubling steps, each compressed by an orthogonal
// (Householder) factorisation, so small singular values of the factor (square roots of tiny
// Gramian eigenvalues) are kept to working accuracy, as with Hammarling's method [Hammarling1982]
// (which this replaces: same accuracy, simpler for 2 x 2 Schur blocks, O(n^3 log(log eps /
// log rho)) time). Square-root balanced truncation [Laub1987]: with L_Q^T L_P = U S V^T,
//   T_l = S_1^{-1/2} U_1^T L_Q^T,  T_r = L_P V_1 S_1^{-1/2},  (A_r, B_r, C_r) = (T_l A T_r, T_l B,
//   C T_r), D_r = D, and ||G - G_r||_inf <= 2 sum_{i > r} sigma_i.
// Singular perturbation ("matchdc"): in balanced coordinates x = [x1; x2], set x2(k+1) = x2(k)
// (the discrete-time steady state) and eliminate x2: G_r(1) = G(1) exactly [Liu1989].
#ifndef SYSID_BALANCED_TRUNCATION_H_
#define SYSID_BALANCED_TRUNCATION_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "sysid/interconnect.h"
#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace sysid {

/// Factor L (n x k, k <= n) with L L^T = P, the solution of P = A P A^T + B B^T. Throws
/// std::invalid_argument when A is not stable (the iteration does not converge).
Eigen::MatrixXd ControllabilityGramianFactor(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

/// Hankel singular values of a stable model, largest first.
Eigen::VectorXd HankelSingularValues(const StateSpace& sys);

/// G = G_stable + G_unstable: G_stable holds the poles with |p| < radius and D, G_unstable the
/// others. Computed from the complex Schur form with the eigenvalues reordered by Givens swaps,
/// and real orthonormal bases of the two invariant subspaces (so no eigenvectors are needed).
struct AdditiveSplit {
  StateSpace stable;
  StateSpace unstable;
};
AdditiveSplit SplitStableUnstable(const StateSpace& sys, double radius = 1.0);

enum class ReductionMethod { kBalanced, kMatchDc };

struct ReduceOptions {
  int order = 0;  ///< states of the reduced model, 1 <= order < the model's order
  ReductionMethod method = ReductionMethod::kBalanced;
  /// Band in Hz to keep accurate (both 0: no weighting). Then the controllability Gramian is
  /// that of the model driven through a band-pass filter (4th-order Butterworth high-pass at
  /// band_lo_hz in series with a 4th-order Butterworth low-pass at band_hi_hz): Enns' frequency-
  /// weighted balanced truncation with one-sided (input) weighting, which keeps the reduced
  /// model stable [Enns1984]. The a-priori error bound does not hold for weighted truncation.
  double band_lo_hz = 0.0;
  double band_hi_hz = 0.0;
  /// Poles with |p| >= this are kept exactly (the unstable part).
  double stability_radius = 1.0;
  /// Empty when valid, else what is wrong, naming the field ('order', 'band'). What depends on
  /// the model (order below the model's, band below its Nyquist frequency) ReduceModel checks.
  std::string Validate() const;
};

enum class ReduceStatus { kSuccess, kNumericalFailure };

struct ReduceResult {
  ReduceStatus status = ReduceStatus::kSuccess;
  std::string message;
  std::vector<std::string> warnings;
  StateSpace model;
  Eigen::VectorXd hankel_singular_values;  ///< of the stable part (weighted ones with a band)
  double error_bound = 0.0;                ///< 2 sum of the discarded values (no band)
  int unstable_states = 0;                 ///< kept exactly
  double seconds = 0.0;
  /// The common summary (sysid/summary.h), filled from the fields above: kOk, or kFailed
  /// (kNumericalFailure).
  Summary summary;
};

/// Reduces `sys` to `options.order` states. Throws std::invalid_argument for invalid options (an
/// order not below the model's or below its unstable part, a band outside (0, Nyquist)).
ReduceResult ReduceModel(const StateSpace& sys, const ReduceOptions& options);

/// A 4th-order Butterworth band-pass (high-pass at lo, low-pass at hi, bilinear transform with
/// prewarping), unit gain in the pass band; the weighting filter of ReduceOptions::band_*.
StateSpace BandPassFilter(double lo_hz, double hi_hz, double sample_rate_hz);

}  // namespace sysid

#endif  // SYSID_BALANCED_TRUNCATION_H_
