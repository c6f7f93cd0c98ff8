// Large sparse discrete-time descriptor models and their reduction (issue 8).
//
//   E x(k+1) = A x(k) + B u(k),   y(k) = C x(k) + D u(k),
//
// E and A sparse n x n (E non-singular; empty E means the identity), B n x 1, C 1 x n, D scalar,
// sampled at `sample_rate_hz`. Read from Matrix Market files (the SuiteSparse collection's
// format): PREFIX_E.mtx (optional), PREFIX_A.mtx, PREFIX_B.mtx, PREFIX_C.mtx, PREFIX_D.mtx
// (optional, 0 when absent).
//
// Reduction is low-rank square-root balanced truncation: low-rank Cholesky factors of both
// Gramians by the low-rank ADI iteration on the Cayley-transformed pencil, the shifted sparse
// solves by SuiteSparse. The method and its derivation are in docs/sparse.md.
#ifndef SYSID_SPARSE_MODEL_H_
#define SYSID_SPARSE_MODEL_H_

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <complex>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sysid/matrix_market.h"  // SparseMatrixD and the reader, once declared here
#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace sysid {

struct SparseDescriptor {
  SparseMatrixD E;  ///< n x n, or 0 x 0 for the identity
  SparseMatrixD A;  ///< n x n
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0.0;
  double sample_rate_hz = 1.0;
  std::string source;  ///< the PREFIX it was read from (for messages)

  int order() const { return static_cast<int>(A.rows()); }
  bool identity_E() const { return E.rows() == 0; }

  /// Throws InputError unless the sizes agree, every stored entry is finite and the sample rate
  /// is positive and finite. Does not factorize E (see CheckNonsingularE).
  void Validate() const;

  /// Throws InputError when E is (numerically) singular, judged from its sparse LU
  /// factorization (reciprocal pivot growth / condition estimate), naming `source`.
  void CheckNonsingularE() const;
};

/// Reads PREFIX_{E,A,B,C,D}.mtx (E and D optional), validates sizes and finiteness and that E is
/// non-singular. Throws InputError.
SparseDescriptor ReadSparseDescriptor(const std::string& prefix, double sample_rate_hz);

/// Converts to a dense model (E^{-1} A, E^{-1} B) for small n (tests, comparisons with the dense
/// method). Throws std::invalid_argument for n above `max_order`.
StateSpace ToDense(const SparseDescriptor& sys, int max_order = 5000);

/// G(z) = D + C (z E - A)^{-1} B by sparse complex LU solves (SuiteSparse UMFPACK), the
/// symbolic analysis done once for all frequencies (twice when some z zeroes a diagonal entry). Keeps its own copy of B, C, D.
class SparseFrequencyEvaluator {
 public:
  explicit SparseFrequencyEvaluator(const SparseDescriptor& sys);
  ~SparseFrequencyEvaluator();
  SparseFrequencyEvaluator(const SparseFrequencyEvaluator&) = delete;
  SparseFrequencyEvaluator& operator=(const SparseFrequencyEvaluator&) = delete;

  std::complex<double> AtZ(std::complex<double> z) const;
  std::complex<double> AtHz(double hz) const;
  Eigen::VectorXcd AtHz(const std::vector<double>& hz) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SparseReduceOptions {
  int order = 0;                   ///< states of the reduced model
  double tolerance = 1e-10;        ///< stop when ||residual||_2 / ||B B^T||_2 is below this
  int max_iterations = 300;        ///< ADI steps per Gramian (a budget)
  int shifts = 0;                  ///< shifts generated per cycle (0: automatic, 6)
  /// A new ADI shift within this pseudo-hyperbolic distance |p - q| / |p + conj(q)| of a shift
  /// q used before is replaced by q, whose factorization may still be kept (0: never).
  double shift_reuse = 0.3;
  /// Bytes of sparse LU factorizations kept for reuse (the newest one is always kept).
  double factorization_memory = 1.5e9;
  /// Empty when valid, else what is wrong, naming the field ('order' is 0, ...).
  std::string Validate() const;
};

/// What the low-rank ADI iteration did (ComputeLowRankGramians): embedded in LowRankGramians
/// and SparseReduceResult.
struct LowRankAdiSummary {
  bool converged = false;              ///< both residuals below the tolerance within the budget
  std::string message;                 ///< why it did not converge, with the residuals reached
  int iterations_controllability = 0;  ///< ADI steps (a complex shift pair counts two)
  int iterations_observability = 0;
  double residual_controllability = 0.0;  ///< relative residual norm reached
  double residual_observability = 0.0;
  int rank_controllability = 0;  ///< columns of the low-rank factor
  int rank_observability = 0;
  std::vector<std::complex<double>> shifts;  ///< ADI shifts used (continuous-time, Cayley plane)
  int factorizations = 0;          ///< sparse LU factorizations made (shifts reused need none)
  double factorization_bytes = 0;  ///< most bytes of factorizations kept at once
  int refinement_steps = 0;        ///< iterative refinement steps taken by the solves
  double seconds = 0.0;            ///< wall time of the iteration
};

struct SparseReduceResult {
  bool converged = false;
  std::string message;  ///< why it did not converge, with the residual reached
  std::vector<std::string> warnings;  ///< e.g. the order cut at the numerical rank
  StateSpace model;                        ///< dense reduced model, same sample rate
  Eigen::VectorXd hankel_singular_values;  ///< approximate, largest first
  double error_bound = 0.0;                ///< 2 sum of the discarded approximate values
  LowRankAdiSummary adi;                   ///< the Gramian factors' iteration
  double seconds = 0.0;                    ///< wall time of the whole reduction
  /// The common summary (sysid/summary.h), filled from the fields above: kOk, or kNotConverged
  /// (converged false).
  Summary summary;
};

/// Low-rank Gramian factors of a stable sparse descriptor model (the first half of ReduceSparse,
/// exposed for checks and for callers that want the factors):
///   P = Zp Zp^T  solves  A_d P A_d^T - P + B_d B_d^T = 0  (A_d = E^{-1} A, B_d = E^{-1} B),
///   Y = Zq Zq^T  solves  A^T Y A - E^T Y E + C^T C = 0,
/// so the observability Gramian of (A_d, C) is Q = E^T Y E and the Hankel singular values are
/// the singular values of Zq^T E Zp. Throws like ReduceSparse (options.order is not used).
struct LowRankGramians {
  Eigen::MatrixXd Zp;  ///< n x k_p
  Eigen::MatrixXd Zq;  ///< n x k_q
  LowRankAdiSummary adi;
};
LowRankGramians ComputeLowRankGramians(const SparseDescriptor& sys,
                                       const SparseReduceOptions& options);

/// Reduces a stable sparse descriptor model. Throws InputError for invalid options or an
/// unstable/singular model; returns converged = false (and no model) when the ADI iteration
/// exhausts its budget.
SparseReduceResult ReduceSparse(const SparseDescriptor& sys, const SparseReduceOptions& options);

}  // namespace sysid

#endif  // SYSID_SPARSE_MODEL_H_
