// The process-wide stop request of SIGINT/SIGTERM, which every long loop of the core (bed preparation, sweeps) and
// of the nodes polls at least once a second of wall time.
#pragma once

#include <stdexcept>
#include <string>

namespace granular_hopper::core {

/// Async-signal-safe (a lock-free atomic store): call it from a signal handler.
void RequestStop();
bool StopRequested();
/// Withdraws the request: for a process that serves on after an interrupted job, and for tests.
void ClearStopRequest();

/// Thrown by a long loop that saw a stop request (`if (StopRequested()) throw Interrupted(...)`: the message is built
/// only then); what() names what was stopped.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace granular_hopper::core
