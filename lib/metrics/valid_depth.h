// The one test of a depth value that the geometric metrics use: finite and positive (0 is "no
// depth" in every dataset hdc-eval reads; NaN/Inf come from EXR and .npy files).
#pragma once

#include <cmath>

namespace hdc::metrics {

inline bool valid_depth(float z) { return std::isfinite(z) && z > 0.0f; }

}  // namespace hdc::metrics
