// One pyramid level as the fit sees it (depths, the GT's bicubic interpolation, the sampled raw
// points) and the projective correspondence of a raw point with the GT surface under a pose.
#pragma once

#include <ceres/cubic_interpolation.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "calib/surface_index.h"
#include "depth_fit/depth_level.h"
#include "depth_fit/pose.h"

namespace hdc::calib::depth_fit {

using DepthGrid = ceres::Grid2D<float, 1>;
using DepthInterpolator = ceres::BiCubicInterpolator<DepthGrid>;

struct LevelData {
  Level level;
  std::unique_ptr<DepthGrid> grid;
  std::unique_ptr<DepthInterpolator> interp;
  std::vector<Eigen::Vector3d> points;   // normal-space sample, raw points in metres
  std::vector<Eigen::Vector3d> normals;  // their raw-depth normals (raw camera frame)
  // The GT surface for closest-point correspondences (the second fit); null: projective ones.
  std::unique_ptr<SurfaceIndex> surface;
};

// Residual of one raw point under `p` with a fresh correspondence; false where the projection
// leaves the image or lands on an unusable part of the GT.
bool evaluate_point(const LevelData& d, const Pose& p, const Eigen::Vector3d& raw_point,
                    Eigen::Vector3d* normal, double* residual, Eigen::Vector3d* gt_point = nullptr);

// Residual of every evaluation point at a pose; NaN where it has no usable correspondence or
// lies beyond the gate.
std::vector<double> residuals_at(const LevelData& d, const Pose& p, double gate);

}  // namespace hdc::calib::depth_fit
