// Closest-point correspondences on a sampled surface, for the depth-to-depth check's second fit
// (depth_alignment.cpp): where a motion is wider than the parts of the scene that fix it (the
// sides of small objects), projecting a raw point into the GT image lands beside the surface it
// belongs to; the nearest GT sample facing the same way does not.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace hdc::calib {

class SurfaceIndex {
 public:
  // points and normals (unit) of the surface samples, same length. The search metric is
  // |q - p|^2 + normal_weight_m^2 |m - n|^2, so a sample facing another way is found only where
  // none facing the query's way is near.
  SurfaceIndex(const std::vector<Eigen::Vector3d>& points,
               const std::vector<Eigen::Vector3d>& normals, double normal_weight_m);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  // For each query (point q, unit normal m), the index of the nearest sample in that metric
  // (exact search); -1 where the index is empty.
  std::vector<int> nearest(const std::vector<Eigen::Vector3d>& q,
                           const std::vector<Eigen::Vector3d>& m) const;

  const Eigen::Vector3d& point(int i) const { return points_[static_cast<std::size_t>(i)]; }
  const Eigen::Vector3d& normal(int i) const { return normals_[static_cast<std::size_t>(i)]; }
  std::size_t size() const { return points_.size(); }

 private:
  struct Tree;
  std::vector<Eigen::Vector3d> points_, normals_;
  double normal_weight_m_;
  std::vector<float> features_;  // 6 per sample: the point and the weighted normal
  std::unique_ptr<Tree> tree_;
};

}  // namespace hdc::calib
