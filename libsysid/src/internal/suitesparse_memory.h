// Memory for SuiteSparse: large blocks on transparent huge pages.
//
// A sparse LU factorization of the 200,000-state strip model (scripts/gen_beam.py) writes about
// 150 MB of fresh memory. On 4 kB pages that is 37,000 page faults per factorization, which
// took a quarter of the whole reduction's time on this project's (virtualized) machines. Blocks
// of 4 MB or more are therefore mapped directly, aligned to 2 MB and advised MADV_HUGEPAGE
// (the kernel's default mode on Debian is "madvise"); blocks from 1 MB are mapped on ordinary
// pages, smaller ones come from malloc as before. The newest freed mappings (at most 16, 512 MB)
// are kept and handed out again, so a factorization per frequency or shift does not fault in
// and zero fresh memory each time (glibc's malloc returns such blocks to the kernel: page
// faults were 27 % of `bode --mtx` on the 2,000-state beam).
// Measured on the 20,000-state strip model: reduction 4.4 s -> 2.8 s.
#ifndef SYSID_INTERNAL_SUITESPARSE_MEMORY_H_
#define SYSID_INTERNAL_SUITESPARSE_MEMORY_H_

#include <cstddef>

namespace sysid::internal {

/// Installs the allocator in SuiteSparse_config (once; later calls do nothing). Blocks that
/// SuiteSparse allocated before stay valid: free and realloc tell the two kinds apart by a
/// registry of the mapped blocks, not by a header.
void UseHugePagesForSuiteSparse();

/// The allocator itself (malloc, calloc, realloc and free semantics), exposed for tests. Blocks
/// of kMappedBlockBytes or more are mappings (freed ones kept for reuse), from kHugeBlockBytes
/// on aligned to 2 MB on huge pages; a shrinking realloc of a mapping unmaps its tail in place;
/// a failed realloc leaves the block valid.
constexpr std::size_t kMappedBlockBytes = std::size_t{1} << 20;
constexpr std::size_t kHugeBlockBytes = std::size_t{4} << 20;
void* HugeMalloc(std::size_t bytes);
void* HugeCalloc(std::size_t count, std::size_t size);
void* HugeRealloc(void* p, std::size_t bytes);
void HugeFree(void* p);
/// The mapped length of a block from HugeMalloc, or 0 when it came from malloc.
std::size_t MappedLength(void* p);

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_SUITESPARSE_MEMORY_H_
