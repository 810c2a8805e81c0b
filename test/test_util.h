// Shared by the gtest files: the message of the exception a call throws ("" if none), a file's text.
#pragma once

#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

namespace gh_test {

// The whole text of a file ("" if it cannot be read).
inline std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// The concealed-case suites run a few cases of each table by default (all of them take ~25 min on 2 cores, and the
// default test run must stay well under 20); GH_ALL_CASES=1 runs every case (scripts/prove_cases does so from the
// bags, as a user would).
inline bool AllConcealedCases() {
  const char* all = std::getenv("GH_ALL_CASES");
  return all && std::string(all) == "1";
}

}  // namespace gh_test
