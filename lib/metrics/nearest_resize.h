// The "nearest" resizing rule of the official evaluation code.
#pragma once

#include <opencv2/core.hpp>

namespace hdc::metrics {

// Destination pixel (x, y) takes source pixel (floor(x * W_src / W_dst), floor(y * H_src / H_dst)),
// computed in exact integer arithmetic (the OpenCV INTER_NEAREST / PyTorch 'nearest' rule, not the
// pixel-centre INTER_NEAREST_EXACT one). Works for any element type; returns `src` itself (no
// copy) when it already has the requested size.
cv::Mat resize_nearest(const cv::Mat& src, int width, int height);

}  // namespace hdc::metrics
