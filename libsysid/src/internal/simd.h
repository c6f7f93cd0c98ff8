// Run-time choice between the SSE2 (x86-64 baseline) and AVX2 variants of a hot kernel (issue
// 15, item 8): the project builds for the baseline; a kernel may add an AVX2 variant, a plain
// function with __attribute__((target("avx2"))) chosen once through a function pointer when
// CpuHasAvx2(). The variants use no FMA and the same operation order, so their results are
// equal bit for bit (each kernel's test compares them). Kernels: lagged_products.h,
// modal_simulation.h, modal_gram.h.
#ifndef SYSID_INTERNAL_SIMD_H_
#define SYSID_INTERNAL_SIMD_H_

#if defined(__x86_64__) || defined(__i386__)
#define SYSID_SIMD_X86 1
#endif

namespace sysid::internal {

/// The variants of a kernel (for the tests, which compare them bit for bit).
enum class SimdVariant { kSse2, kAvx2 };

/// True when the CPU and the operating system support AVX2 (the ymm registers saved on context
/// switches), so that a kAvx2 variant can run. Always false off x86.
bool CpuHasAvx2();

/// Throws std::invalid_argument naming `kernel` when `variant` is kAvx2 and !CpuHasAvx2().
void CheckSimdVariant(SimdVariant variant, const char* kernel);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_SIMD_H_
