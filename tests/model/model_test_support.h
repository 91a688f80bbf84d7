// Helpers shared by lib/model's test programs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "model/tensor.h"
#include "support/test_support.h"

namespace hdc::model_tests {

// A committed golden file, tests/model/golden/<name>.
inline std::filesystem::path golden(const std::string& name) {
  return hdc::test::source_dir() / "tests" / "model" / "golden" / name;
}

// Largest |a - b| over the elements; infinite where `a` holds a NaN or an infinity, so that a
// broken output never passes a tolerance.
inline double max_abs_diff(const model::Tensor& a, const model::Tensor& b) {
  EXPECT_EQ(a.shape(), b.shape());
  double m = 0.0;
  for (std::int64_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!std::isfinite(a[i])) return INFINITY;
    m = std::max(m, static_cast<double>(std::fabs(a[i] - b[i])));
  }
  return m;
}

}  // namespace hdc::model_tests
