#include "internal/lagged_products.h"

#ifdef SYSID_SIMD_X86
#include <immintrin.h>
#endif

namespace sysid::internal {

namespace {

// Adds the samples k = len4 .. len - 1 (fewer than 4) to the partial sums s_0 .. s_3 (sample
// len4 + j to s_j, as k = len4 + j is j mod 4) and the reduction (s_0 + s_2) + (s_1 + s_3) to
// *out: the end of every variant, so that they all finish in the same order.
inline void Finish(double* s, const double* x, const double* y, std::ptrdiff_t len4,
                   std::ptrdiff_t len, double* out) {
  for (std::ptrdiff_t k = len4; k < len; ++k) s[k - len4] += x[k] * y[k];
  *out += (s[0] + s[2]) + (s[1] + s[3]);
}

#ifdef SYSID_SIMD_X86

// NL lags b0 .. b0 + NL - 1 (y already advanced by b0) in one pass: two 2-wide accumulators per
// lag, lanes (s_0, s_1) and (s_2, s_3).
template <int NL>
void BlockSse2(const double* x, const double* y, std::ptrdiff_t len, double* out) {
  __m128d lo[NL], hi[NL];
  for (int j = 0; j < NL; ++j) lo[j] = hi[j] = _mm_setzero_pd();
  const std::ptrdiff_t len4 = len - len % 4;
  for (std::ptrdiff_t k = 0; k < len4; k += 4) {
    const __m128d x0 = _mm_loadu_pd(x + k), x1 = _mm_loadu_pd(x + k + 2);
    for (int j = 0; j < NL; ++j) {
      lo[j] = _mm_add_pd(lo[j], _mm_mul_pd(x0, _mm_loadu_pd(y + k + j)));
      hi[j] = _mm_add_pd(hi[j], _mm_mul_pd(x1, _mm_loadu_pd(y + k + j + 2)));
    }
  }
  for (int j = 0; j < NL; ++j) {
    double s[4];
    _mm_storeu_pd(s, lo[j]);
    _mm_storeu_pd(s + 2, hi[j]);
    Finish(s, x, y + j, len4, len, out + j);
  }
}

void RunSse2(const double* x, const double* y, std::ptrdiff_t len, int lags, double* out) {
  int b = 0;
  for (; b + 4 <= lags; b += 4) BlockSse2<4>(x, y + b, len, out + b);
  for (; b < lags; ++b) BlockSse2<1>(x, y + b, len, out + b);
}

// The same with one 4-wide accumulator per lag, lanes (s_0, s_1, s_2, s_3), and blocks of 8
// lags (8 accumulators, one x register: 16 ymm registers hold them). AVX2 without FMA: the
// multiplication and the addition round separately, as in BlockSse2.
template <int NL>
__attribute__((target("avx2"))) void BlockAvx2(const double* x, const double* y, std::ptrdiff_t len,
                                               double* out) {
  __m256d acc[NL];
  for (int j = 0; j < NL; ++j) acc[j] = _mm256_setzero_pd();
  const std::ptrdiff_t len4 = len - len % 4;
  for (std::ptrdiff_t k = 0; k < len4; k += 4) {
    const __m256d xv = _mm256_loadu_pd(x + k);
    for (int j = 0; j < NL; ++j) {
      acc[j] = _mm256_add_pd(acc[j], _mm256_mul_pd(xv, _mm256_loadu_pd(y + k + j)));
    }
  }
  for (int j = 0; j < NL; ++j) {
    double s[4];
    _mm256_storeu_pd(s, acc[j]);
    Finish(s, x, y + j, len4, len, out + j);
  }
}

__attribute__((target("avx2"))) void RunAvx2(const double* x, const double* y, std::ptrdiff_t len,
                                             int lags, double* out) {
  int b = 0;
  for (; b + 8 <= lags; b += 8) BlockAvx2<8>(x, y + b, len, out + b);
  for (; b + 4 <= lags; b += 4) BlockAvx2<4>(x, y + b, len, out + b);
  for (; b < lags; ++b) BlockAvx2<1>(x, y + b, len, out + b);
}

#else  // not x86: the same order in plain code

void RunPortable(const double* x, const double* y, std::ptrdiff_t len, int lags, double* out) {
  const std::ptrdiff_t len4 = len - len % 4;
  for (int b = 0; b < lags; ++b) {
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    for (std::ptrdiff_t k = 0; k < len4; k += 4)
      for (int j = 0; j < 4; ++j) s[j] += x[k + j] * y[b + k + j];
    Finish(s, x, y + b, len4, len, out + b);
  }
}

#endif

using Kernel = void (*)(const double*, const double*, std::ptrdiff_t, int, double*);

// Chosen once: the AVX2 variant when the CPU has it.
Kernel Best() {
#ifdef SYSID_SIMD_X86
  static const Kernel best = CpuHasAvx2() ? &RunAvx2 : &RunSse2;
  return best;
#else
  return &RunPortable;
#endif
}

}  // namespace

void LaggedProducts(const double* x, const double* y, std::ptrdiff_t len, int lags, double* out) {
  Best()(x, y, len, lags, out);
}

void LaggedProducts(SimdVariant variant, const double* x, const double* y, std::ptrdiff_t len,
                    int lags, double* out) {
  CheckSimdVariant(variant, "LaggedProducts");
#ifdef SYSID_SIMD_X86
  if (variant == SimdVariant::kAvx2) {
    RunAvx2(x, y, len, lags, out);
  } else {
    RunSse2(x, y, len, lags, out);
  }
#else
  RunPortable(x, y, len, lags, out);
#endif
}

}  // namespace sysid::internal
