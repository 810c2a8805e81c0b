// Storage for the DEM's big arrays: the per-pair ones the neighbour list allocates afresh at every rebuild, and the
// per-grain ones the pair loop reads its partners' data from.
//
// Fresh memory costs a page fault per 4 KiB page on first touch; on a virtual machine a fault took ~9 us, so a
// 40k-grain list (7 MB) cost 15 ms a rebuild, more than the rest of the rebuild, and a 10^6-grain list
// (~170 MB) would cost ~0.4 s. Blocks of 2 MiB and more are therefore mapped 2 MiB-aligned and marked for
// transparent huge pages (madvise), which makes that 512 times fewer faults where the kernel allows it (THP
// "always" or "madvise"); elsewhere they behave as ordinary memory. Huge pages also cover the partners' data
// with far fewer TLB entries: a step on the settled 40k bed took 2.2 ms instead of 3.0.
#pragma once

#include <cstddef>
#include <vector>

namespace granular_hopper::dem {

/// Raw blocks for LargeArrayAllocator, aligned to `alignment` (a power of two up to 4096): huge-page-backed from
/// kLargeBlockBytes, aligned operator new below it. Throws std::bad_alloc when the memory cannot be had.
void* AllocateLargeBlock(std::size_t bytes, std::size_t alignment);
void FreeLargeBlock(void* p, std::size_t bytes, std::size_t alignment) noexcept;
constexpr std::size_t kLargeBlockBytes = std::size_t{2} << 20;

template <typename T>
struct LargeArrayAllocator {
  using value_type = T;
  LargeArrayAllocator() = default;
  template <typename U>
  LargeArrayAllocator(const LargeArrayAllocator<U>&) {}  // NOLINT: allocators convert implicitly
  T* allocate(std::size_t n) { return static_cast<T*>(AllocateLargeBlock(n * sizeof(T), alignof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { FreeLargeBlock(p, n * sizeof(T), alignof(T)); }
  template <typename U>
  bool operator==(const LargeArrayAllocator<U>&) const {
    return true;
  }
  template <typename U>
  bool operator!=(const LargeArrayAllocator<U>&) const {
    return false;
  }
};

template <typename T>
using LargeArray = std::vector<T, LargeArrayAllocator<T>>;

}  // namespace granular_hopper::dem
