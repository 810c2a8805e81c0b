#include "granular_hopper/core/process.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace granular_hopper::core {

std::vector<std::string> SplitWords(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

namespace {

bool Executable(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

}  // namespace

std::string FindProgram(const std::string& name) {
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos) return Executable(name) ? name : "";
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (Executable(candidate)) return candidate;
  }
  return "";
}

Child StartProgram(const std::vector<std::string>& argv, const std::string& dir, bool capture, bool own_group) {
  if (argv.empty() || argv.front().empty()) throw std::runtime_error("no program to run");
  const std::string program = FindProgram(argv.front());
  if (program.empty()) throw std::runtime_error("'" + argv.front() + "' is not found (not on PATH or not executable)");
  // Everything the child needs is prepared before fork: after it, in a process with threads, only async-signal-safe
  // calls are made.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int fds[2] = {-1, -1};
  if (capture && ::pipe(fds) != 0) throw std::runtime_error("cannot start '" + argv.front() + "': no pipe");
  const pid_t pid = ::fork();
  if (pid < 0) {
    if (capture) ::close(fds[0]), ::close(fds[1]);
    throw std::runtime_error("cannot start '" + argv.front() + "': fork failed");
  }
  if (pid == 0) {
    if (own_group) ::setpgid(0, 0);
    if (capture) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::dup2(fds[1], STDERR_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
    }
    if (!dir.empty() && ::chdir(dir.c_str()) != 0) ::_exit(126);
    ::execv(program.c_str(), args.data());
    ::_exit(127);
  }
  if (own_group) ::setpgid(pid, pid);  // also here: the child may not have run yet when a stop comes
  Child c;
  c.pid = pid;
  if (capture) {
    ::close(fds[1]);
    c.output_fd = fds[0];
  }
  return c;
}

int WaitProgram(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 127;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

int RunProgram(const std::vector<std::string>& argv, const std::string& dir) {
  try {
    return WaitProgram(StartProgram(argv, dir).pid);
  } catch (const std::runtime_error&) {
    return 127;  // as a shell says of a program it cannot run
  }
}

}  // namespace granular_hopper::core
