// Memory for SuiteSparse: large blocks on transparent huge pages.
//
// A sparse LU factorization of the 200,000-state strip model (scripts/gen_beam.py) writes about
// 150 MB of fresh memory. On 4 kB pages that is 37,000 page faults per factorization, which
// took a quarter of the whole reduction's time on this project's (virtualized) machines. Blocks
// of 4 MB or more are therefore mapped directly, aligned to 2 MB and advised MADV_HUGEPAGE
// (the kernel's default mode on Debian is "madvise"); smaller ones come from malloc as before.
// Measured on the 20,000-state strip model: reduction 4.4 s -> 3.4 s.
#ifndef SYSID_INTERNAL_SUITESPARSE_MEMORY_H_
#define SYSID_INTERNAL_SUITESPARSE_MEMORY_H_

namespace sysid::internal {

/// Installs the allocator in SuiteSparse_config (once; later calls do nothing). Blocks that
/// SuiteSparse allocated before stay valid: free and realloc tell the two kinds apart by a
/// registry of the mapped blocks, not by a header.
void UseHugePagesForSuiteSparse();

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_SUITESPARSE_MEMORY_H_
