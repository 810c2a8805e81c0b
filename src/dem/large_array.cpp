#include "granular_hopper/dem/large_array.h"

#include <sys/mman.h>

#include <cstdint>
#include <new>

namespace granular_hopper::dem {

namespace {

std::size_t RoundUp(std::size_t bytes) { return (bytes + kLargeBlockBytes - 1) / kLargeBlockBytes * kLargeBlockBytes; }

}  // namespace

void* AllocateLargeBlock(std::size_t bytes, std::size_t alignment) {
  if (bytes < kLargeBlockBytes) return ::operator new(bytes, std::align_val_t(alignment));
  const std::size_t size = RoundUp(bytes);
  // Over-map by one huge page and trim both ends, so the block starts on a 2 MiB boundary (a huge page can
  // only back an aligned 2 MiB range).
  const std::size_t mapped = size + kLargeBlockBytes;
  void* raw = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const std::uintptr_t start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (start + kLargeBlockBytes - 1) / kLargeBlockBytes * kLargeBlockBytes;
  if (aligned > start) munmap(raw, aligned - start);
  const std::uintptr_t tail = start + mapped - (aligned + size);
  if (tail > 0) munmap(reinterpret_cast<void*>(aligned + size), tail);
#ifdef MADV_HUGEPAGE
  madvise(reinterpret_cast<void*>(aligned), size, MADV_HUGEPAGE);  // a hint: refused, it is ordinary memory
#endif
  return reinterpret_cast<void*>(aligned);
}

void FreeLargeBlock(void* p, std::size_t bytes, std::size_t alignment) noexcept {
  if (p == nullptr) return;
  if (bytes < kLargeBlockBytes) {
    ::operator delete(p, std::align_val_t(alignment));
    return;
  }
  munmap(p, RoundUp(bytes));
}

}  // namespace granular_hopper::dem
