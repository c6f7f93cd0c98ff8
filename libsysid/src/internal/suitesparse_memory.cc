#include "internal/suitesparse_memory.h"

#include <SuiteSparse_config.h>
#include <malloc.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <unordered_map>

namespace sysid::internal {
namespace {

constexpr size_t kHugePage = size_t{2} << 20;  // 2 MB
constexpr size_t kMapThreshold = size_t{4} << 20;

struct Registry {
  std::mutex mutex;
  std::unordered_map<void*, size_t> mapped;  // start -> mapped length
};

Registry& Blocks() {
  static Registry* registry = new Registry;  // never destroyed: frees may come at exit
  return *registry;
}

size_t RoundUp(size_t n, size_t to) { return (n + to - 1) / to * to; }

// A zero-filled mapping of at least `bytes`, aligned to 2 MB, or nullptr.
void* MapBlock(size_t bytes) {
  const size_t length = RoundUp(bytes, kHugePage);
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
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.mapped[block] = length;
  return block;
}

// The mapped length of `p`, or 0 when it came from malloc.
size_t MappedLength(void* p) {
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  const auto it = r.mapped.find(p);
  return it == r.mapped.end() ? 0 : it->second;
}

void* Malloc(size_t bytes) { return bytes >= kMapThreshold ? MapBlock(bytes) : std::malloc(bytes); }

void* Calloc(size_t count, size_t size) {
  if (size != 0 && count > SIZE_MAX / size) return nullptr;
  const size_t bytes = count * size;
  return bytes >= kMapThreshold ? MapBlock(bytes) : std::calloc(count, size);
}

void Free(void* p) {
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
  lock.unlock();
  munmap(p, length);
}

void* Realloc(void* p, size_t bytes) {
  if (p == nullptr) return Malloc(bytes);
  const size_t old_length = MappedLength(p);
  if (old_length == 0 && bytes < kMapThreshold) return std::realloc(p, bytes);
  if (old_length != 0 && bytes <= old_length && bytes >= kMapThreshold) {
    // Shrink in place (UMFPACK allocates an upper bound and shrinks it when done).
    const size_t length = RoundUp(bytes, kHugePage);
    if (length < old_length) {
      munmap(static_cast<char*>(p) + length, old_length - length);
      Registry& r = Blocks();
      std::lock_guard<std::mutex> lock(r.mutex);
      r.mapped[p] = length;
    }
    return p;
  }
  void* q = Malloc(bytes);
  if (q == nullptr) return nullptr;  // p stays valid, as realloc promises
  // A block from malloc holds at most its usable size; a mapped one its length.
  const size_t old_bytes = old_length != 0 ? old_length : malloc_usable_size(p);
  std::memcpy(q, p, old_bytes < bytes ? old_bytes : bytes);
  Free(p);
  return q;
}

}  // namespace

void UseHugePagesForSuiteSparse() {
  static std::once_flag once;
  std::call_once(once, [] {
    SuiteSparse_config.malloc_func = Malloc;
    SuiteSparse_config.calloc_func = Calloc;
    SuiteSparse_config.realloc_func = Realloc;
    SuiteSparse_config.free_func = Free;
  });
}

}  // namespace sysid::internal
