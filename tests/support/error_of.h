#pragma once
// The message of the E that f() throws; a test failure (and "") where it throws none.
#include <gtest/gtest.h>

#include <string>

namespace hdc::test {

template <typename E, typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception of the expected type";
  return {};
}

}  // namespace hdc::test
