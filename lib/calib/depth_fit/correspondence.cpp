#include "depth_fit/correspondence.h"

#include <cmath>

namespace hdc::calib::depth_fit {

bool evaluate_point(const LevelData& d, const Pose& p, const Eigen::Vector3d& raw_point,
                    Eigen::Vector3d* normal, double* residual, Eigen::Vector3d* gt_point) {
  const Camera& cam = d.level.cam;
  const Eigen::Vector3d q = transform(p, raw_point);
  if (q.z() < 1e-3) return false;
  const double u = cam.fx * q.x() / q.z() + cam.cx;
  const double v = cam.fy * q.y() / q.z() + cam.cy;
  if (!(u >= 2.0 && v >= 2.0 && u < cam.width - 3.0 && v < cam.height - 3.0)) return false;
  if (!support_is_smooth(d.level.gt, u, v)) return false;
  Eigen::Vector3d n;
  if (!gt_normal(d.level.gt, cam, static_cast<int>(std::lround(u)),
                 static_cast<int>(std::lround(v)), &n)) {
    return false;
  }
  double z;
  d.interp->Evaluate(v, u, &z);
  *residual = n.dot(q) * (1.0 - z / q.z());
  if (normal) *normal = n;
  if (gt_point) *gt_point = q * (z / q.z());
  return true;
}

std::vector<double> residuals_at(const LevelData& d, const Pose& p, double gate) {
  std::vector<double> out(d.points.size(), std::nan(""));
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    double r;
    if (evaluate_point(d, p, d.points[i], nullptr, &r) && std::abs(r) <= gate) out[i] = r;
  }
  return out;
}

}  // namespace hdc::calib::depth_fit
