#include "depth_fit/pose.h"

#include <Eigen/Geometry>
#include <cmath>

namespace hdc::calib::depth_fit {

Eigen::Matrix3d rotation(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Vector3d transform(const Pose& p, const Eigen::Vector3d& raw_point) {
  return rotation(p.angle_axis) * (p.scale * raw_point) + p.t;
}

bool lands_at(const Camera& cam, const Pose& p, int x, int y, double d, cv::Point* gt_pixel) {
  const Eigen::Vector3d q =
      transform(p, Eigen::Vector3d((x - cam.cx) / cam.fx * d, (y - cam.cy) / cam.fy * d, d));
  if (q.z() < 1e-3) return false;
  const long u = std::lround(cam.fx * q.x() / q.z() + cam.cx);
  const long v = std::lround(cam.fy * q.y() / q.z() + cam.cy);
  if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) return false;
  *gt_pixel = {static_cast<int>(u), static_cast<int>(v)};
  return true;
}

Vector7 to_internal(const Pose& p, const Gauge& g) {
  Vector7 y;
  y.head<3>() = p.angle_axis * g.rot_unit;
  y.segment<3>(3) = p.t - g.c + rotation(p.angle_axis) * g.c;
  y[6] = (p.scale - 1.0) * g.scale_unit;
  return y;
}

Pose to_pose(const Vector7& y, const Gauge& g) {
  Pose p;
  p.angle_axis = y.head<3>() / g.rot_unit;
  p.scale = 1.0 + y[6] / g.scale_unit;
  p.t = y.segment<3>(3) + g.c - rotation(p.angle_axis) * g.c;
  return p;
}

}  // namespace hdc::calib::depth_fit
