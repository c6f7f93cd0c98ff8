// The allocator flapkit gives SuiteSparse (libsysid/src/internal/suitesparse_memory.h): large
// blocks are 2 MB-aligned mappings on transparent huge pages (freed ones kept for reuse), small
// ones come from malloc, and realloc moves contents between the two kinds.
#include "internal/suitesparse_memory.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace suitesparse_memory_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using sysid::internal::HugeCalloc;
using sysid::internal::HugeFree;
using sysid::internal::HugeMalloc;
using sysid::internal::HugeRealloc;
using sysid::internal::kMappedBlockBytes;
using sysid::internal::MappedLength;

constexpr std::size_t kMB = std::size_t{1} << 20;

void Fill(void* p, std::size_t bytes) {
  auto* b = static_cast<unsigned char*>(p);
  for (std::size_t i = 0; i < bytes; ++i) b[i] = static_cast<unsigned char>(i * 131 + 7);
}

// The first index where the pattern of Fill is broken, or `bytes` when it holds throughout.
std::size_t FirstMismatch(const void* p, std::size_t bytes) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < bytes; ++i) {
    if (b[i] != static_cast<unsigned char>(i * 131 + 7)) return i;
  }
  return bytes;
}

TEST(SuiteSparseMemory, LargeBlocksAreAlignedMappingsAndSmallOnesAreNot) {
  void* big = HugeMalloc(10 * kMB + 3);
  ASSERT_NE(big, nullptr);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(big) % (2 * kMB), 0u);
  // Whole 2 MB pages: 12 MB fresh, or a kept free mapping of up to twice that.
  EXPECT_GE(MappedLength(big), 12 * kMB);
  EXPECT_LE(MappedLength(big), 24 * kMB);
  Fill(big, 10 * kMB + 3);
  EXPECT_EQ(FirstMismatch(big, 10 * kMB + 3), 10 * kMB + 3);
  HugeFree(big);
  EXPECT_EQ(MappedLength(big), 0u);

  void* small = HugeMalloc(kMappedBlockBytes - 1);
  ASSERT_NE(small, nullptr);
  EXPECT_EQ(MappedLength(small), 0u);
  HugeFree(small);
  void* mid = HugeMalloc(2 * kMB + 1);  // mapped on ordinary pages
  ASSERT_NE(mid, nullptr);
  EXPECT_GE(MappedLength(mid), 2 * kMB + 4096);
  EXPECT_LE(MappedLength(mid), 4 * kMB + 8192);
  Fill(mid, 2 * kMB + 1);
  EXPECT_EQ(FirstMismatch(mid, 2 * kMB + 1), 2 * kMB + 1);
  HugeFree(mid);
  HugeFree(nullptr);  // as free(nullptr)
}

TEST(SuiteSparseMemory, CallocZeroesLargeAndSmallBlocks) {
  // A freed mapping is kept for reuse: dirty one first, so that calloc may get it back.
  void* dirty = HugeMalloc(9 * kMB);
  ASSERT_NE(dirty, nullptr);
  Fill(dirty, 9 * kMB);
  HugeFree(dirty);
  for (std::size_t bytes : {std::size_t{1000}, 2 * kMB, 9 * kMB}) {
    auto* p = static_cast<unsigned char*>(HugeCalloc(bytes / 8, 8));
    ASSERT_NE(p, nullptr);
    std::size_t nonzero = 0;
    for (std::size_t i = 0; i < bytes; ++i) nonzero += p[i] != 0;
    EXPECT_EQ(nonzero, 0u) << bytes;
    HugeFree(p);
  }
  EXPECT_EQ(HugeCalloc(SIZE_MAX / 2, 4), nullptr);  // count * size overflows
}

// UMFPACK allocates an upper bound of its factors and shrinks it when done, and grows its work
// space: every path of realloc keeps the contents.
TEST(SuiteSparseMemory, ReallocKeepsContentsOnEveryPath) {
  // malloc -> malloc
  void* p = HugeMalloc(1000);
  Fill(p, 1000);
  p = HugeRealloc(p, 3000);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(FirstMismatch(p, 1000), 1000u);
  Fill(p, 3000);
  // malloc -> mapping (grows past the threshold)
  p = HugeRealloc(p, 6 * kMB);
  ASSERT_NE(p, nullptr);
  EXPECT_GE(MappedLength(p), 6 * kMB);
  EXPECT_EQ(FirstMismatch(p, 3000), 3000u);
  Fill(p, 6 * kMB);
  // mapping -> larger mapping (moves)
  p = HugeRealloc(p, 20 * kMB);
  ASSERT_NE(p, nullptr);
  EXPECT_GE(MappedLength(p), 20 * kMB);
  EXPECT_EQ(FirstMismatch(p, 6 * kMB), 6 * kMB);
  Fill(p, 20 * kMB);
  // mapping -> smaller mapping: in place, the tail unmapped
  void* q = HugeRealloc(p, 5 * kMB);
  EXPECT_EQ(q, p);
  EXPECT_EQ(MappedLength(q), 6 * kMB);
  EXPECT_EQ(FirstMismatch(q, 5 * kMB), 5 * kMB);
  // mapping -> malloc (shrinks below the threshold)
  q = HugeRealloc(q, kMappedBlockBytes / 2);
  ASSERT_NE(q, nullptr);
  EXPECT_EQ(MappedLength(q), 0u);
  EXPECT_EQ(FirstMismatch(q, kMappedBlockBytes / 2), kMappedBlockBytes / 2);
  HugeFree(q);
  // realloc(nullptr, n) is malloc(n)
  void* r = HugeRealloc(nullptr, 8 * kMB);
  ASSERT_NE(r, nullptr);
  EXPECT_GE(MappedLength(r), 8 * kMB);
  HugeFree(r);
}

// A block malloc made before the allocator was installed is freed by free.
TEST(SuiteSparseMemory, BlocksFromPlainMallocAreFreedByFree) {
  void* p = std::malloc(5 * kMB);  // large, but not a mapping of ours
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(MappedLength(p), 0u);
  Fill(p, 64);
  p = HugeRealloc(p, 7 * kMB);  // moves it into a mapping
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(FirstMismatch(p, 64), 64u);
  EXPECT_GE(MappedLength(p), 8 * kMB);
  HugeFree(p);
  void* s = std::malloc(100);
  HugeFree(s);  // no crash, and ASan/LSan see it freed
}

}  // namespace
}  // namespace suitesparse_memory_test
