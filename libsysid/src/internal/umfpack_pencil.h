// Sparse LU factorizations of a matrix pencil X + s Y for many complex s (SuiteSparse UMFPACK),
// with a cache of the factorizations of recent s: the shifted solves of the sparse frequency
// evaluator (z E - A) and of the low-rank ADI iteration (K + p M, internal/low_rank_adi.h).
//
// Two symbolic analyses, each made once, when first needed:
//  * the symmetric strategy (AMD on the pattern of X + X^T, diagonal pivots preferred), used
//    when every diagonal entry of X + s Y is nonzero. It is the cheaper one on these pencils
//    (730,000 LU entries and 0.15 s against 1.3 million and 0.34 s for the 20,000-state strip
//    model of scripts/gen_beam.py);
//  * the unsymmetric strategy (COLAMD, threshold partial pivoting), used when some diagonal
//    entry is exactly zero. At z = 1 the identity block of the beam's z E - A cancels, and a
//    factorization on the symmetric analysis then did not finish in 100 s where this one takes
//    0.26 s (KLU, whose ordering assumes diagonal pivots, took ten minutes there).
// Each solve takes one step of iterative refinement (residual in working precision), and a
// second when the componentwise backward error (Oettli-Prager, with the 1-norm of each complex
// entry) is still above kMaxBackwardError [Higham2002, Sec. 12.1]. The first step is needed on
// the ill-conditioned single beam even when the first solve's backward error is already ~1e-15
// (docs/sparse.md, "Solves"); the strip models' first solves reach 2e-15 to 5e-15.
#ifndef SYSID_INTERNAL_UMFPACK_PENCIL_H_
#define SYSID_INTERNAL_UMFPACK_PENCIL_H_

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "sysid/matrix_market.h"  // SparseMatrixD

namespace sysid::internal {

/// The pencil X + s Y on the union of the two patterns, in compressed-column arrays (the form
/// UMFPACK and KLU take).
struct Pencil {
  int n = 0;
  std::vector<int> p, i;
  std::vector<double> x, y;
};

/// X and Y n x n, compressed.
Pencil MakePencil(const SparseMatrixD& X, const SparseMatrixD& Y);

/// UMFPACK factorizations of X + s Y. The factorizations of recent s are kept while they fit
/// in `memory_bytes` (the newest always; the ADI iteration reuses shifts). `what` names the
/// computation in errors (std::runtime_error when UMFPACK fails, e.g. out of memory).
class UmfPencil {
 public:
  UmfPencil(const SparseMatrixD& X, const SparseMatrixD& Y, std::string what,
            double memory_bytes = 0.0);
  ~UmfPencil();
  UmfPencil(const UmfPencil&) = delete;
  UmfPencil& operator=(const UmfPencil&) = delete;

  int n() const { return pencil_.n; }
  int factorizations() const { return factorizations_; }  ///< numeric factorizations made
  int refinement_steps() const { return refinement_steps_; }
  double max_cached_bytes() const { return max_cached_bytes_; }  ///< most kept at once

  /// Makes X + s Y the current matrix, factorizing it unless its factorization is kept.
  /// Returns false when it is singular (a zero pivot).
  bool Factor(std::complex<double> s);

  /// Solves (X + s Y) v = b, or its transpose (not conjugated), for the current s, in place.
  void Solve(Eigen::VectorXcd& b, bool transposed);

 private:
  static constexpr double kMaxBackwardError = 2e-15;

  struct Factorization {
    std::complex<double> s;
    void* numeric;
    double bytes;
  };

  double CachedBytes() const;
  void SetValues(std::complex<double> s);
  Eigen::VectorXcd SolveOnce(const Eigen::VectorXcd& b, bool transposed);
  // On entry *r = b; on exit r = b - M x (M = X + s Y or its transpose). Returns
  // max_i |r_i| / (|M| |x| + |b|)_i, each complex modulus bounded by its 1-norm.
  double BackwardError(const Eigen::VectorXcd& x, Eigen::VectorXcd* r, bool transposed) const;
  // The symbolic analysis with the symmetric (0) or unsymmetric (1) strategy.
  void* Symbolic(int which);
  void Check(int status, const char* step) const;

  Pencil pencil_;
  std::string what_;
  double memory_bytes_;
  std::vector<int> diagonal_;    // index of each column's diagonal entry, -1 when not stored
  std::vector<double> values_;   // X + s Y for the current s, interleaved complex
  std::vector<double> control_;  // UMFPACK's control parameters (UMFPACK_CONTROL of them)
  void* symbolic_[2] = {nullptr, nullptr};
  std::vector<Factorization> cache_;  // most recently used first
  int factorizations_ = 0;
  int refinement_steps_ = 0;
  double max_cached_bytes_ = 0.0;
};

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_UMFPACK_PENCIL_H_
