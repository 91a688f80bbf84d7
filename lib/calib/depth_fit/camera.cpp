#include "depth_fit/camera.h"

#include <cmath>

#include "calib/error.h"

namespace hdc::calib::depth_fit {

Camera camera_for(const io::Intrinsics& k, const cv::Size& size) {
  if (!(k.fx > 0.0 && k.fy > 0.0 && std::isfinite(k.fx) && std::isfinite(k.fy) &&
        std::isfinite(k.cx) && std::isfinite(k.cy))) {
    throw CalibError("depth alignment: intrinsics have non-positive or non-finite focal length");
  }
  io::Intrinsics at = k;
  if (k.width > 0 && k.height > 0 && (k.width != size.width || k.height != size.height)) {
    at = k.scaled_to(size.width, size.height);
  }
  return {at.fx, at.fy, at.cx, at.cy, size.width, size.height};
}

}  // namespace hdc::calib::depth_fit
