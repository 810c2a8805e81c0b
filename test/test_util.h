// Shared by the gtest files: the message of the exception a call throws ("" if none).
#pragma once

#include <exception>
#include <string>

namespace gh_test {

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace gh_test
