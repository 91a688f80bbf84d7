// 3D metrics on the object pixels: the mean signed depth error (the "completed point cloud is
// shifted towards the camera" symptom) and the symmetric Chamfer distance between the predicted
// and the GT object point clouds, both in millimetres.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/intrinsics.h"

namespace hdc::metrics {

// Pixel (u, v) with depth z becomes x = (u - cx) z / fx, y = (v - cy) z / fy, z (OpenCV camera
// axes, metres), with the intrinsics at the depth map's own size (io::Intrinsics::scaled_to).
// Only pixels with `set` != 0 and 0 < z < inf are used, in row-major order. When more than
// `max_points` qualify, the deterministic subsample keeps the qualifying pixels with index
// floor(j * n / max_points), j = 0 .. max_points-1 (evenly spread, the same on every run and in
// numpy: idx = (arange(cap) * n) // cap). max_points 0 = keep all.
std::vector<cv::Point3f> back_project(const cv::Mat& depth, const cv::Mat& set,
                                      const io::Intrinsics& intrinsics, std::size_t max_points);

// For each point of `from`, the Euclidean distance to its nearest neighbour in `to` (exact:
// OpenCV's FLANN single k-d tree, eps 0; the
// neighbour is chosen on float squared distances, the distance recomputed in double). `to` must not
// be empty.
std::vector<double> nearest_distances(const std::vector<cv::Point3f>& from,
                                      const std::vector<cv::Point3f>& to);

// No constraint: every max_chamfer_points is meaningful (0 = keep every point).
struct GeometryOptions {
  std::size_t max_chamfer_points = 20000;  // per cloud, see back_project()
};

struct ObjectGeometry {
  // Bias: mean over the set's pixels with a valid prediction (finite, > 0) of (d - g) * 1000.
  // Negative = the prediction lies in front of the GT (towards the camera).
  std::uint64_t bias_pixels = 0;
  double bias_mm = 0.0;
  // Chamfer: the GT cloud back-projects g on the set, the predicted cloud d on the set's pixels
  // with a valid prediction (subsampled each to max_chamfer_points). pred_to_gt_mm = mean over
  // predicted points of the distance to the nearest GT point, gt_to_pred_mm the converse, and
  // chamfer_mm = (pred_to_gt_mm + gt_to_pred_mm) / 2.
  std::uint64_t predicted_points = 0;
  std::uint64_t gt_points = 0;
  double pred_to_gt_mm = 0.0;
  double gt_to_pred_mm = 0.0;
  double chamfer_mm = 0.0;
};

// The 3D metrics of one frame on `set` (CV_8UC1, nonzero = scored; the object set M), with
// prediction and GT CV_32FC1 metres of the same size and intrinsics at that size. nullopt, with
// *absent_reason set, where they are undefined: no usable intrinsics, an empty set, or no valid
// prediction on it.
std::optional<ObjectGeometry> object_geometry(const cv::Mat& prediction, const cv::Mat& gt,
                                              const cv::Mat& set, const io::Intrinsics& intrinsics,
                                              const GeometryOptions& options = {},
                                              std::string* absent_reason = nullptr);

// True when the intrinsics can back-project: finite, positive focal lengths, a known size.
bool usable_intrinsics(const io::Intrinsics& intrinsics);

}  // namespace hdc::metrics
