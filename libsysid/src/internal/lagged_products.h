// Lagged dot products, the inner loop of the Hankel Gram matrices (hankel_gram.h) and of the
// validation's correlation tests (validation.cc):
//   out[b] += sum_{k < len} x[k] y[k + b],  0 <= b < lags,
// with y holding len + lags - 1 values.
//
// Method: register blocking (issue 15, item 8). A pass over the samples serves a block of lags:
// each x value is loaded once for all of them, and every lag keeps its own four partial sums, so
// that the additions of different sums pipeline instead of waiting on one another. Two variants:
// SSE2 (the x86-64 baseline: two 2-wide accumulators per lag, blocks of 4 lags) and AVX2 (one
// 4-wide accumulator per lag, blocks of 8), the latter chosen at run time when the CPU has it
// (simd.h). Neither uses FMA.
//
// Summation order (fixed; the same in both variants, so their results agree bit for bit): for
// each b, the four partial sums
//   s_j = sum of fl(x[k] y[k + b]) over k = j, j + 4, j + 8, ... < len   (j = 0..3),
// each accumulated in increasing k from +0, and then
//   out[b] = out[b] + ((s_0 + s_2) + (s_1 + s_3)).
// Accuracy: each product passes through at most ceil(len / 4) + 2 roundings before it reaches
// out[b] (one multiplication, ceil(len / 4) - 1 additions in its partial sum, two in the
// reduction) plus one in the addition to out[b], so the error of one call is at most
// gamma_{ceil(len/4)+3} sum_k |x[k] y[k + b]| + u |out[b]|, gamma_m = m u / (1 - m u), u = 2^-53
// ([Higham2002], Sec. 3.1 and 4.2): about 4 times smaller a bound than one running sum's.
#ifndef SYSID_INTERNAL_LAGGED_PRODUCTS_H_
#define SYSID_INTERNAL_LAGGED_PRODUCTS_H_

#include <cstddef>

#include "internal/simd.h"

namespace sysid::internal {

/// out[b] += sum_{k < len} x[k] y[k + b] for 0 <= b < lags, in the order stated above, by the
/// fastest variant the CPU supports. Requires len >= 0, lags >= 0, and y[0 .. len + lags - 2].
void LaggedProducts(const double* x, const double* y, std::ptrdiff_t len, int lags, double* out);

/// The same by the given variant (kAvx2 only when CpuHasAvx2()).
void LaggedProducts(SimdVariant variant, const double* x, const double* y, std::ptrdiff_t len,
                    int lags, double* out);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_LAGGED_PRODUCTS_H_
