#include "internal/simd.h"

#include <stdexcept>
#include <string>

namespace sysid::internal {

bool CpuHasAvx2() {
#ifdef SYSID_SIMD_X86
  // libgcc's and compiler-rt's check includes the operating system's saving of the ymm
  // registers (XCR0), not only the CPUID bit.
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

void CheckSimdVariant(SimdVariant variant, const char* kernel) {
  if (variant == SimdVariant::kAvx2 && !CpuHasAvx2()) {
    throw std::invalid_argument(std::string(kernel) +
                                ": the AVX2 variant needs a CPU with AVX2 (use kSse2)");
  }
}

}  // namespace sysid::internal
