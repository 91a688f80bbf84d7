// Pinhole intrinsics at a stated resolution.
#pragma once

namespace hdc::io {

struct Intrinsics {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  int width = 0;  // the resolution these values are expressed at
  int height = 0;

  // The same camera at another image size: fx and cx scale with the width, fy and cy with the
  // height (the rule the TransCG and ClearGrasp loaders use when they resize).
  Intrinsics scaled_to(int new_width, int new_height) const {
    const double sx = static_cast<double>(new_width) / width;
    const double sy = static_cast<double>(new_height) / height;
    return {fx * sx, fy * sy, cx * sx, cy * sy, new_width, new_height};
  }
};

}  // namespace hdc::io
