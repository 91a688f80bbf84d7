// Local plane fits of a depth image, used by the depth-to-depth check to take the storage
// quantisation out of the GT and most of the sensor noise out of the raw depth before the fit.
//
// Why both matter (tabletop frames, 1280x720, 1.5 mm noise at 1 m):
//  - A quantised tilted plane (millimetre PNG, half float) is a staircase. Compared at pixel
//    centres it favours poses that land between the steps, where bicubic interpolation smooths
//    them: 4 % of the robust cost, more than a 0.1 deg rotation changes it.
//  - Noise along the view ray in a raw point is noise in the lever arm of the scale and the
//    rotation as well as in the residual. The two correlate and bias a least-squares fit (errors
//    in variables): the scale by about -(noise variance) / (spread of the points along their
//    normals), -0.15 to -0.35 % with one to three small objects on a table.
// A plane fit over a window is exact on a plane and removes both; on a curved surface (an
// object's side near its outline) its value at the centre is biased by the curvature, so it is
// used only where the GT, which has no sensor noise, says the window is planar.
#pragma once

#include <opencv2/core.hpp>

namespace hdc::calib {

struct LocalPlanes {
  // CV_32FC1 each: the value at the pixel's centre of the least-squares plane through the
  // pixels of its (2 radius + 1)^2 window on the same surface (within 1 cm + 2 % of its depth),
  // and the RMS of that fit; 0 in both where the pixel has no depth, or fewer than 6 such
  // neighbours, or only collinear ones.
  cv::Mat value;
  cv::Mat rms;
};

// depth: CV_32FC1, 0 = no depth. radius >= 1.
LocalPlanes fit_local_planes(const cv::Mat& depth, int radius);

// `depth` with each pixel replaced by `planes.value` where the pixel has a plane in both `planes`
// and `guide` and guide.rms <= max_rms (the guide is the planes of a low-noise depth of the same
// scene: the GT's own planes for the GT, the GT's for the raw). Elsewhere the pixel keeps its
// value.
cv::Mat replace_by_planes_where_planar(const cv::Mat& depth, const LocalPlanes& planes,
                                       const LocalPlanes& guide, double max_rms);

}  // namespace hdc::calib
