#include "internal/suitesparse_memory.h"

#include <SuiteSparse_config.h>
#include <malloc.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace sysid::internal {
namespace {

constexpr size_t kHugePage = size_t{2} << 20;  // 2 MB
constexpr size_t kPage = 4096;

// Freed mappings kept for reuse: a factorization per frequency or shift frees and maps again
// blocks of about the same size, and fresh memory must be faulted in and zeroed by the kernel
// (sys time was 40 % of `bode --mtx` on the 2,000-state beam without this).
constexpr size_t kKeptFreeBlocks = 16;
constexpr size_t kKeptFreeBytes = size_t{512} << 20;

struct Registry {
  std::mutex mutex;
  std::unordered_map<void*, size_t> mapped;           // start -> mapped length, blocks in use
  std::vector<std::pair<void*, size_t>> free_blocks;  // kept for reuse, oldest first
};

Registry& Blocks() {
  static Registry* registry = new Registry;  // never destroyed: frees may come at exit
  return *registry;
}

size_t RoundUp(size_t n, size_t to) { return (n + to - 1) / to * to; }

// Records a block handed out as in use.
void* Register(void* block, size_t length) {
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.mapped[block] = length;
  return block;
}

// A kept free mapping of `length` to 2 `length` bytes (marked in use), or nullptr.
void* ReuseBlock(size_t length, size_t* got) {
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (size_t k = r.free_blocks.size(); k-- > 0;) {  // newest first
    const auto [block, have] = r.free_blocks[k];
    if (have >= length && have <= 2 * length) {
      r.free_blocks.erase(r.free_blocks.begin() + static_cast<long>(k));
      r.mapped[block] = have;
      *got = have;
      return block;
    }
  }
  return nullptr;
}

// A mapping of at least `bytes` (from kHugeBlockBytes on: aligned to 2 MB and advised to use
// huge pages), or nullptr; zero-filled when `zero` (a fresh mapping always is).
void* MapBlock(size_t bytes, bool zero = false) {
  const bool huge = bytes >= kHugeBlockBytes;
  const size_t length = RoundUp(bytes, huge ? kHugePage : kPage);
  size_t got = 0;
  if (void* block = ReuseBlock(length, &got)) {
    if (zero) std::memset(block, 0, got);
    return block;
  }
  if (!huge) {
    void* block = mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    return block == MAP_FAILED ? nullptr : Register(block, length);
  }
  const size_t padded = length + kHugePage;
  void* raw = mmap(nullptr, padded, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return nullptr;
  const auto start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = RoundUp(start, kHugePage);
  if (aligned > start) munmap(raw, aligned - start);
  const std::uintptr_t end = start + padded, used_end = aligned + length;
  if (end > used_end) munmap(reinterpret_cast<void*>(used_end), end - used_end);
  void* block = reinterpret_cast<void*>(aligned);
  madvise(block, length, MADV_HUGEPAGE);  // advice only: failure is harmless
  return Register(block, length);
}

}  // namespace

size_t MappedLength(void* p) {
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  const auto it = r.mapped.find(p);
  return it == r.mapped.end() ? 0 : it->second;
}

void* HugeMalloc(size_t bytes) {
  return bytes >= kMappedBlockBytes ? MapBlock(bytes) : std::malloc(bytes);
}

void* HugeCalloc(size_t count, size_t size) {
  if (size != 0 && count > SIZE_MAX / size) return nullptr;
  const size_t bytes = count * size;
  return bytes >= kMappedBlockBytes ? MapBlock(bytes, true) : std::calloc(count, size);
}

void HugeFree(void* p) {
  if (p == nullptr) return;
  Registry& r = Blocks();
  std::unique_lock<std::mutex> lock(r.mutex);
  const auto it = r.mapped.find(p);
  if (it == r.mapped.end()) {
    lock.unlock();
    std::free(p);
    return;
  }
  const size_t length = it->second;
  r.mapped.erase(it);
  r.free_blocks.emplace_back(p, length);
  // Keep the newest few; unmap the oldest beyond the limits.
  std::vector<std::pair<void*, size_t>> unmap;
  size_t kept = 0;
  for (const auto& b : r.free_blocks) kept += b.second;
  while (!r.free_blocks.empty() &&
         (r.free_blocks.size() > kKeptFreeBlocks || kept > kKeptFreeBytes)) {
    kept -= r.free_blocks.front().second;
    unmap.push_back(r.free_blocks.front());
    r.free_blocks.erase(r.free_blocks.begin());
  }
  lock.unlock();
  for (const auto& [block, bytes] : unmap) munmap(block, bytes);
}

void* HugeRealloc(void* p, size_t bytes) {
  if (p == nullptr) return HugeMalloc(bytes);
  const size_t old_length = MappedLength(p);
  if (old_length == 0 && bytes < kMappedBlockBytes) return std::realloc(p, bytes);
  if (old_length != 0 && bytes <= old_length && bytes >= kMappedBlockBytes) {
    // Shrink in place (UMFPACK allocates an upper bound and shrinks it when done).
    const size_t length = RoundUp(bytes, old_length >= kHugeBlockBytes ? kHugePage : kPage);
    if (length < old_length) {
      munmap(static_cast<char*>(p) + length, old_length - length);
      Registry& r = Blocks();
      std::lock_guard<std::mutex> lock(r.mutex);
      r.mapped[p] = length;
    }
    return p;
  }
  void* q = HugeMalloc(bytes);
  if (q == nullptr) return nullptr;  // p stays valid, as realloc promises
  // A block from malloc holds at most its usable size; a mapped one its length.
  const size_t old_bytes = old_length != 0 ? old_length : malloc_usable_size(p);
  std::memcpy(q, p, old_bytes < bytes ? old_bytes : bytes);
  HugeFree(p);
  return q;
}

void UseHugePagesForSuiteSparse() {
  static std::once_flag once;
  std::call_once(once, [] {
    SuiteSparse_config.malloc_func = HugeMalloc;
    SuiteSparse_config.calloc_func = HugeCalloc;
    SuiteSparse_config.realloc_func = HugeRealloc;
    SuiteSparse_config.free_func = HugeFree;
  });
}

}  // namespace sysid::internal
