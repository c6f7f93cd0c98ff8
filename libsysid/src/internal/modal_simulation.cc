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

// One 2-wide half h (lanes 2h, 2h + 1) of a group of four blocks at i.
inline void PairsSse2(Arrays& m, std::ptrdiff_t i, __m128d uk, __m128d* P, __m128d* Q) {
  const __m128d p = _mm_loadu_pd(&m.p[i]), q = _mm_loadu_pd(&m.q[i]);
  *P = _mm_add_pd(*P, _mm_mul_pd(_mm_loadu_pd(&m.c1[i]), p));
  *Q = _mm_add_pd(*Q, _mm_mul_pd(_mm_loadu_pd(&m.c2[i]), q));
  const __m128d pn = _mm_add_pd(
      _mm_add_pd(_mm_mul_pd(_mm_loadu_pd(&m.a11[i]), p), _mm_mul_pd(_mm_loadu_pd(&m.b1[i]), uk)),
      _mm_mul_pd(_mm_loadu_pd(&m.a12[i]), q));
  const __m128d qn = _mm_add_pd(
      _mm_add_pd(_mm_mul_pd(_mm_loadu_pd(&m.a22[i]), q), _mm_mul_pd(_mm_loadu_pd(&m.b2[i]), uk)),
      _mm_mul_pd(_mm_loadu_pd(&m.a21[i]), p));
  _mm_storeu_pd(&m.p[i], pn);
  _mm_storeu_pd(&m.q[i], qn);
}

inline void SinglesSse2(Arrays& m, std::ptrdiff_t i, __m128d uk, __m128d* S) {
  const __m128d s = _mm_loadu_pd(&m.s[i]);
  *S = _mm_add_pd(*S, _mm_mul_pd(_mm_loadu_pd(&m.c[i]), s));
  _mm_storeu_pd(&m.s[i], _mm_add_pd(_mm_mul_pd(_mm_loadu_pd(&m.a[i]), s),
                                    _mm_mul_pd(_mm_loadu_pd(&m.b[i]), uk)));
}

void RunSse2(Arrays& m, const double* u, double* y, std::ptrdiff_t len) {
  for (std::ptrdiff_t k = 0; k < len; ++k) {
    const __m128d uk = _mm_set1_pd(u[k]);
    // Lanes (0, 1) in [0], (2, 3) in [1].
    __m128d P[2] = {_mm_setzero_pd(), _mm_setzero_pd()}, Q[2] = {P[0], P[1]}, S[2] = {P[0], P[1]};
    for (std::ptrdiff_t g = 0; g < m.pairs4; g += 4) {
      PairsSse2(m, g, uk, &P[0], &Q[0]);
      PairsSse2(m, g + 2, uk, &P[1], &Q[1]);
    }
    for (std::ptrdiff_t g = 0; g < m.singles4; g += 4) {
      SinglesSse2(m, g, uk, &S[0]);
      SinglesSse2(m, g + 2, uk, &S[1]);
    }
    const __m128d t01 = _mm_add_pd(_mm_add_pd(P[0], Q[0]), S[0]);
    const __m128d t23 = _mm_add_pd(_mm_add_pd(P[1], Q[1]), S[1]);
    const __m128d v = _mm_add_pd(t01, t23);  // (t0 + t2, t1 + t3)
    y[k] = _mm_cvtsd_f64(_mm_add_sd(v, _mm_unpackhi_pd(v, v))) + m.D * u[k];
  }
}

__attribute__((target("avx2"))) void RunAvx2(Arrays& m, const double* u, double* y,
                                             std::ptrdiff_t len) {
  for (std::ptrdiff_t k = 0; k < len; ++k) {
    const __m256d uk = _mm256_set1_pd(u[k]);
    __m256d P = _mm256_setzero_pd(), Q = P, S = P;
    for (std::ptrdiff_t i = 0; i < m.pairs4; i += 4) {
      const __m256d p = _mm256_loadu_pd(&m.p[i]), q = _mm256_loadu_pd(&m.q[i]);
      P = _mm256_add_pd(P, _mm256_mul_pd(_mm256_loadu_pd(&m.c1[i]), p));
      Q = _mm256_add_pd(Q, _mm256_mul_pd(_mm256_loadu_pd(&m.c2[i]), q));
      const __m256d pn = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(&m.a11[i]), p),
                                                     _mm256_mul_pd(_mm256_loadu_pd(&m.b1[i]), uk)),
                                       _mm256_mul_pd(_mm256_loadu_pd(&m.a12[i]), q));
      const __m256d qn = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(&m.a22[i]), q),
                                                     _mm256_mul_pd(_mm256_loadu_pd(&m.b2[i]), uk)),
                                       _mm256_mul_pd(_mm256_loadu_pd(&m.a21[i]), p));
      _mm256_storeu_pd(&m.p[i], pn);
      _mm256_storeu_pd(&m.q[i], qn);
    }
    for (std::ptrdiff_t i = 0; i < m.singles4; i += 4) {
      const __m256d s = _mm256_loadu_pd(&m.s[i]);
      S = _mm256_add_pd(S, _mm256_mul_pd(_mm256_loadu_pd(&m.c[i]), s));
      _mm256_storeu_pd(&m.s[i], _mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(&m.a[i]), s),
                                              _mm256_mul_pd(_mm256_loadu_pd(&m.b[i]), uk)));
    }
    const __m256d t = _mm256_add_pd(_mm256_add_pd(P, Q), S);
    const __m128d v = _mm_add_pd(_mm256_castpd256_pd128(t), _mm256_extractf128_pd(t, 1));
    y[k] = _mm_cvtsd_f64(_mm_add_sd(v, _mm_unpackhi_pd(v, v))) + m.D * u[k];
  }
}

#else  // not x86: the same order in plain code

void RunPortable(Arrays& m, const double* u, double* y, std::ptrdiff_t len) {
  for (std::ptrdiff_t k = 0; k < len; ++k) {
    const double uk = u[k];
    double P[4] = {0, 0, 0, 0}, Q[4] = {0, 0, 0, 0}, S[4] = {0, 0, 0, 0};
    for (std::ptrdiff_t g = 0; g < m.pairs4; g += 4) {
      for (int j = 0; j < 4; ++j) {
        const std::ptrdiff_t i = g + j;
        const double p = m.p[i], q = m.q[i];
        P[j] += m.c1[i] * p;
        Q[j] += m.c2[i] * q;
        m.p[i] = (m.a11[i] * p + m.b1[i] * uk) + m.a12[i] * q;
        m.q[i] = (m.a22[i] * q + m.b2[i] * uk) + m.a21[i] * p;
      }
    }
    for (std::ptrdiff_t g = 0; g < m.singles4; g += 4) {
      for (int j = 0; j < 4; ++j) {
        const std::ptrdiff_t i = g + j;
        S[j] += m.c[i] * m.s[i];
        m.s[i] = m.a[i] * m.s[i] + m.b[i] * uk;
      }
    }
    double t[4];
    for (int j = 0; j < 4; ++j) t[j] = (P[j] + Q[j]) + S[j];
    y[k] = ((t[0] + t[2]) + (t[1] + t[3])) + m.D * uk;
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
