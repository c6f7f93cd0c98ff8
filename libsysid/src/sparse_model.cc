#include "sysid/sparse_model.h"

#include <klu.h>
#include <umfpack.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

#include <Eigen/SparseLU>

#include "internal/suitesparse_memory.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace sysid {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;

std::string Str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Dims(Index r, Index c) { return std::to_string(r) + " x " + std::to_string(c); }

// ------------------------------------------------------------------------------------------
// Sparse helpers.

SparseMatrixD Identity(int n) {
  SparseMatrixD I(n, n);
  I.setIdentity();
  I.makeCompressed();
  return I;
}

bool AllFinite(const SparseMatrixD& m) {
  for (Index k = 0; k < m.nonZeros(); ++k) {
    if (!std::isfinite(m.valuePtr()[k])) return false;
  }
  return true;
}

// The pencil X + s Y on the union of the two patterns, in KLU's compressed-column arrays.
struct Pencil {
  int n = 0;
  std::vector<int> p, i;
  std::vector<double> x, y;
};

Pencil MakePencil(const SparseMatrixD& X, const SparseMatrixD& Y) {
  Pencil out;
  out.n = static_cast<int>(X.rows());
  out.p.assign(out.n + 1, 0);
  out.i.reserve(X.nonZeros() + Y.nonZeros());
  out.x.reserve(X.nonZeros() + Y.nonZeros());
  out.y.reserve(X.nonZeros() + Y.nonZeros());
  for (int c = 0; c < out.n; ++c) {
    SparseMatrixD::InnerIterator a(X, c), b(Y, c);
    while (a || b) {
      const int ra = a ? a.row() : out.n, rb = b ? b.row() : out.n;
      const int r = std::min(ra, rb);
      out.i.push_back(r);
      out.x.push_back(ra == r ? a.value() : 0.0);
      out.y.push_back(rb == r ? b.value() : 0.0);
      if (ra == r) ++a;
      if (rb == r) ++b;
    }
    out.p[c + 1] = static_cast<int>(out.i.size());
  }
  return out;
}

// UMFPACK factorizations of X + s Y for many complex s. The factorizations of recent s are
// kept while they fit in `memory_bytes` (the newest always; the ADI iteration reuses shifts).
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
class UmfPencil {
 public:
  UmfPencil(const SparseMatrixD& X, const SparseMatrixD& Y, std::string what,
            double memory_bytes = 0.0)
      : pencil_(MakePencil(X, Y)), what_(std::move(what)), memory_bytes_(memory_bytes) {
    internal::UseHugePagesForSuiteSparse();
    umfpack_zi_defaults(control_);
    control_[UMFPACK_IRSTEP] = 0;  // refinement is ours (Solve)
    diagonal_.assign(pencil_.n, -1);
    for (int c = 0; c < pencil_.n; ++c) {
      for (int k = pencil_.p[c]; k < pencil_.p[c + 1]; ++k) {
        if (pencil_.i[k] == c) diagonal_[c] = k;
      }
    }
  }
  ~UmfPencil() {
    for (Factorization& f : cache_) umfpack_zi_free_numeric(&f.numeric);
    for (void*& sym : symbolic_) {
      if (sym != nullptr) umfpack_zi_free_symbolic(&sym);
    }
  }
  UmfPencil(const UmfPencil&) = delete;
  UmfPencil& operator=(const UmfPencil&) = delete;

  int n() const { return pencil_.n; }
  int factorizations() const { return factorizations_; }
  int refinement_steps() const { return refinement_steps_; }
  double max_cached_bytes() const { return max_cached_bytes_; }

  // Makes X + s Y the current matrix, factorizing it unless its factorization is kept.
  // Returns false when it is singular (a zero pivot).
  bool Factor(cd s) {
    SetValues(s);
    for (size_t k = 0; k < cache_.size(); ++k) {
      if (cache_[k].s == s) {
        std::rotate(cache_.begin(), cache_.begin() + static_cast<long>(k),
                    cache_.begin() + static_cast<long>(k) + 1);  // most recent first
        return true;
      }
    }
    const bool zero_diagonal = std::any_of(diagonal_.begin(), diagonal_.end(), [&](int k) {
      return k < 0 || (values_[2 * k] == 0.0 && values_[2 * k + 1] == 0.0);
    });
    void* symbolic = Symbolic(zero_diagonal ? 1 : 0);
    // Make room first: the new factorization is the one kept for certain.
    if (!cache_.empty()) {
      const double expected = cache_.front().bytes;
      while (!cache_.empty() && CachedBytes() + expected > memory_bytes_) {
        umfpack_zi_free_numeric(&cache_.back().numeric);
        cache_.pop_back();
      }
    }
    double info[UMFPACK_INFO];
    void* numeric = nullptr;
    const int status = umfpack_zi_numeric(pencil_.p.data(), pencil_.i.data(), values_.data(),
                                          nullptr, symbolic, &numeric, control_, info);
    ++factorizations_;
    if (status == UMFPACK_WARNING_singular_matrix) {
      umfpack_zi_free_numeric(&numeric);
      return false;
    }
    Check(status, "factorization");
    cache_.insert(
        cache_.begin(),
        Factorization{s, numeric, info[UMFPACK_NUMERIC_SIZE] * info[UMFPACK_SIZE_OF_UNIT]});
    max_cached_bytes_ = std::max(max_cached_bytes_, CachedBytes());
    return true;
  }

  // Solves (X + s Y) v = b, or its transpose (not conjugated), for the current s, in place.
  void Solve(VectorXcd& b, bool transposed) {
    VectorXcd x = SolveOnce(b, transposed);
    for (int step = 0; step < 2; ++step) {
      // Always the first step (unless the residual is exactly zero), the second when needed.
      VectorXcd r = b;
      if (BackwardError(x, &r, transposed) <= (step == 0 ? 0.0 : kMaxBackwardError)) break;
      x += SolveOnce(r, transposed);
      ++refinement_steps_;
    }
    b = std::move(x);
  }

 private:
  static constexpr double kMaxBackwardError = 2e-15;

  struct Factorization {
    cd s;
    void* numeric;
    double bytes;
  };

  double CachedBytes() const {
    double bytes = 0.0;
    for (const Factorization& f : cache_) bytes += f.bytes;
    return bytes;
  }

  void SetValues(cd s) {
    values_.resize(2 * pencil_.x.size());
    for (size_t k = 0; k < pencil_.x.size(); ++k) {
      const cd v = pencil_.x[k] + s * pencil_.y[k];
      values_[2 * k] = v.real();
      values_[2 * k + 1] = v.imag();
    }
  }

  VectorXcd SolveOnce(const VectorXcd& b, bool transposed) {
    VectorXcd x(b.size());
    double info[UMFPACK_INFO];
    Check(umfpack_zi_solve(transposed ? UMFPACK_Aat : UMFPACK_A, pencil_.p.data(), pencil_.i.data(),
                           values_.data(), nullptr, reinterpret_cast<double*>(x.data()), nullptr,
                           reinterpret_cast<const double*>(b.data()), nullptr,
                           cache_.front().numeric, control_, info),
          "solve");
    return x;
  }

  // On entry *r = b; on exit r = b - M x (M = X + s Y or its transpose). Returns
  // max_i |r_i| / (|M| |x| + |b|)_i, each complex modulus bounded by its 1-norm.
  double BackwardError(const VectorXcd& x, VectorXcd* r, bool transposed) const {
    auto norm1 = [](cd v) { return std::abs(v.real()) + std::abs(v.imag()); };
    VectorXd scale(pencil_.n);
    for (int i = 0; i < pencil_.n; ++i) scale(i) = norm1((*r)(i));
    const cd* m = reinterpret_cast<const cd*>(values_.data());
    for (int c = 0; c < pencil_.n; ++c) {
      for (int k = pencil_.p[c]; k < pencil_.p[c + 1]; ++k) {
        const int row = pencil_.i[k];
        if (transposed) {
          (*r)(c) -= m[k] * x(row);
          scale(c) += norm1(m[k]) * norm1(x(row));
        } else {
          (*r)(row) -= m[k] * x(c);
          scale(row) += norm1(m[k]) * norm1(x(c));
        }
      }
    }
    double omega = 0.0;
    for (int i = 0; i < pencil_.n; ++i) {
      const double ri = norm1((*r)(i));
      if (ri == 0.0) continue;
      omega =
          std::max(omega, scale(i) > 0.0 ? ri / scale(i) : std::numeric_limits<double>::infinity());
    }
    return omega;
  }

  // The symbolic analysis with the symmetric (0) or unsymmetric (1) strategy.
  void* Symbolic(int which) {
    if (symbolic_[which] == nullptr) {
      double control[UMFPACK_CONTROL], info[UMFPACK_INFO];
      std::copy(control_, control_ + UMFPACK_CONTROL, control);
      control[UMFPACK_STRATEGY] =
          which == 0 ? UMFPACK_STRATEGY_SYMMETRIC : UMFPACK_STRATEGY_UNSYMMETRIC;
      Check(umfpack_zi_symbolic(pencil_.n, pencil_.n, pencil_.p.data(), pencil_.i.data(),
                                values_.data(), nullptr, &symbolic_[which], control, info),
            "symbolic analysis");
    }
    return symbolic_[which];
  }

  void Check(int status, const char* step) const {
    if (status == UMFPACK_OK) return;
    throw std::runtime_error(what_ + ": UMFPACK " + step + " failed (status " +
                             std::to_string(status) +
                             (status == UMFPACK_ERROR_out_of_memory ? ", out of memory)" : ")"));
  }

  Pencil pencil_;
  std::string what_;
  double memory_bytes_;
  std::vector<int> diagonal_;   // index of each column's diagonal entry, -1 when not stored
  std::vector<double> values_;  // X + s Y for the current s, interleaved complex
  double control_[UMFPACK_CONTROL];
  void* symbolic_[2] = {nullptr, nullptr};
  std::vector<Factorization> cache_;  // most recently used first
  int factorizations_ = 0;
  int refinement_steps_ = 0;
  double max_cached_bytes_ = 0.0;
};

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

// Penzl's heuristic selection [Penzl2000] of `count` shifts from a set of candidate Ritz
// values (the set closed under conjugation, Re < 0): greedily add the candidate where the ADI
// rational function s(t) = prod_j |t - p_j| / |t + p_j| is largest over the candidates.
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

[[noreturn]] void ThrowUnstable(const SparseDescriptor& sys, const std::string& detail) {
  throw InputError(sys.source, 0, 0,
                   "model is not stable: " + detail +
                       " (reduce needs every pole inside the unit circle; check E and A)");
}

}  // namespace

// ------------------------------------------------------------------------------------------


void WriteMatrixMarket(const SparseMatrixD& m, const std::string& path) {
  std::string out = "%%MatrixMarket matrix coordinate real general\n";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%ld %ld %ld\n", static_cast<long>(m.rows()),
                static_cast<long>(m.cols()), static_cast<long>(m.nonZeros()));
  out += buf;
  out.reserve(out.size() + 40 * static_cast<size_t>(m.nonZeros()));
  for (int c = 0; c < m.outerSize(); ++c) {
    for (SparseMatrixD::InnerIterator it(m, c); it; ++it) {
      const int len =
          std::snprintf(buf, sizeof buf, "%ld %d %.17g\n", static_cast<long>(it.row()) + 1, c + 1, it.value());
      out.append(buf, static_cast<size_t>(len));
    }
  }
  WriteFileAtomic(path, out);
}

void SparseDescriptor::Validate() const {
  const Index n = A.rows();
  if (A.cols() != n) {
    throw InputError(source, 0, 0, "A is " + Dims(A.rows(), A.cols()) + ", it must be square");
  }
  if (!identity_E() && (E.rows() != n || E.cols() != n)) {
    throw InputError(source, 0, 0,
                     "E is " + Dims(E.rows(), E.cols()) + " but A is " + Dims(n, n) +
                         " (E must have A's size, or be empty for the identity)");
  }
  if (B.size() != n) {
    throw InputError(source, 0, 0,
                     "B has " + std::to_string(B.size()) + " rows but A is " + Dims(n, n) +
                         " (B must be n x 1)");
  }
  if (C.size() != n) {
    throw InputError(source, 0, 0,
                     "C has " + std::to_string(C.size()) + " columns but A is " + Dims(n, n) +
                         " (C must be 1 x n)");
  }
  if (!AllFinite(A) || !AllFinite(E) || !B.allFinite() || !C.allFinite() || !std::isfinite(D)) {
    throw InputError(source, 0, 0, "the model has a non-finite entry (fix E, A, B, C or D)");
  }
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    throw InputError(source, 0, 0,
                     "sample rate " + Str(sample_rate_hz) + " Hz must be positive and finite");
  }
}

void SparseDescriptor::CheckNonsingularE() const {
  if (identity_E()) return;
  const std::string file = source.empty() ? std::string("E") : source + "_E.mtx";
  Pencil pe = MakePencil(E, SparseMatrixD(E.rows(), E.cols()));
  klu_common common;
  klu_defaults(&common);
  klu_symbolic* symbolic = klu_analyze(pe.n, pe.p.data(), pe.i.data(), &common);
  if (symbolic == nullptr) {
    throw std::runtime_error(file + ": KLU symbolic analysis failed (status " +
                             std::to_string(common.status) + ")");
  }
  klu_numeric* numeric = klu_factor(pe.p.data(), pe.i.data(), pe.x.data(), symbolic, &common);
  if (numeric == nullptr) {
    const int status = common.status, col = common.singular_col;
    klu_free_symbolic(&symbolic, &common);
    if (status == KLU_SINGULAR) {
      throw InputError(file, 0, 0,
                       "E is singular (a zero pivot in its sparse LU factorization at column " +
                           std::to_string(col + 1) +
                           "): the model is not a regular descriptor system E x(k+1) = A x(k) "
                           "+ B u(k) (remove the algebraic constraints or fix E)");
    }
    throw std::runtime_error(file + ": KLU factorization of E failed (status " +
                             std::to_string(status) + ")");
  }
  // Reciprocal pivot ratio min |u_ii| / max |u_ii| of the row-scaled LU (klu_rcond). The 1-norm
  // condition estimate (klu_condest) is not used: the beams of scripts/gen_beam.py are badly
  // scaled but regular (condest 2e14 at 200 states, pivot ratio 6e-12 at 200,000 states: the
  // stiffness of a fine mesh spans (elements)^4), and a condition number measures scaling as
  // much as singularity. A pivot ratio at or below eps means a pivot is at the rounding level
  // of the largest: numerically singular.
  const int ok = klu_rcond(symbolic, numeric, &common);
  const double rcond = common.rcond;
  klu_free_numeric(&numeric, &common);
  klu_free_symbolic(&symbolic, &common);
  if (!ok) throw std::runtime_error(file + ": KLU pivot ratio failed");
  const double kMinRcond = std::numeric_limits<double>::epsilon();
  if (!(rcond > kMinRcond)) {
    throw InputError(file, 0, 0,
                     "E is numerically singular (reciprocal pivot ratio " + Str(rcond) +
                         " of its sparse LU, at rounding level " + Str(kMinRcond) +
                         "): fix E or remove the algebraic constraints");
  }
}

SparseDescriptor ReadSparseDescriptor(const std::string& prefix, double sample_rate_hz) {
  auto file_exists = [](const std::string& p) {
    std::FILE* f = std::fopen(p.c_str(), "rb");
    if (f == nullptr) return false;
    std::fclose(f);
    return true;
  };
  SparseDescriptor sys;
  sys.source = prefix;
  sys.sample_rate_hz = sample_rate_hz;
  const std::string fa = prefix + "_A.mtx", fb = prefix + "_B.mtx", fc = prefix + "_C.mtx";
  const std::string fe = prefix + "_E.mtx", fd = prefix + "_D.mtx";
  // Every file's declared size first (the banner and size line: cheap), so that a mismatch is
  // found before a large matrix is read (issue 16: after 15 s).
  {
    const auto [ar, ac] = ReadMatrixMarketSize(fa);
    const long n = ar;
    if (ac != n) throw InputError(fa, 0, 0, "A is " + Dims(ar, ac) + ", it must be square");
    if (file_exists(fe)) {
      const auto [er, ec] = ReadMatrixMarketSize(fe);
      if (er != n || ec != n) {
        throw InputError(fe, 0, 0,
                         fe + " is " + Dims(er, ec) + " but " + fa + " is " + Dims(n, n) +
                             " (E and A must have the same size)");
      }
    }
    const auto [br, bc] = ReadMatrixMarketSize(fb);
    if (br != n || bc != 1) {
      throw InputError(fb, 0, 0,
                       fb + " is " + Dims(br, bc) + " but " + fa + " is " + Dims(n, n) +
                           " (B must be " + Dims(n, 1) + ": one input)");
    }
    const auto [cr, cc] = ReadMatrixMarketSize(fc);
    if (cr != 1 || cc != n) {
      throw InputError(fc, 0, 0,
                       fc + " is " + Dims(cr, cc) + " but " + fa + " is " + Dims(n, n) +
                           " (C must be " + Dims(1, n) + ": one output)");
    }
    if (file_exists(fd)) {
      const auto [dr, dc] = ReadMatrixMarketSize(fd);
      if (dr != 1 || dc != 1) {
        throw InputError(fd, 0, 0, fd + " is " + Dims(dr, dc) + " (D must be 1 x 1)");
      }
    }
  }
  sys.A = ReadMatrixMarket(fa);
  const Index n = sys.A.rows();
  if (sys.A.cols() != n) {
    throw InputError(fa, 0, 0, "A is " + Dims(n, sys.A.cols()) + ", it must be square");
  }
  if (file_exists(fe)) {
    sys.E = ReadMatrixMarket(fe);
    if (sys.E.rows() != n || sys.E.cols() != n) {
      throw InputError(fe, 0, 0,
                       fe + " is " + Dims(sys.E.rows(), sys.E.cols()) + " but " + fa + " is " +
                           Dims(n, n) + " (E and A must have the same size)");
    }
  }
  const SparseMatrixD B = ReadMatrixMarket(fb);
  if (B.rows() != n || B.cols() != 1) {
    throw InputError(fb, 0, 0,
                     fb + " is " + Dims(B.rows(), B.cols()) + " but " + fa + " is " + Dims(n, n) +
                         " (B must be " + Dims(n, 1) + ": one input)");
  }
  const SparseMatrixD C = ReadMatrixMarket(fc);
  if (C.rows() != 1 || C.cols() != n) {
    throw InputError(fc, 0, 0,
                     fc + " is " + Dims(C.rows(), C.cols()) + " but " + fa + " is " + Dims(n, n) +
                         " (C must be " + Dims(1, n) + ": one output)");
  }
  sys.B = VectorXd(B.col(0));
  sys.C = Eigen::RowVectorXd(C.row(0));
  if (file_exists(fd)) {
    const SparseMatrixD Dm = ReadMatrixMarket(fd);
    if (Dm.rows() != 1 || Dm.cols() != 1) {
      throw InputError(fd, 0, 0,
                       fd + " is " + Dims(Dm.rows(), Dm.cols()) + " (D must be 1 x 1)");
    }
    sys.D = Dm.coeff(0, 0);
  }
  sys.Validate();
  sys.CheckNonsingularE();
  return sys;
}

StateSpace ToDense(const SparseDescriptor& sys, int max_order) {
  const int n = sys.order();
  if (n > max_order) {
    throw std::invalid_argument("ToDense: the model has " + std::to_string(n) +
                                " states, above max_order " + std::to_string(max_order) +
                                " (dense methods are for small models)");
  }
  StateSpace out;
  out.sample_rate_hz = sys.sample_rate_hz;
  out.D = sys.D;
  out.C = sys.C;
  if (sys.identity_E()) {
    out.A = MatrixXd(sys.A);
    out.B = sys.B;
    return out;
  }
  Eigen::SparseLU<SparseMatrixD> lu;
  lu.compute(sys.E);
  if (lu.info() != Eigen::Success) {
    throw std::invalid_argument("ToDense: E is singular (" + lu.lastErrorMessage() + ")");
  }
  out.A = lu.solve(MatrixXd(sys.A));
  out.B = lu.solve(sys.B);
  return out;
}

// ------------------------------------------------------------------------------------------

struct SparseFrequencyEvaluator::Impl {
  explicit Impl(const SparseDescriptor& s)
      : B(s.B.cast<cd>()),
        C(s.C.cast<cd>()),
        D(s.D),
        sample_rate_hz(s.sample_rate_hz),
        lu(-s.A, s.identity_E() ? Identity(s.order()) : s.E,
           "frequency response of " + (s.source.empty() ? std::string("the model") : s.source)) {}
  VectorXcd B;
  Eigen::RowVectorXcd C;
  double D;
  double sample_rate_hz;
  UmfPencil lu;  // -A + z E
};

SparseFrequencyEvaluator::SparseFrequencyEvaluator(const SparseDescriptor& sys) {
  sys.Validate();
  impl_ = std::make_unique<Impl>(sys);
}

SparseFrequencyEvaluator::~SparseFrequencyEvaluator() = default;

std::complex<double> SparseFrequencyEvaluator::AtZ(std::complex<double> z) const {
  Impl& m = *impl_;
  if (m.B.size() == 0) return m.D;
  if (!m.lu.Factor(z)) {
    return {std::numeric_limits<double>::infinity(), 0.0};  // z is a pole
  }
  VectorXcd x = m.B;
  m.lu.Solve(x, false);
  return m.D + (m.C * x).value();
}

std::complex<double> SparseFrequencyEvaluator::AtHz(double hz) const {
  const double w = 2.0 * M_PI * hz / impl_->sample_rate_hz;
  return AtZ(std::polar(1.0, w));
}

Eigen::VectorXcd SparseFrequencyEvaluator::AtHz(const std::vector<double>& hz) const {
  VectorXcd out(static_cast<Index>(hz.size()));
  for (size_t k = 0; k < hz.size(); ++k) out(static_cast<Index>(k)) = AtHz(hz[k]);
  return out;
}

// ------------------------------------------------------------------------------------------

std::string SparseReduceOptions::Validate() const {
  if (order < 1) return "--order is " + std::to_string(order) + ", must be at least 1";
  if (!(tolerance > 0.0 && tolerance < 1.0)) {
    return "tolerance " + Str(tolerance) + " must be in (0, 1) (relative ADI residual)";
  }
  if (max_iterations < 1) {
    return "max_iterations is " + std::to_string(max_iterations) + ", must be at least 1";
  }
  if (shifts < 0) return "shifts is " + std::to_string(shifts) + ", must be 0 (automatic) or more";
  if (!(shift_reuse >= 0.0 && shift_reuse < 1.0)) {
    return "shift_reuse " + Str(shift_reuse) + " must be in [0, 1) (pseudo-hyperbolic distance)";
  }
  if (!(factorization_memory >= 0.0)) {
    return "factorization_memory " + Str(factorization_memory) + " must be 0 or more (bytes)";
  }
  return "";
}

LowRankGramians ComputeLowRankGramians(const SparseDescriptor& sys,
                                       const SparseReduceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SparseReduceOptions checked = options;
  checked.order = std::max(1, options.order);  // not used here
  if (const std::string err = checked.Validate(); !err.empty()) throw InputError("", 0, 0, err);
  sys.Validate();
  const int n = sys.order();
  // Cayley transform z = (1 + s) / (1 - s): z E - A = (s M - K) / (1 - s) with M = A + E,
  // K = A - E (docs/sparse.md). |z| < 1 <=> Re s < 0.
  const SparseMatrixD E = sys.identity_E() ? Identity(n) : sys.E;
  const SparseMatrixD& As = sys.A;
  const VectorXd Bs = sys.B;
  const VectorXd Cs = sys.C.transpose();
  const SparseMatrixD M = As + E;
  const SparseMatrixD K = As - E;
  const SparseMatrixD Mt = M.transpose(), Kt = K.transpose();
  // K + p M for the ADI shifts p; the factorizations of recent shifts are kept for reuse.
  UmfPencil pencil(K, M, "reduce", options.factorization_memory);
  std::vector<cd> pool;  // the distinct shifts used so far

  LowRankGramians result;
  const double sqrt2 = std::sqrt(2.0);
  AdiRun runs[2] = {AdiRun(n, sqrt2 * Bs, false), AdiRun(n, sqrt2 * Cs, true)};
  for (AdiRun& r : runs) {
    if (r.rhs_norm2 == 0.0) r.converged = r.stopped = true;  // zero Gramian
    r.residual = r.rhs_norm2 == 0.0 ? 0.0 : 1.0;
  }
  const size_t per_cycle = options.shifts > 0 ? static_cast<size_t>(options.shifts) : 6;
  // Columns of each factor's recent span the pencil is projected onto for new shifts.
  const Index kProjectionColumns = static_cast<Index>(std::max<size_t>(2 * per_cycle, 8));
  // Residual growth beyond this means a pole outside the unit circle (the ADI factor of an
  // eigenvalue in Re s > 0 exceeds 1 in modulus for every shift in Re p < 0). Only overflow
  // counts: the 2-norm of the residual of a stable but badly scaled model can grow by 1e9 in
  // one step (measured on the 20,000-state beam), so growth alone proves nothing; poles
  // outside are caught by the Ritz-pair test in the shift generation.
  constexpr double kDivergence = 1e300;
  // A Ritz pair in Re s >= 0 with a relative residual below this is an eigenvalue.
  constexpr double kRitzEigenTol = 1e-6;

  std::deque<cd> queue;
  // Ritz values of the pencil (F, Mop) projected onto span(U) (Galerkin).
  auto add_ritz = [&](const MatrixXd& U0, bool transposed, std::vector<cd>* cand) {
    if (U0.cols() == 0) return;
    Eigen::ColPivHouseholderQR<MatrixXd> qr(U0);
    qr.setThreshold(1e-10);
    const Index rank = qr.rank();
    if (rank == 0) return;
    // Thin Q only (never the n x n Q).
    const MatrixXd U = qr.householderQ() * MatrixXd::Identity(U0.rows(), rank);
    const MatrixXd FU = transposed ? MatrixXd(Kt * U) : MatrixXd(K * U);
    const MatrixXd MU = transposed ? MatrixXd(Mt * U) : MatrixXd(M * U);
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
          ThrowUnstable(sys, "a pole at z = " + Str(z.real()) + (z.imag() < 0 ? " - " : " + ") +
                                 Str(std::abs(z.imag())) + "j, |z| = " + Str(std::abs(z)));
        }
        th = -std::conj(th);  // mirror into the left half-plane
      }
      if (th.real() == 0.0) continue;
      cand->push_back(th);
    }
  };
  auto new_shifts = [&]() {
    std::vector<cd> cand;
    for (AdiRun& r : runs) {
      if (r.stopped) continue;
      const Index k = r.Z.cols();
      if (k == 0) {
        add_ritz(r.W, r.transposed, &cand);  // initial: the span of the right-hand side
      } else {
        const Index take = std::min(k, std::max(kProjectionColumns, k - r.last_cycle_start));
        add_ritz(r.Z.Matrix().rightCols(take), r.transposed, &cand);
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
    for (cd p : PenzlSelect(uniq, per_cycle)) {
      double best = options.shift_reuse;
      for (const cd& q : pool) {
        const double rho = std::abs(p - q) / std::abs(p + std::conj(q));
        if (rho < best) {
          best = rho;
          p = q;
        }
      }
      if (std::find(queue.begin(), queue.end(), p) == queue.end()) queue.push_back(p);
    }
  };

  while (!(runs[0].stopped && runs[1].stopped)) {
    if (queue.empty()) new_shifts();
    if (queue.empty()) {
      // No usable Ritz value (degenerate projection): fall back on a real shift from the
      // Rayleigh quotient magnitude of the pencil's diagonal.
      queue.push_back(-1.0);
    }
    const cd p = queue.front();
    queue.pop_front();
    if (std::find(pool.begin(), pool.end(), p) == pool.end()) pool.push_back(p);
    result.shifts.push_back(p);
    if (!pencil.Factor(p)) {
      ThrowUnstable(sys, "K + p M is singular at the ADI shift p = " + Str(p.real()) + " + " +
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
        ThrowUnstable(sys, "the ADI iteration diverges (relative residual " + Str(r.residual) +
                               " after " + std::to_string(r.steps) + " steps)");
      }
      if (r.residual < options.tolerance) r.converged = r.stopped = true;
      if (r.steps >= options.max_iterations) r.stopped = true;
    }
  }
  result.iterations_controllability = runs[0].steps;
  result.iterations_observability = runs[1].steps;
  result.residual_controllability = runs[0].residual;
  result.residual_observability = runs[1].residual;
  result.converged = runs[0].converged && runs[1].converged;
  if (!result.converged) {
    result.message = "the low-rank ADI iteration did not converge within max_iterations = " +
                     std::to_string(options.max_iterations) +
                     ": relative residual reached " + Str(runs[0].residual) +
                     " (controllability), " + Str(runs[1].residual) +
                     " (observability), tolerance " + Str(options.tolerance) +
                     " (raise max_iterations or the tolerance)";
  }
  result.Zp = runs[0].Z.Take();
  result.Zq = runs[1].Z.Take();
  result.factorizations = pencil.factorizations();
  result.factorization_bytes = pencil.max_cached_bytes();
  result.refinement_steps = pencil.refinement_steps();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

SparseReduceResult ReduceSparse(const SparseDescriptor& sys, const SparseReduceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string err = options.Validate(); !err.empty()) throw InputError("", 0, 0, err);
  sys.Validate();
  const int n = sys.order();
  if (options.order >= n) {
    throw InputError("", 0, 0,
                     "--order " + std::to_string(options.order) + " must be below the model's " +
                         std::to_string(n) + " states");
  }
  SparseReduceResult result;
  LowRankGramians g = ComputeLowRankGramians(sys, options);
  result.iterations_controllability = g.iterations_controllability;
  result.iterations_observability = g.iterations_observability;
  result.residual_controllability = g.residual_controllability;
  result.residual_observability = g.residual_observability;
  result.rank_controllability = static_cast<int>(g.Zp.cols());
  result.rank_observability = static_cast<int>(g.Zq.cols());
  result.shifts = g.shifts;
  result.factorizations = g.factorizations;
  result.factorization_bytes = g.factorization_bytes;
  result.refinement_steps = g.refinement_steps;
  auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  if (!g.converged) {
    result.converged = false;
    result.message = g.message;
    result.seconds = elapsed();
    return result;
  }

  // Square-root balanced truncation. With P = Zp Zp^T (discrete controllability Gramian of
  // (E^{-1} A, E^{-1} B)) and Y = Zq Zq^T (A^T Y A - E^T Y E + C^T C = 0), the observability
  // Gramian of (E^{-1} A, C) is Q = E^T Y E, so the HSVs are the singular values of
  // (E^T Zq)^T Zp = Zq^T E Zp (docs/sparse.md).
  const MatrixXd& Zp = g.Zp;
  const MatrixXd& Zq = g.Zq;
  int r = options.order;
  if (Zp.cols() == 0 || Zq.cols() == 0) {
    result.converged = false;
    result.message = "the model's Hankel singular values are all zero (B or C is zero)";
    result.seconds = elapsed();
    return result;
  }
  const MatrixXd EZp = sys.identity_E() ? MatrixXd(Zp) : MatrixXd(sys.E * Zp);
  const MatrixXd S = Zq.transpose() * EZp;
  Eigen::BDCSVD<MatrixXd> svd(S, Eigen::ComputeThinU | Eigen::ComputeThinV);
  result.hankel_singular_values = svd.singularValues();
  const VectorXd& hsv = result.hankel_singular_values;
  const Index available = hsv.size();
  if (r > available || !(hsv(r - 1) > 1e-14 * hsv(0))) {
    // Balancing divides by sqrt(sigma_i): states with sigma_i below 1e-14 sigma_1 carry no
    // information the factors resolve, so the model is cut at the numerical rank instead (the
    // reduced model is then as accurate as the Gramian factors allow).
    Index nonzero = 0;
    while (nonzero < available && hsv(nonzero) > 1e-14 * hsv(0)) ++nonzero;
    if (nonzero == 0) {
      result.converged = false;
      result.message = "the Gramian factors are numerically zero (no state is reachable and "
                       "observable)";
      result.seconds = elapsed();
      return result;
    }
    result.warnings.push_back("only " + std::to_string(nonzero) +
                              " Hankel singular values are numerically nonzero (above 1e-14 "
                              "sigma_1): the reduced model has " + std::to_string(nonzero) +
                              " states, not " + std::to_string(r));
    r = nonzero;
  }
  result.error_bound = 2.0 * hsv.tail(available - r).sum();
  const VectorXd s_inv_sqrt = hsv.head(r).cwiseSqrt().cwiseInverse();
  const MatrixXd U1 = svd.matrixU().leftCols(r), V1 = svd.matrixV().leftCols(r);
  const MatrixXd Tr = Zp * V1 * s_inv_sqrt.asDiagonal();  // n x r
  const MatrixXd Lt = s_inv_sqrt.asDiagonal() * U1.transpose() * Zq.transpose();  // r x n
  // A_r = T_l E^{-1} A T_r with T_l = Lt E: no E^{-1} is needed.
  StateSpace red;
  red.sample_rate_hz = sys.sample_rate_hz;
  red.A = Lt * MatrixXd(sys.A * Tr);
  red.B = Lt * sys.B;
  red.C = sys.C * Tr;
  red.D = sys.D;
  if (!red.A.allFinite() || !red.B.allFinite() || !red.C.allFinite()) {
    result.converged = false;
    result.message = "the reduced model is not finite";
    result.seconds = elapsed();
    return result;
  }
  result.model = std::move(red);
  result.converged = true;
  result.seconds = elapsed();
  return result;
}

}  // namespace sysid
