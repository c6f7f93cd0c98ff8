#include "internal/modal_simulation.h"

#include <stdexcept>

#ifdef SYSID_SIMD_X86
#include <immintrin.h>
#endif

namespace sysid::internal {

namespace {

using Arrays = ModalSimulator::Arrays;

std::ptrdiff_t RoundUp4(std::size_t n) { return static_cast<std::ptrdiff_t>((n + 3) / 4 * 4); }

#ifdef SYSID_SIMD_X86

// kT samples at a time (1 or 2): each group's coefficients and states are loaded once for
// them and the states stay in registers in between; Y[t] is sample t's lane sums.

// One 2-wide half (lanes 2h, 2h + 1) of the group of four 2 x 2 blocks at i.
template <int kT>
inline void PairsSse2(Arrays& m, std::ptrdiff_t i, const __m128d* uk, __m128d* Y) {
  const __m128d a11 = _mm_loadu_pd(&m.a11[i]), a12 = _mm_loadu_pd(&m.a12[i]);
  const __m128d a21 = _mm_loadu_pd(&m.a21[i]), a22 = _mm_loadu_pd(&m.a22[i]);
  const __m128d b1 = _mm_loadu_pd(&m.b1[i]), b2 = _mm_loadu_pd(&m.b2[i]);
  const __m128d c1 = _mm_loadu_pd(&m.c1[i]), c2 = _mm_loadu_pd(&m.c2[i]);
  __m128d p = _mm_loadu_pd(&m.p[i]), q = _mm_loadu_pd(&m.q[i]);
  for (int t = 0; t < kT; ++t) {
    Y[t] = _mm_add_pd(_mm_add_pd(Y[t], _mm_mul_pd(c1, p)), _mm_mul_pd(c2, q));
    const __m128d pn =
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(a11, p), _mm_mul_pd(b1, uk[t])), _mm_mul_pd(a12, q));
    q = _mm_add_pd(_mm_add_pd(_mm_mul_pd(a22, q), _mm_mul_pd(b2, uk[t])), _mm_mul_pd(a21, p));
    p = pn;
  }
  _mm_storeu_pd(&m.p[i], p);
  _mm_storeu_pd(&m.q[i], q);
}

template <int kT>
inline void SinglesSse2(Arrays& m, std::ptrdiff_t i, const __m128d* uk, __m128d* Y) {
  const __m128d a = _mm_loadu_pd(&m.a[i]), b = _mm_loadu_pd(&m.b[i]), c = _mm_loadu_pd(&m.c[i]);
  __m128d s = _mm_loadu_pd(&m.s[i]);
  for (int t = 0; t < kT; ++t) {
    Y[t] = _mm_add_pd(Y[t], _mm_mul_pd(c, s));
    s = _mm_add_pd(_mm_mul_pd(a, s), _mm_mul_pd(b, uk[t]));
  }
  _mm_storeu_pd(&m.s[i], s);
}

template <int kT>
inline void StepSse2(Arrays& m, const double* u, double* y) {
  __m128d uk[kT], lo[kT], hi[kT];  // lanes (0, 1) in lo, (2, 3) in hi
  for (int t = 0; t < kT; ++t) {
    uk[t] = _mm_set1_pd(u[t]);
    lo[t] = hi[t] = _mm_setzero_pd();
  }
  for (std::ptrdiff_t g = 0; g < m.pairs4; g += 4) {
    PairsSse2<kT>(m, g, uk, lo);
    PairsSse2<kT>(m, g + 2, uk, hi);
  }
  for (std::ptrdiff_t g = 0; g < m.singles4; g += 4) {
    SinglesSse2<kT>(m, g, uk, lo);
    SinglesSse2<kT>(m, g + 2, uk, hi);
  }
  for (int t = 0; t < kT; ++t) {
    const __m128d v = _mm_add_pd(lo[t], hi[t]);  // (Y0 + Y2, Y1 + Y3)
    y[t] = _mm_cvtsd_f64(_mm_add_sd(v, _mm_unpackhi_pd(v, v))) + m.D * u[t];
  }
}

void RunSse2(Arrays& m, const double* u, double* y, std::ptrdiff_t len) {
  std::ptrdiff_t k = 0;
  for (; k + 2 <= len; k += 2) StepSse2<2>(m, u + k, y + k);
  for (; k < len; ++k) StepSse2<1>(m, u + k, y + k);
}

template <int kT>
__attribute__((target("avx2"))) inline void StepAvx2(Arrays& m, const double* u, double* y) {
  __m256d uk[kT], Y[kT];
  for (int t = 0; t < kT; ++t) {
    uk[t] = _mm256_set1_pd(u[t]);
    Y[t] = _mm256_setzero_pd();
  }
  for (std::ptrdiff_t i = 0; i < m.pairs4; i += 4) {
    const __m256d a11 = _mm256_loadu_pd(&m.a11[i]), a12 = _mm256_loadu_pd(&m.a12[i]);
    const __m256d a21 = _mm256_loadu_pd(&m.a21[i]), a22 = _mm256_loadu_pd(&m.a22[i]);
    const __m256d b1 = _mm256_loadu_pd(&m.b1[i]), b2 = _mm256_loadu_pd(&m.b2[i]);
    const __m256d c1 = _mm256_loadu_pd(&m.c1[i]), c2 = _mm256_loadu_pd(&m.c2[i]);
    __m256d p = _mm256_loadu_pd(&m.p[i]), q = _mm256_loadu_pd(&m.q[i]);
    for (int t = 0; t < kT; ++t) {
      Y[t] = _mm256_add_pd(_mm256_add_pd(Y[t], _mm256_mul_pd(c1, p)), _mm256_mul_pd(c2, q));
      const __m256d pn = _mm256_add_pd(
          _mm256_add_pd(_mm256_mul_pd(a11, p), _mm256_mul_pd(b1, uk[t])), _mm256_mul_pd(a12, q));
      q = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a22, q), _mm256_mul_pd(b2, uk[t])),
                        _mm256_mul_pd(a21, p));
      p = pn;
    }
    _mm256_storeu_pd(&m.p[i], p);
    _mm256_storeu_pd(&m.q[i], q);
  }
  for (std::ptrdiff_t i = 0; i < m.singles4; i += 4) {
    const __m256d a = _mm256_loadu_pd(&m.a[i]), b = _mm256_loadu_pd(&m.b[i]);
    const __m256d c = _mm256_loadu_pd(&m.c[i]);
    __m256d s = _mm256_loadu_pd(&m.s[i]);
    for (int t = 0; t < kT; ++t) {
      Y[t] = _mm256_add_pd(Y[t], _mm256_mul_pd(c, s));
      s = _mm256_add_pd(_mm256_mul_pd(a, s), _mm256_mul_pd(b, uk[t]));
    }
    _mm256_storeu_pd(&m.s[i], s);
  }
  for (int t = 0; t < kT; ++t) {
    const __m128d v = _mm_add_pd(_mm256_castpd256_pd128(Y[t]), _mm256_extractf128_pd(Y[t], 1));
    y[t] = _mm_cvtsd_f64(_mm_add_sd(v, _mm_unpackhi_pd(v, v))) + m.D * u[t];
  }
}

__attribute__((target("avx2"))) void RunAvx2(Arrays& m, const double* u, double* y,
                                             std::ptrdiff_t len) {
  std::ptrdiff_t k = 0;
  for (; k + 2 <= len; k += 2) StepAvx2<2>(m, u + k, y + k);
  for (; k < len; ++k) StepAvx2<1>(m, u + k, y + k);
}

#else  // not x86: the same order in plain code

void RunPortable(Arrays& m, const double* u, double* y, std::ptrdiff_t len) {
  for (std::ptrdiff_t k = 0; k < len; ++k) {
    const double uk = u[k];
    double Y[4] = {0, 0, 0, 0};
    for (std::ptrdiff_t g = 0; g < m.pairs4; g += 4) {
      for (int j = 0; j < 4; ++j) {
        const std::ptrdiff_t i = g + j;
        const double p = m.p[i], q = m.q[i];
        Y[j] = (Y[j] + m.c1[i] * p) + m.c2[i] * q;
        m.p[i] = (m.a11[i] * p + m.b1[i] * uk) + m.a12[i] * q;
        m.q[i] = (m.a22[i] * q + m.b2[i] * uk) + m.a21[i] * p;
      }
    }
    for (std::ptrdiff_t g = 0; g < m.singles4; g += 4) {
      for (int j = 0; j < 4; ++j) {
        const std::ptrdiff_t i = g + j;
        Y[j] += m.c[i] * m.s[i];
        m.s[i] = m.a[i] * m.s[i] + m.b[i] * uk;
      }
    }
    y[k] = ((Y[0] + Y[2]) + (Y[1] + Y[3])) + m.D * uk;
  }
}

#endif

using Kernel = void (*)(Arrays&, const double*, double*, std::ptrdiff_t);

Kernel Best() {
#ifdef SYSID_SIMD_X86
  static const Kernel best = CpuHasAvx2() ? &RunAvx2 : &RunSse2;
  return best;
#else
  return &RunPortable;
#endif
}

// The blocks of A, taken greedily from the top; false when A is not block diagonal with them.
bool Blocks(const Eigen::MatrixXd& A, std::vector<Eigen::Index>* pairs,
            std::vector<Eigen::Index>* singles) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n) return false;
  for (Eigen::Index r = 0; r < n;) {
    const bool pair = r + 1 < n && (A(r + 1, r) != 0.0 || A(r, r + 1) != 0.0);
    const Eigen::Index size = pair ? 2 : 1;
    for (Eigen::Index a = r; a < r + size; ++a)
      for (Eigen::Index c = 0; c < n; ++c)
        if ((c < r || c >= r + size) && A(a, c) != 0.0) return false;
    (pair ? pairs : singles)->push_back(r);
    r += size;
  }
  return true;
}

}  // namespace

bool ModalSimulator::Applies(const Eigen::MatrixXd& A) {
  std::vector<Eigen::Index> pairs, singles;
  return Blocks(A, &pairs, &singles);
}

ModalSimulator::ModalSimulator(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                               const Eigen::RowVectorXd& C, double D) {
  if (!Blocks(A, &pair_at_, &single_at_) || B.size() != A.rows() || C.size() != A.rows()) {
    throw std::invalid_argument(
        "ModalSimulator: A must be block diagonal with 1 x 1 and 2 x 2 blocks, B and C of its "
        "order");
  }
  m_.D = D;
  m_.pairs4 = RoundUp4(pair_at_.size());
  m_.singles4 = RoundUp4(single_at_.size());
  const auto np = static_cast<std::size_t>(m_.pairs4), ns = static_cast<std::size_t>(m_.singles4);
  for (auto* v : {&m_.a11, &m_.a12, &m_.a21, &m_.a22, &m_.b1, &m_.b2, &m_.c1, &m_.c2, &m_.p, &m_.q})
    v->assign(np, 0.0);
  for (auto* v : {&m_.a, &m_.b, &m_.c, &m_.s}) v->assign(ns, 0.0);
  for (std::size_t i = 0; i < pair_at_.size(); ++i) {
    const Eigen::Index r = pair_at_[i];
    m_.a11[i] = A(r, r);
    m_.a12[i] = A(r, r + 1);
    m_.a21[i] = A(r + 1, r);
    m_.a22[i] = A(r + 1, r + 1);
    m_.b1[i] = B(r);
    m_.b2[i] = B(r + 1);
    m_.c1[i] = C(r);
    m_.c2[i] = C(r + 1);
  }
  for (std::size_t i = 0; i < single_at_.size(); ++i) {
    const Eigen::Index r = single_at_[i];
    m_.a[i] = A(r, r);
    m_.b[i] = B(r);
    m_.c[i] = C(r);
  }
}

void ModalSimulator::Run(const double* u, double* y, std::ptrdiff_t len) { Best()(m_, u, y, len); }

void ModalSimulator::Run(SimdVariant variant, const double* u, double* y, std::ptrdiff_t len) {
  CheckSimdVariant(variant, "ModalSimulator");
#ifdef SYSID_SIMD_X86
  (variant == SimdVariant::kAvx2 ? &RunAvx2 : &RunSse2)(m_, u, y, len);
#else
  RunPortable(m_, u, y, len);
#endif
}

Eigen::VectorXd ModalSimulator::State() const {
  Eigen::VectorXd x(static_cast<Eigen::Index>(2 * pair_at_.size() + single_at_.size()));
  for (std::size_t i = 0; i < pair_at_.size(); ++i) {
    x(pair_at_[i]) = m_.p[i];
    x(pair_at_[i] + 1) = m_.q[i];
  }
  for (std::size_t i = 0; i < single_at_.size(); ++i) x(single_at_[i]) = m_.s[i];
  return x;
}

}  // namespace sysid::internal
