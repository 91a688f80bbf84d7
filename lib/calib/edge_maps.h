// Edge maps of the three things the colour check compares (RGB, raw depth, object mask), found
// with OpenCV's Canny and refined to sub-pixel positions along the gradient, so that RGB edges and
// depth/mask edges of the same step agree to a fraction of a pixel whichever side of the step
// Canny happens to mark.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hdc::calib {

struct EdgeMapOptions {
  double rgb_low = 40.0;  // Canny thresholds on the blurred grey image
  double rgb_high = 100.0;
  double rgb_blur_sigma = 1.0;
  // Depth discontinuities: Canny on the Sobel gradient of log depth, thresholds given as relative
  // depth steps between neighbours (5% = an edge).
  double depth_low_step = 0.025;
  double depth_high_step = 0.05;

  // "" when valid, else the field and its bound; the edge functions refuse invalid options
  // (CalibError).
  std::string invalid_reason() const;
};

struct EdgeMap {
  cv::Mat edges;  // CV_8UC1, 255 = edge pixel
  cv::Mat gx;     // CV_32FC1, the gradient the edges were found on (for sub-pixel refinement)
  cv::Mat gy;
};

// A sub-pixel edge point and its unit normal (the gradient direction).
struct EdgePoint {
  double x;
  double y;
  double nx;
  double ny;
  int px;  // the edge pixel it was refined from
  int py;
};

// rgb: CV_8UC3 (R,G,B).
EdgeMap rgb_edges(const cv::Mat& rgb, const EdgeMapOptions& options = {});
// depth: CV_32FC1 metres, 0/NaN = none; no edge is marked next to a missing pixel (hole borders
// are where the sensor failed, not necessarily where the scene has an edge).
EdgeMap depth_edges(const cv::Mat& depth, const EdgeMapOptions& options = {});
// mask: CV_8UC1, nonzero = object; the object boundary.
EdgeMap mask_edges(const cv::Mat& mask, const EdgeMapOptions& options = {});

// Edge pixels at least `margin` px from the border, each moved to the peak of a parabola through
// the gradient magnitude across the edge.
std::vector<EdgePoint> edge_points(const EdgeMap& map, int margin = 0);

}  // namespace hdc::calib
