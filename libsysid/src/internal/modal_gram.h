// The normal equations of the modal B, D, x0 fit (FitWithFixedPoles, input_matrices.cc) from
// closed forms: O(n N) arithmetic instead of the O(n^2 N) of one outer product per sample.
//
// The fit's regressors are states of first-order filters of the input, w_a(k+1) = p_a w_a(k) +
// u(k), and the initial state's geometric sequences p^k. Their sums of products obey Stein
// equations: summing w_a(k+1) w_b(k+1) over the fitted samples k = s .. N-1 gives
//   (1 - p_a p_b) S_ab = p_a R_a + p_b R_b + U2 + w_a(s) w_b(s) - w_a(N) w_b(N),
// with S_ab = sum w_a w_b, R_a = sum w_a u and U2 = sum u^2 over the same samples (and the same
// with conj(w_b) for the products of real and imaginary parts). So one pass over the record
// accumulates R, U2 and the right-hand sides (O(n) per sample) and the n^2 entries follow in
// closed form. The sums R, U2 and V = sum u p^k are compensated (Kahan), the denominators
// 1 - p_a p_b are formed with exact products, and every entry gets an a-posteriori bound of its
// rounding error (the cancellation in its numerator over |1 - p_a p_b|). When a bound exceeds
// kModalGramTolerance of the entry's Cauchy-Schwarz scale sqrt(S_aa S_bb) (a lightly damped mode
// the input hardly excites, poles with p_a p_b near 1), that entry is summed sample by sample in
// a second pass over the record (O(N) per such entry). docs/identification.md, "The B, D, x0 fit
// in closed form".
#ifndef SYSID_INTERNAL_MODAL_GRAM_H_
#define SYSID_INTERNAL_MODAL_GRAM_H_

#include <Eigen/Dense>
#include <vector>

#include "internal/affine_signal.h"
#include "internal/simd.h"

namespace sysid::internal {

/// Largest accepted error bound of an entry, relative to sqrt(S_aa S_bb): the smallest
/// eigenvalue that SolveNormalEquations keeps (its rcond, in the scaled coordinates).
constexpr double kModalGramTolerance = 1e-13;

/// The regressor matrix of the modal fit, column by column.
struct ModalGramSpec {
  /// An input regressor w(k+1) = p w(k) + u(k), w(0) = 0: column `col` holds Re w, and for a
  /// pair (im > 0) column col + 1 holds Im w.
  struct Mode {
    double re = 0, im = 0;
    bool pair = false;
    Eigen::Index col = 0;
  };
  /// An initial-state regressor p^k of modes[mode] for samples k < end, 0 after: column `col`
  /// holds Re p^k (and col + 1 Im p^k for a pair).
  struct X0 {
    Eigen::Index mode = 0;
    Eigen::Index col = 0;
    long end = 0;
  };
  std::vector<Mode> modes;
  std::vector<X0> x0;       ///< sorted by `end`, largest first
  Eigen::Index d_col = -1;  ///< the column of u (the D regressor), -1 without
  Eigen::Index columns = 0;
  long begin = 0;  ///< the first fitted sample (after the burn-in)
};

/// G = Phi^T Phi, g = Phi^T y and yy = y^T y over the samples begin .. N-1.
struct ModalNormalEquations {
  Eigen::MatrixXd G;
  Eigen::VectorXd g;
  double yy = 0;
  /// false: G is not complete (more than half of the entries' bounds were loose, so that the
  /// per-sample products are cheaper) or not finite; the caller must not use it.
  bool ok = false;
  /// The largest error bound of the entries taken from their closed forms, relative to the
  /// entries' scales.
  double worst_bound = 0;
  /// Entries (pairs of sum x y, sum x conj(y)) whose bound exceeded kModalGramTolerance of
  /// their scale: summed sample by sample in a second pass instead.
  long summed = 0;
};

/// With the pass over the record's AVX2 kernel when CpuHasAvx2(), else the SSE2 one.
ModalNormalEquations ModalNormalEquationsClosedForm(const ModalGramSpec& spec,
                                                    const AffineSignal& u, const AffineSignal& y);

/// The same by the given variant of that kernel (the two agree bit for bit; kAvx2 only when
/// CpuHasAvx2(), else std::invalid_argument).
ModalNormalEquations ModalNormalEquationsClosedForm(const ModalGramSpec& spec,
                                                    const AffineSignal& u, const AffineSignal& y,
                                                    SimdVariant variant);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_MODAL_GRAM_H_
