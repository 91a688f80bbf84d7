// The depth images a fit works on: cleaned depths, the coarse-to-fine pyramid's levels, and the
// GT surface's local properties (smooth support, normals) that correspondences rely on.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>

#include "depth_fit/camera.h"

namespace hdc::calib::depth_fit {

inline bool has_depth(float d) { return std::isfinite(d) && d > 0.0f; }

// Depth with every "no depth" pixel as exactly 0, times `factor`.
cv::Mat clean_depth(const cv::Mat& depth, double factor);

// One pyramid level: depths at half the previous size (a 2x2 block keeps its mean only where all
// four pixels have depth and agree within 2 %, so no level invents surfaces across a jump).
struct Level {
  cv::Mat raw, gt;  // CV_32FC1, 0 = none
  cv::Mat usable;   // CV_8UC1, nonzero = outside the dilated mask
  Camera cam;
};

// The next coarser level.
Level half_level(const Level& l);

// The GT surface around a projected point: valid when the whole 4x4 bicubic support has depth
// and no discontinuity (a jump would make the interpolated surface meaningless).
bool support_is_smooth(const cv::Mat& gt, double u, double v);

// GT normal at a pixel from central differences of the GT point map, oriented towards the
// camera. False where a neighbour is missing or across a discontinuity. The step grows with the
// image (2 px up to 640 wide, 4 px at 1280): depth quantisation (half floats, millimetre PNGs)
// would otherwise dominate the normals of a finely sampled surface.
bool gt_normal(const cv::Mat& gt, const Camera& cam, int x, int y, Eigen::Vector3d* normal);

// A distance in metres as pixels at the level's median raw depth.
double pixels_at_median_depth(const Level& l, double metres);

}  // namespace hdc::calib::depth_fit
