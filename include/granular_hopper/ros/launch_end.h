// Ending a roslaunch cleanly when its main node is done.
//
// roslaunch ends a launch when a `required` node exits, but prints a red "REQUIRED process has died!" alarm even for
// a normal end. A node (or tool) that has finished its work instead asks its parent roslaunch to shut down, as Ctrl-C
// would, and waits to be stopped: roslaunch then never sees a required process die on its own. Under rostest, or
// when started by hand, the parent is not roslaunch and nothing happens. Header-only: the ROS-free tools use it too.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

namespace granular_hopper_ros {

namespace launch_end_detail {

inline std::string Basename(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace launch_end_detail

/// True when a command line (NUL-separated, as /proc/PID/cmdline) runs roslaunch: its program, or the script a
/// Python interpreter runs, is named roslaunch.
inline bool IsRoslaunchCommandLine(const std::string& cmdline) {
  // argv[0] is the interpreter (python3) or roslaunch itself; argv[1] the script when run through python.
  std::size_t start = 0;
  for (int i = 0; i < 2 && start < cmdline.size(); ++i) {
    const std::size_t end = cmdline.find('\0', start);
    const std::string arg = cmdline.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (launch_end_detail::Basename(arg) == "roslaunch") return true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return false;
}

/// If this process's parent is roslaunch: sends it SIGINT and waits up to wait_s of wall time for `stopped()` to turn
/// true (the node's own SIGINT handler; nullptr: until the signal ends the process). Returns whether it signalled.
inline bool EndParentLaunch(bool (*stopped)(), double wait_s = 10.0) {
  const pid_t parent = getppid();
  std::ifstream in("/proc/" + std::to_string(parent) + "/cmdline", std::ios::binary);
  const std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (parent <= 1 || !IsRoslaunchCommandLine(cmdline)) return false;
  // roslaunch's SIGINT may end this process before exit() would flush what it printed into a pipe.
  std::fflush(nullptr);
  if (kill(parent, SIGINT) != 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (std::chrono::steady_clock::now() < deadline && !(stopped && stopped())) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

/// True when argv holds roslaunch's remapping arguments (__name:=...): the process was started from a launch file.
inline bool StartedByLaunch(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]).rfind("__name:=", 0) == 0) return true;
  }
  return false;
}

}  // namespace granular_hopper_ros
