#include "calib/surface_index.h"

#include <opencv2/flann.hpp>

#include "calib/error.h"

namespace hdc::calib {

// A single kd-tree searched with eps 0 is exact and deterministic (the randomised forest of
// cv::flann::Index is neither).
struct SurfaceIndex::Tree {
  explicit Tree(std::vector<float>& features)
      : data(features.data(), features.size() / 6, 6),
        index(data, cvflann::KDTreeSingleIndexParams(10)) {
    index.buildIndex();
  }
  cvflann::Matrix<float> data;
  cvflann::KDTreeSingleIndex<cvflann::L2_Simple<float>> index;
};

SurfaceIndex::SurfaceIndex(const std::vector<Eigen::Vector3d>& points,
                           const std::vector<Eigen::Vector3d>& normals, double normal_weight_m)
    : points_(points), normals_(normals), normal_weight_m_(normal_weight_m) {
  if (points.size() != normals.size()) {
    throw CalibError("SurfaceIndex: " + std::to_string(points.size()) + " points but " +
                     std::to_string(normals.size()) + " normals");
  }
  features_.reserve(points.size() * 6);
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) features_.push_back(static_cast<float>(points[i][k]));
    for (int k = 0; k < 3; ++k) {
      features_.push_back(static_cast<float>(normal_weight_m * normals[i][k]));
    }
  }
  if (!points_.empty()) tree_ = std::make_unique<Tree>(features_);
}

SurfaceIndex::~SurfaceIndex() = default;

std::vector<int> SurfaceIndex::nearest(const std::vector<Eigen::Vector3d>& q,
                                       const std::vector<Eigen::Vector3d>& m) const {
  std::vector<int> found(q.size(), -1);
  if (!tree_ || q.empty()) return found;
  std::vector<float> queries;
  queries.reserve(q.size() * 6);
  for (std::size_t i = 0; i < q.size(); ++i) {
    for (int k = 0; k < 3; ++k) queries.push_back(static_cast<float>(q[i][k]));
    for (int k = 0; k < 3; ++k) queries.push_back(static_cast<float>(normal_weight_m_ * m[i][k]));
  }
  std::vector<float> squared(q.size());
  cvflann::Matrix<float> query_matrix(queries.data(), q.size(), 6);
  cvflann::Matrix<int> indices(found.data(), q.size(), 1);
  cvflann::Matrix<float> dists(squared.data(), q.size(), 1);
  tree_->index.knnSearch(query_matrix, indices, dists, 1, cvflann::SearchParams(-1, 0.0f));
  return found;
}

}  // namespace hdc::calib
