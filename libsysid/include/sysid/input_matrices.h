// Least-squares estimation of B and D for fixed A and C (an output-error fit that is linear in
// the unknowns), and pole stabilisation by reflection.
//
// Model:   y(k) = C x(k) + D u(k) + e(k),  x(k+1) = A x(k) + B u(k),  x(0) = 0.
// Given A and C, y is linear in (B, D): y(k) = phi(k) B + D u(k) with the row regressor
//   phi(k) = sum_{m < k} u(m) C A^{k-1-m},  phi(k+1) = phi(k) A + u(k) C,  phi(0) = 0.
// B and D minimise sum_{k >= K} e(k)^2, where the first K samples (the burn-in) only warm up the
// regressors so that an unknown initial state has decayed (to 1e-6 of its size) before the fit
// starts. With `estimate_x0` (what identification uses) the initial state is estimated with
// them instead, y(k) = phi(k) B + D u(k) + C A^k x0, and no sample is wasted on a burn-in: on a
// short record of a lightly damped plant the burn-in was most of the record. This is the "B, D by least squares" step of subspace identification
// ([VanOverschee1996], Section 4.3; [Verhaegen1994]) done in the time domain, which minimises the
// simulation error rather than a one-step prediction error.
#ifndef SYSID_INPUT_MATRICES_H_
#define SYSID_INPUT_MATRICES_H_

#include <Eigen/Dense>

#include "sysid/state_space.h"

namespace sysid {

struct InputMatricesOptions {
  /// Samples at the start that warm up the regressors without entering the fit. Negative: the
  /// time for the slowest pole to decay to 1e-6 (ln(1e-6)/ln(max |pole|)), at most 5% of the
  /// record.
  long burn_in = -1;
  /// Estimate D (otherwise D = 0, a strictly proper model).
  bool estimate_d = true;
  /// Estimate the initial state with B and D (regressors C A^k, kept while they are above 1e-13
  /// of their start); the default burn-in is then 0.
  bool estimate_x0 = false;
  /// Rows of the regressor matrix formed at a time (memory: rows x (n + 1) doubles).
  long chunk_rows = 4096;
  /// FitWithFixedPoles only: form its normal equations in closed form (Stein equations for the
  /// products of the filtered inputs, geometric sums for the initial state's regressors), O(n N)
  /// instead of the O(n^2 N) of an outer product per sample. An entry whose a-posteriori error
  /// bound exceeds 1e-13 of its scale (a lightly damped mode the input hardly excites) is summed
  /// sample by sample instead; where that is most of them, the whole fit is. `false`: always
  /// one outer product per sample.
  bool closed_form = true;
};

struct InputMatricesResult {
  Eigen::VectorXd B;
  double D = 0.0;
  Eigen::VectorXd x0;       ///< the estimated initial state (zero without estimate_x0)
  long burn_in = 0;         ///< samples used as burn-in
  long samples_used = 0;    ///< samples in the fit
  double rms_residual = 0;  ///< RMS of y - y_model over the fitted samples
  double condition = 0;     ///< condition number of the (scaled) normal equations
};

/// Estimates B and D. Throws std::invalid_argument on mismatched sizes, or when fewer than
/// n + 2 samples remain after the burn-in.
InputMatricesResult EstimateInputMatrices(const Eigen::MatrixXd& A, const Eigen::RowVectorXd& C,
                                          const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                                          const InputMatricesOptions& options = {});

/// Result of FitWithFixedPoles.
struct ModalFitResult {
  StateSpace model;         ///< real modal form: 1 x 1 and 2 x 2 diagonal blocks
  Eigen::VectorXd x0;       ///< initial state in the model's coordinates (zero without estimate_x0)
  long burn_in = 0;
  long samples_used = 0;
  double rms_residual = 0;
  double condition = 0;
  /// Whether the normal equations came from the closed forms (InputMatricesOptions::closed_form),
  /// the largest error bound of the entries taken from them relative to the entries' scales,
  /// and how many entries (pairs of real and imaginary parts) were summed sample by sample
  /// because their bound was loose (0 when not closed_form).
  bool closed_form = false;
  double closed_form_bound = 0;
  long closed_form_summed = 0;
};

/// The same least-squares problem in modal coordinates: with the poles p_l fixed,
///   G(z) = D + sum_l r_l / (z - p_l)
/// is linear in the residues r_l (conjugate pairs share a residue and its conjugate). The
/// regressors are u filtered by 1/(q - p_l), O(n) per sample instead of O(n^2), and the result
/// is realised in real modal form (a 2 x 2 block [[Re p, -Im p], [Im p, Re p]] per pair),
/// scaled so that each block's B and C have equal norms. For distinct poles this spans the same
/// transfer functions as EstimateInputMatrices with an observable (A, C) of those poles; poles
/// that coincide (a Jordan block) cannot be represented, so the caller checks separation.
/// `poles` must be closed under conjugation; entries with |Im p| <= 1e-12 |p| count as real.
ModalFitResult FitWithFixedPoles(const Eigen::VectorXcd& poles, const Eigen::VectorXd& u,
                                 const Eigen::VectorXd& y, const InputMatricesOptions& options = {});

/// Smallest distance between two poles of the set (conjugates of one pair not counted),
/// relative to max(1e-300, max |p|). Infinite for fewer than two poles.
double MinimumPoleSeparation(const Eigen::VectorXcd& poles);

/// Reflects poles with |p| >= max_radius inside (p -> 1/conj(p), then radially to max_radius if
/// still outside). Returns how many were moved.
int ReflectPoles(Eigen::VectorXcd& poles, double max_radius);

/// Result of StabilizeByReflection.
struct StabilizeResult {
  Eigen::MatrixXd A;        ///< quasi-triangular (real Schur form), eigenvalues reflected
  Eigen::MatrixXd U;        ///< orthogonal transformation: A_new = U^T A_old U before reflecting
  int reflected = 0;        ///< number of eigenvalues moved
  double max_radius_before = 0;
  double max_radius_after = 0;
};

/// Moves every eigenvalue with |p| >= max_radius inside the unit circle: p -> 1 / conj(p) (the
/// reflection that keeps the magnitude response's shape: |e^{jw} - p| = |p| |e^{jw} - 1/conj(p)|),
/// then, if still outside `max_radius`, radially to `max_radius`. Works on the real Schur form
/// (orthogonal, so well conditioned): 1 x 1 blocks are inverted, 2 x 2 blocks (complex pairs)
/// are scaled by 1/|p|^2. The caller re-fits B and D (C becomes C U).
StabilizeResult StabilizeByReflection(const Eigen::MatrixXd& A, double max_radius);

}  // namespace sysid

#endif  // SYSID_INPUT_MATRICES_H_
