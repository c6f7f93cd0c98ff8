#include "flapkit/app.h"

#if defined(__GLIBC__) && defined(__linux__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#define FLAPKIT_HUGE_HEAP 1
#endif

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#undef FLAPKIT_HUGE_HEAP
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#undef FLAPKIT_HUGE_HEAP
#endif

namespace {

// The heap in 2 MB pages (issue 15, item 8; docs/identification.md, "The whole command").
// A record's signals and the identification's work arrays are a few MB each; glibc would map
// each of them separately and the kernel fault them in 4 KB at a time: 1,800 page faults for
// `identify` on the 200,000-sample record, each of them about 10 us on a virtual machine (a
// fifth of the command's time). Instead allocations up to 64 MB come from the heap, the heap
// first grows by 48 MB (address space only: untouched pages cost no memory), is never trimmed
// (the process is short-lived), and is marked for transparent huge pages, which the kernel
// then faults in 2 MB at a time: 515 page faults, and the largest resident set 19.9 MB
// instead of 18.1 MB. Larger allocations (records above ~4,000,000 samples) are still mapped
// on their own and returned when freed. Nothing here changes a result; where the kernel has
// no transparent huge pages, madvise fails and the heap keeps 4 KB pages.
void UseHugeHeap() {
#ifdef FLAPKIT_HUGE_HEAP
  constexpr std::size_t kGrow = std::size_t{48} << 20, kHuge = std::size_t{2} << 20;
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  void* block = malloc(kGrow);
  if (block == nullptr) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(block);
  const auto top = reinterpret_cast<std::uintptr_t>(sbrk(0));
  // Only a block that the heap itself holds (not one mapped apart from it).
  if (top >= begin + kGrow && top - begin < 2 * kGrow) {
    const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = top & ~(kHuge - 1);
    if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
  }
  free(block);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  UseHugeHeap();
  return flapkit::Main(argc, argv);
}
