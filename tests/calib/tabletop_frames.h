// Frames with known, injected misalignment for the calib tests: a tabletop scene (table, back
// wall, opaque boxes, one "transparent" box) ray-cast through known intrinsics.
#pragma once

#include <array>

#include "io/frame.h"

namespace hdc::calib::testing {

struct InjectedErrors {
  // Pose of the raw-depth camera in the GT camera's frame (what depth-to-depth recovers).
  std::array<double, 3> rotation_axis{0.0, 0.0, 1.0};
  double rotation_deg = 0.0;
  std::array<double, 3> translation_m{0.0, 0.0, 0.0};
  // The raw depth is stored divided by this, so the recovered scale (gt ~= scale * raw) is it.
  double depth_scale = 1.0;
  // The RGB camera's principal point is moved by this: content appears (dx, dy) px further.
  double rgb_dx_px = 0.0;
  double rgb_dy_px = 0.0;
  double noise_m = 0.0005;  // Gaussian raw-depth noise
};

io::Frame make_tabletop_frame(const InjectedErrors& errors = {}, int width = 640, int height = 480);

}  // namespace hdc::calib::testing
