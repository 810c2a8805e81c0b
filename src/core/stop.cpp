#include "granular_hopper/core/stop.h"

#include <atomic>

namespace granular_hopper::core {

namespace {
std::atomic<bool> stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "a signal handler may only store a lock-free atomic");
}  // namespace

void RequestStop() { stop_requested = true; }
bool StopRequested() { return stop_requested; }
void ClearStopRequest() { stop_requested = false; }

}  // namespace granular_hopper::core
