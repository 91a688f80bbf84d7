// A picture of one frame's alignment for the HTML report.
#pragma once

#include <opencv2/core.hpp>

#include "calib/frame_alignment.h"
#include "io/frame.h"

namespace hdc::calib {

// BGR CV_8UC3 panel, 2 x 2 tiles (each at most `tile_width` wide):
//   top:    RGB edges (green) with raw-depth edges (red) and mask edges (blue), as captured |
//           the same with the depth/mask edges moved by the measured offsets
//   bottom: |GT - raw| before | |GT - corrected raw| after the depth-to-depth correction
//           (0..20 mm colour scale, grey = no depth in either).
cv::Mat render_alignment_overlay(const io::Frame& frame, const FrameAlignment& alignment,
                                 const EdgeMapOptions& edge_options = {}, int tile_width = 640);

}  // namespace hdc::calib
