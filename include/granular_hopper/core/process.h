// Running other programs without a shell: argument vectors, never a command line, so that no user text (a path, a
// launcher option) is ever interpreted by sh.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace granular_hopper::core {

/// Words of a launcher template such as "srun -n {ranks}", split at whitespace (no quoting, no expansion).
std::vector<std::string> SplitWords(const std::string& text);

/// The path a program would run from: `name` itself if it holds a '/' and is executable, else the first executable
/// of that name in a PATH directory; "" if there is none.
std::string FindProgram(const std::string& name);

/// A started child: its pid, and the read end of a pipe carrying its stdout and stderr (-1 without capture).
struct Child {
  pid_t pid = -1;
  int output_fd = -1;
};

/// Starts argv (argv[0] looked up on PATH) in `dir` ("" = the current directory), in a process group of its own when
/// `own_group` (so that a stop can end it and everything it started), its stdout and stderr on a pipe when `capture`.
/// Throws std::runtime_error naming the program if it cannot be started or is not found.
Child StartProgram(const std::vector<std::string>& argv, const std::string& dir = "", bool capture = false,
                   bool own_group = false);

/// Waits for a child (through EINTR): its exit status, or 128 + the signal that ended it.
int WaitProgram(pid_t pid);

/// Runs argv in dir and waits: its exit status (as WaitProgram), 127 if it cannot be started.
int RunProgram(const std::vector<std::string>& argv, const std::string& dir = "");

}  // namespace granular_hopper::core
