// The low-rank ADI iteration and its shift generator (internal/low_rank_adi.h).
#include "internal/low_rank_adi.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <utility>

#include "internal/number_format.h"
#include "internal/umfpack_pencil.h"
#include "sysid/error.h"

namespace sysid::internal {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;

std::string Str(double v) { return FormatG(v, 6); }

[[noreturn]] void ThrowUnstable(const std::string& source, const std::string& detail) {
  throw InputError(source, 0, 0,
                   "model is not stable: " + detail +
                       " (reduce needs every pole inside the unit circle; check E and A)");
}

// Columns of a tall factor with amortized O(n) appends (capacity doubling).
class ColumnStore {
 public:
  explicit ColumnStore(Index n) : data_(n, 16) {}
  void Append(const VectorXd& v) {
    if (k_ == data_.cols()) data_.conservativeResize(Eigen::NoChange, 2 * data_.cols());
    data_.col(k_++) = v;
  }
  Index cols() const { return k_; }
  auto Matrix() const { return data_.leftCols(k_); }
  MatrixXd Take() {
    data_.conservativeResize(Eigen::NoChange, k_);
    return std::move(data_);
  }

 private:
  MatrixXd data_;
  Index k_ = 0;
};

// One LR-ADI run for F X M^T + M X F^T + G G^T = 0 (residual-factor form, real arithmetic for
// complex-conjugate shift pairs: Algorithm 3 of [Benner2013]). `transposed` selects the dual
// equation: F = K^T, M = M^T (solved with the transposed factorization of K + p M).
struct AdiRun {
  AdiRun(Index n, const VectorXd& g, bool t)
      : Z(n), W(g), transposed(t), rhs_norm2(g.squaredNorm()) {}
  ColumnStore Z;
  VectorXd W;
  bool transposed;
  double rhs_norm2;
  double residual = 1.0;  // ||W W^T||_2 / ||G G^T||_2 = ||W||^2 / ||G||^2 (SISO)
  int steps = 0;
  bool converged = false;
  bool stopped = false;  // converged or budget exhausted
  Index last_cycle_start = 0;
};

// A Ritz pair in Re s >= 0 with a relative residual below this is an eigenvalue.
constexpr double kRitzEigenTol = 1e-6;

// The shifts of each cycle: Ritz values of the pencil (F, M) = (K, M), or (K^T, M^T) for the
// dual run, projected onto the span of each running factor's newest columns (the right-hand
// side's before the first step), near-duplicates dropped, `per_cycle` of them chosen by
// PenzlSelect, each replaced by a shift used before within `shift_reuse`.
class ShiftGenerator {
 public:
  ShiftGenerator(const SparseMatrixD& K, const SparseMatrixD& M, const SparseReduceOptions& options,
                 const std::string& source)
      : K_(K),
        M_(M),
        Kt_(K.transpose()),
        Mt_(M.transpose()),
        per_cycle_(options.shifts > 0 ? static_cast<size_t>(options.shifts) : 6),
        // Columns of each factor's recent span the pencil is projected onto for new shifts.
        projection_columns_(static_cast<Index>(std::max<size_t>(2 * per_cycle_, 8))),
        shift_reuse_(options.shift_reuse),
        source_(source) {}

  const SparseMatrixD& Mt() const { return Mt_; }

  // Appends the next cycle's shifts to `queue`; `pool` holds the distinct shifts used so far.
  void NextCycle(AdiRun (&runs)[2], const std::vector<cd>& pool, std::deque<cd>* queue) const {
    std::vector<cd> cand;
    for (AdiRun& r : runs) {
      if (r.stopped) continue;
      const Index k = r.Z.cols();
      if (k == 0) {
        AddRitz(r.W, r.transposed, &cand);  // initial: the span of the right-hand side
      } else {
        const Index take = std::min(k, std::max(projection_columns_, k - r.last_cycle_start));
        AddRitz(r.Z.Matrix().rightCols(take), r.transposed, &cand);
      }
      r.last_cycle_start = k;
    }
    // Drop near-duplicates.
    std::vector<cd> uniq;
    for (const cd& c : cand) {
      bool dup = false;
      for (const cd& u : uniq) dup = dup || std::abs(c - u) <= 1e-8 * std::abs(u);
      if (!dup) uniq.push_back(c);
    }
    // A shift close to one used before is replaced by it, to reuse its factorization. Close
    // is in the pseudo-hyperbolic distance of the left half-plane, |p - q| / |p + conj(q)|:
    // the ADI factor |(t - p) / (t + conj(p))| of an eigenvalue t changes little when p moves
    // by a small such distance, whatever the scale (docs/sparse.md, "Shift reuse").
    for (cd p : PenzlSelect(uniq, per_cycle_)) {
      double best = shift_reuse_;
      for (const cd& q : pool) {
        const double rho = std::abs(p - q) / std::abs(p + std::conj(q));
        if (rho < best) {
          best = rho;
          p = q;
        }
      }
      if (std::find(queue->begin(), queue->end(), p) == queue->end()) queue->push_back(p);
    }
  }

 private:
  // Ritz values of the pencil (F, Mop) projected onto span(U0) (Galerkin), into `cand`. Throws
  // (ThrowUnstable) when one in Re s >= 0 is an eigenvalue of the pencil.
  void AddRitz(const MatrixXd& U0, bool transposed, std::vector<cd>* cand) const {
    if (U0.cols() == 0) return;
    Eigen::ColPivHouseholderQR<MatrixXd> qr(U0);
    qr.setThreshold(1e-10);
    const Index rank = qr.rank();
    if (rank == 0) return;
    // Thin Q only (never the n x n Q).
    const MatrixXd U = qr.householderQ() * MatrixXd::Identity(U0.rows(), rank);
    const MatrixXd FU = transposed ? MatrixXd(Kt_ * U) : MatrixXd(K_ * U);
    const MatrixXd MU = transposed ? MatrixXd(Mt_ * U) : MatrixXd(M_ * U);
    const MatrixXd Fp = U.transpose() * FU, Mp = U.transpose() * MU;
    Eigen::PartialPivLU<MatrixXd> mlu(Mp);
    const MatrixXd H = mlu.solve(Fp);
    if (!H.allFinite()) return;
    Eigen::EigenSolver<MatrixXd> es(H);
    if (es.info() != Eigen::Success) return;
    for (Index k = 0; k < H.rows(); ++k) {
      cd th = es.eigenvalues()(k);
      if (!std::isfinite(th.real()) || !std::isfinite(th.imag())) continue;
      if (th.imag() < 0.0) continue;  // one of each conjugate pair
      if (std::abs(th.imag()) <= 1e-12 * std::abs(th)) th = th.real();
      if (th.real() >= 0.0) {
        // Is it an eigenvalue of the pencil (a pole outside the unit circle)?
        const VectorXcd y = es.eigenvectors().col(k);
        const VectorXcd fu = FU.cast<cd>() * y, mu = MU.cast<cd>() * y;
        const double rel = (fu - th * mu).norm() / (fu.norm() + std::abs(th) * mu.norm());
        if (rel < kRitzEigenTol) {
          const cd z = (1.0 + th) / (1.0 - th);
          ThrowUnstable(source_, "a pole at z = " + Str(z.real()) + (z.imag() < 0 ? " - " : " + ") +
                                     Str(std::abs(z.imag())) + "j, |z| = " + Str(std::abs(z)));
        }
        th = -std::conj(th);  // mirror into the left half-plane
      }
      if (th.real() == 0.0) continue;
      cand->push_back(th);
    }
  }

  const SparseMatrixD& K_;
  const SparseMatrixD& M_;
  const SparseMatrixD Kt_, Mt_;
  const size_t per_cycle_;
  const Index projection_columns_;
  const double shift_reuse_;
  const std::string& source_;
};

}  // namespace

std::vector<cd> PenzlSelect(const std::vector<cd>& cand, size_t count) {
  if (cand.size() <= count) return cand;
  std::vector<cd> full;  // closed under conjugation
  for (const cd& c : cand) {
    full.push_back(c);
    if (c.imag() != 0.0) full.push_back(std::conj(c));
  }
  auto s_of = [&](const cd& t, const std::vector<cd>& chosen) {
    double s = 1.0;
    for (const cd& p : chosen) {
      s *= std::abs(t - p) / std::abs(t + p);
      if (p.imag() != 0.0) s *= std::abs(t - std::conj(p)) / std::abs(t + std::conj(p));
    }
    return s;
  };
  std::vector<cd> chosen;
  // First: the candidate minimizing the max of s over the candidates.
  double best = std::numeric_limits<double>::infinity();
  size_t first = 0;
  for (size_t a = 0; a < cand.size(); ++a) {
    double worst = 0.0;
    for (const cd& t : full) worst = std::max(worst, s_of(t, {cand[a]}));
    if (worst < best) {
      best = worst;
      first = a;
    }
  }
  chosen.push_back(cand[first]);
  std::vector<bool> used(cand.size(), false);
  used[first] = true;
  while (chosen.size() < count) {
    double worst = -1.0;
    size_t pick = cand.size();
    for (size_t a = 0; a < cand.size(); ++a) {
      if (used[a]) continue;
      const double s = s_of(cand[a], chosen);
      if (s > worst) {
        worst = s;
        pick = a;
      }
    }
    if (pick == cand.size()) break;
    used[pick] = true;
    chosen.push_back(cand[pick]);
  }
  return chosen;
}

LowRankGramians LowRankAdi(const SparseMatrixD& K, const SparseMatrixD& M,
                           const VectorXd& g_controllability, const VectorXd& g_observability,
                           const SparseReduceOptions& options, const std::string& source) {
  const Index n = K.rows();
  const ShiftGenerator generator(K, M, options, source);
  const SparseMatrixD& Mt = generator.Mt();
  // K + p M for the ADI shifts p; the factorizations of recent shifts are kept for reuse.
  UmfPencil pencil(K, M, "reduce", options.factorization_memory);
  std::vector<cd> pool;  // the distinct shifts used so far

  LowRankGramians result;
  AdiRun runs[2] = {AdiRun(n, g_controllability, false), AdiRun(n, g_observability, true)};
  for (AdiRun& r : runs) {
    if (r.rhs_norm2 == 0.0) r.converged = r.stopped = true;  // zero Gramian
    r.residual = r.rhs_norm2 == 0.0 ? 0.0 : 1.0;
  }
  // Residual growth beyond this means a pole outside the unit circle (the ADI factor of an
  // eigenvalue in Re s > 0 exceeds 1 in modulus for every shift in Re p < 0). Only overflow
  // counts: the 2-norm of the residual of a stable but badly scaled model can grow by 1e9 in
  // one step (measured on the 20,000-state beam), so growth alone proves nothing; poles
  // outside are caught by the Ritz-pair test in the shift generation.
  constexpr double kDivergence = 1e300;

  std::deque<cd> queue;
  while (!(runs[0].stopped && runs[1].stopped)) {
    if (queue.empty()) generator.NextCycle(runs, pool, &queue);
    if (queue.empty()) {
      // No usable Ritz value (degenerate projection): fall back on a real shift from the
      // Rayleigh quotient magnitude of the pencil's diagonal.
      queue.push_back(-1.0);
    }
    const cd p = queue.front();
    queue.pop_front();
    if (std::find(pool.begin(), pool.end(), p) == pool.end()) pool.push_back(p);
    result.adi.shifts.push_back(p);
    if (!pencil.Factor(p)) {
      ThrowUnstable(source, "K + p M is singular at the ADI shift p = " + Str(p.real()) + " + " +
                                Str(p.imag()) + "j, so (1 - p) / (1 + p) is a pole");
    }
    for (AdiRun& r : runs) {
      if (r.stopped) continue;
      VectorXcd v = r.W.cast<cd>();
      pencil.Solve(v, r.transposed);
      const SparseMatrixD& Mop = r.transposed ? Mt : M;
      if (p.imag() == 0.0) {
        const VectorXd vr = v.real();
        r.W -= (2.0 * p.real()) * (Mop * vr);
        r.Z.Append(std::sqrt(-2.0 * p.real()) * vr);
        r.steps += 1;
      } else {
        const double gamma = 2.0 * std::sqrt(-p.real()), delta = p.real() / p.imag();
        const VectorXd vh = v.real() + delta * v.imag();
        r.W += (gamma * gamma) * (Mop * vh);
        r.Z.Append(gamma * vh);
        r.Z.Append((gamma * std::sqrt(delta * delta + 1.0)) * VectorXd(v.imag()));
        r.steps += 2;
      }
      r.residual = r.W.squaredNorm() / r.rhs_norm2;
      if (!std::isfinite(r.residual) || r.residual > kDivergence) {
        ThrowUnstable(source, "the ADI iteration diverges (relative residual " + Str(r.residual) +
                                  " after " + std::to_string(r.steps) + " steps)");
      }
      if (r.residual < options.tolerance) r.converged = r.stopped = true;
      if (r.steps >= options.max_iterations) r.stopped = true;
    }
  }
  LowRankAdiSummary& adi = result.adi;
  adi.iterations_controllability = runs[0].steps;
  adi.iterations_observability = runs[1].steps;
  adi.residual_controllability = runs[0].residual;
  adi.residual_observability = runs[1].residual;
  adi.converged = runs[0].converged && runs[1].converged;
  if (!adi.converged) {
    adi.message = "the low-rank ADI iteration did not converge within max_iterations = " +
                  std::to_string(options.max_iterations) + ": relative residual reached " +
                  Str(runs[0].residual) + " (controllability), " + Str(runs[1].residual) +
                  " (observability), tolerance " + Str(options.tolerance) +
                  " (raise max_iterations or the tolerance)";
  }
  result.Zp = runs[0].Z.Take();
  result.Zq = runs[1].Z.Take();
  adi.rank_controllability = static_cast<int>(result.Zp.cols());
  adi.rank_observability = static_cast<int>(result.Zq.cols());
  adi.factorizations = pencil.factorizations();
  adi.factorization_bytes = pencil.max_cached_bytes();
  adi.refinement_steps = pencil.refinement_steps();
  return result;
}

}  // namespace sysid::internal
