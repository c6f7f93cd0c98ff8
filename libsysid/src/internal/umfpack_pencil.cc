// UmfPencil (internal/umfpack_pencil.h): the method and its measured choices are described there.
#include "internal/umfpack_pencil.h"

#include <umfpack.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "internal/suitesparse_memory.h"

namespace sysid::internal {

using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;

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

UmfPencil::UmfPencil(const SparseMatrixD& X, const SparseMatrixD& Y, std::string what,
                     double memory_bytes)
    : pencil_(MakePencil(X, Y)),
      what_(std::move(what)),
      memory_bytes_(memory_bytes),
      control_(UMFPACK_CONTROL) {
  UseHugePagesForSuiteSparse();
  umfpack_zi_defaults(control_.data());
  control_[UMFPACK_IRSTEP] = 0;  // refinement is ours (Solve)
  diagonal_.assign(pencil_.n, -1);
  for (int c = 0; c < pencil_.n; ++c) {
    for (int k = pencil_.p[c]; k < pencil_.p[c + 1]; ++k) {
      if (pencil_.i[k] == c) diagonal_[c] = k;
    }
  }
}

UmfPencil::~UmfPencil() {
  for (Factorization& f : cache_) umfpack_zi_free_numeric(&f.numeric);
  for (void*& sym : symbolic_) {
    if (sym != nullptr) umfpack_zi_free_symbolic(&sym);
  }
}

bool UmfPencil::Factor(cd s) {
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
  const int status = umfpack_zi_numeric(pencil_.p.data(), pencil_.i.data(), values_.data(), nullptr,
                                        symbolic, &numeric, control_.data(), info);
  ++factorizations_;
  if (status == UMFPACK_WARNING_singular_matrix) {
    umfpack_zi_free_numeric(&numeric);
    return false;
  }
  Check(status, "factorization");
  cache_.insert(cache_.begin(),
                Factorization{s, numeric, info[UMFPACK_NUMERIC_SIZE] * info[UMFPACK_SIZE_OF_UNIT]});
  max_cached_bytes_ = std::max(max_cached_bytes_, CachedBytes());
  return true;
}

void UmfPencil::Solve(VectorXcd& b, bool transposed) {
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

double UmfPencil::CachedBytes() const {
  double bytes = 0.0;
  for (const Factorization& f : cache_) bytes += f.bytes;
  return bytes;
}

void UmfPencil::SetValues(cd s) {
  values_.resize(2 * pencil_.x.size());
  for (size_t k = 0; k < pencil_.x.size(); ++k) {
    const cd v = pencil_.x[k] + s * pencil_.y[k];
    values_[2 * k] = v.real();
    values_[2 * k + 1] = v.imag();
  }
}

VectorXcd UmfPencil::SolveOnce(const VectorXcd& b, bool transposed) {
  VectorXcd x(b.size());
  double info[UMFPACK_INFO];
  Check(umfpack_zi_solve(transposed ? UMFPACK_Aat : UMFPACK_A, pencil_.p.data(), pencil_.i.data(),
                         values_.data(), nullptr, reinterpret_cast<double*>(x.data()), nullptr,
                         reinterpret_cast<const double*>(b.data()), nullptr, cache_.front().numeric,
                         control_.data(), info),
        "solve");
  return x;
}

double UmfPencil::BackwardError(const VectorXcd& x, VectorXcd* r, bool transposed) const {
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

void* UmfPencil::Symbolic(int which) {
  if (symbolic_[which] == nullptr) {
    double control[UMFPACK_CONTROL], info[UMFPACK_INFO];
    std::copy(control_.begin(), control_.end(), control);
    control[UMFPACK_STRATEGY] =
        which == 0 ? UMFPACK_STRATEGY_SYMMETRIC : UMFPACK_STRATEGY_UNSYMMETRIC;
    Check(umfpack_zi_symbolic(pencil_.n, pencil_.n, pencil_.p.data(), pencil_.i.data(),
                              values_.data(), nullptr, &symbolic_[which], control, info),
          "symbolic analysis");
  }
  return symbolic_[which];
}

void UmfPencil::Check(int status, const char* step) const {
  if (status == UMFPACK_OK) return;
  throw std::runtime_error(what_ + ": UMFPACK " + step + " failed (status " +
                           std::to_string(status) +
                           (status == UMFPACK_ERROR_out_of_memory ? ", out of memory)" : ")"));
}

}  // namespace sysid::internal
