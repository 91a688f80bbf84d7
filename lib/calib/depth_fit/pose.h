// The fit's parameters: the pose (rotation, translation, depth scale) that maps raw points onto
// the GT, and the normalised internal coordinates the solve and the information analysis use.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "depth_fit/camera.h"

namespace hdc::calib::depth_fit {

inline constexpr int kParameters = 7;  // rotation (3), translation (3), scale (1)
using Vector7 = Eigen::Matrix<double, kParameters, 1>;
using Matrix7 = Eigen::Matrix<double, kParameters, kParameters>;

// External parameters: Q = R(angle_axis) * (scale * P) + t.
struct Pose {
  Eigen::Vector3d angle_axis = Eigen::Vector3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
};

// The rotation matrix of an angle-axis vector.
Eigen::Matrix3d rotation(const Eigen::Vector3d& w);

// Q = R (s P) + t.
Eigen::Vector3d transform(const Pose& p, const Eigen::Vector3d& raw_point);

// The GT pixel that raw pixel (x, y) with depth d lands on under `p` (nearest); false where it
// leaves the image or comes to lie behind the camera.
bool lands_at(const Camera& cam, const Pose& p, int x, int y, double d, cv::Point* gt_pixel);

// Internal, normalised coordinates in which the information is analysed and the solve runs:
// y = [w * rot_unit, tau, (s - 1) * scale_unit] with Q = R(w) (s P - c) + c + tau; c is the
// centroid of the points, rot_unit their RMS distance from it and scale_unit their mean depth, so
// a unit step in any coordinate moves the points by about a metre.
struct Gauge {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double rot_unit = 1.0;
  double scale_unit = 1.0;
};

Vector7 to_internal(const Pose& p, const Gauge& g);
Pose to_pose(const Vector7& y, const Gauge& g);

}  // namespace hdc::calib::depth_fit
