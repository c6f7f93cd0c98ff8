// The low-rank ADI iteration for the Gramian factors of a sparse descriptor model
// (sysid::ComputeLowRankGramians, sysid/sparse_model.h; derivation in docs/sparse.md) and its
// shift generator.
//
// After the Cayley transform z = (1 + s) / (1 - s), with M = A + E and K = A - E, the discrete
// Stein equations of the model become the continuous Lyapunov equations
//   K P M^T + M P K^T + 2 B B^T = 0,   K^T Y M + M^T Y K + 2 C^T C = 0,
// each solved by LR-ADI in residual-factor form with real arithmetic for complex-conjugate
// shift pairs (Algorithm 3 of [Benner2013]); both share the shifts p and the factorizations of
// K + p M (internal/umfpack_pencil.h), the dual one solving with the transposed factorization.
// Shifts: per cycle, Ritz values of the pencil projected (Galerkin) onto the span of each
// factor's newest columns, mirrored into Re s < 0, chosen by Penzl's heuristic [Penzl2000]; a
// new shift within `shift_reuse` pseudo-hyperbolic distance of one used before is replaced by
// it, so that its factorization may be reused.
#ifndef SYSID_INTERNAL_LOW_RANK_ADI_H_
#define SYSID_INTERNAL_LOW_RANK_ADI_H_

#include <Eigen/Dense>
#include <complex>
#include <cstddef>
#include <string>
#include <vector>

#include "sysid/sparse_model.h"

namespace sysid::internal {

/// Penzl's heuristic selection [Penzl2000] of `count` shifts from a set of candidate Ritz
/// values (the set closed under conjugation, Re < 0): greedily add the candidate where the ADI
/// rational function s(t) = prod_j |t - p_j| / |t + p_j| is largest over the candidates.
std::vector<std::complex<double>> PenzlSelect(const std::vector<std::complex<double>>& cand,
                                              std::size_t count);

/// The two LR-ADI iterations above for the Cayley-transformed pencil (K, M) with right-hand
/// sides g_controllability = sqrt(2) B and g_observability = sqrt(2) C^T. Fills Zp, Zq and the
/// summary (all but `seconds`). Throws InputError naming `source` when the model is found
/// unstable (a Ritz pair that is a pole outside the unit circle, a singular K + p M, a
/// diverging residual); std::runtime_error when UMFPACK fails.
LowRankGramians LowRankAdi(const SparseMatrixD& K, const SparseMatrixD& M,
                           const Eigen::VectorXd& g_controllability,
                           const Eigen::VectorXd& g_observability,
                           const SparseReduceOptions& options, const std::string& source);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_LOW_RANK_ADI_H_
