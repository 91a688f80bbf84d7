// The pinhole camera of a depth image, at that image's size.
#pragma once

#include <opencv2/core.hpp>

#include "io/intrinsics.h"

namespace hdc::calib::depth_fit {

struct Camera {
  double fx, fy, cx, cy;
  int width, height;
};

// The intrinsics at `size` (scaled where they were given for another size); throws CalibError
// for a non-positive or non-finite focal length.
Camera camera_for(const io::Intrinsics& k, const cv::Size& size);

}  // namespace hdc::calib::depth_fit
