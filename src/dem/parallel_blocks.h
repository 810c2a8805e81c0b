// Contiguous blocks of grains run in parallel, one block per thread: the DEM's passes share this split so that a
// thread keeps reading and writing the grains it wrote last (with one cache per core, a pass that reads the other
// thread's half moves those lines between caches).
#pragma once

#include <omp.h>

#include <cstdint>
#include <exception>
#include <vector>

namespace granular_hopper::dem::internal {

// Runs f(block, bound(block), bound(block + 1)) for each of `blocks` contiguous blocks, in parallel when blocks > 1.
// Block b always covers the same range and writes its own buffers, so results do not depend on thread scheduling; a
// single block runs inline, without OpenMP's overhead. An exception may not leave an OpenMP region (it would end
// the program): a block's is kept and the first block's rethrown after the region.
template <typename Bound, typename F>
void ForEachBlockOf(int blocks, Bound&& bound, F&& f) {
  if (blocks <= 1) {
    f(0, bound(0), bound(1));
    return;
  }
  std::vector<std::exception_ptr> failed(static_cast<std::size_t>(blocks));
#pragma omp parallel num_threads(blocks)
  {
    const int team = omp_get_num_threads();
    for (int b = omp_get_thread_num(); b < blocks; b += team) {
      try {
        f(b, bound(b), bound(b + 1));
      } catch (...) {
        failed[static_cast<std::size_t>(b)] = std::current_exception();
      }
    }
  }
  for (const std::exception_ptr& e : failed) {
    if (e) std::rethrow_exception(e);
  }
}

// Equal blocks of [0, n).
template <typename F>
void ForEachBlock(int blocks, std::int64_t n, F&& f) {
  ForEachBlockOf(
      blocks, [n, blocks](int b) { return n * b / blocks; }, f);
}

// As ForEachBlock, over the given block boundaries: block b covers [bounds[b], bounds[b + 1]).
template <typename F>
void ForEachRange(const std::vector<std::int64_t>& bounds, F&& f) {
  ForEachBlockOf(
      static_cast<int>(bounds.size()) - 1, [&bounds](int b) { return bounds[b]; }, f);
}

}  // namespace granular_hopper::dem::internal
