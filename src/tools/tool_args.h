// Small helpers shared by the command-line tools: number arguments and the package's own files.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "granular_hopper/core/errors.h"

namespace granular_hopper::tools {

/// "--flag 12.5" -> 12.5; anything that is not wholly a number is an error naming the flag.
inline double ParseNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') throw core::InvalidArgument(flag + " '" + text + "' is not a number");
  return v;
}

/// The value after the flag at argv[i] (and i moved onto it); an error naming the flag if there is none.
inline std::string NextArg(int argc, char** argv, int& i) {
  const std::string flag = argv[i];
  if (i + 1 >= argc) throw core::InvalidArgument(flag + " needs a value");
  return argv[++i];
}

/// roslaunch appends remapping arguments (__name:=..., __log:=...) to every node's command line; tools started
/// from a launch file skip them.
inline bool IsRosRemapArg(const std::string& arg) { return arg.find(":=") != std::string::npos; }

/// The package root: $GH_ROOT, else the first directory above the executable that holds `relative` (the build puts
/// executables in build/devel/lib/granular_hopper, links in .rosrun/); "." if none does.
inline std::string PackageRoot(const std::string& relative) {
  if (const char* env = std::getenv("GH_ROOT")) return env;
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  std::string p = n > 0 ? std::string(buf, n) : std::string(".");
  for (int up = 0; up < 6; ++up) {
    const auto slash = p.find_last_of('/');
    if (slash == std::string::npos) break;
    p = p.substr(0, slash);
    struct stat st;
    if (stat((p + "/" + relative).c_str(), &st) == 0) return p;
  }
  return ".";
}

}  // namespace granular_hopper::tools
