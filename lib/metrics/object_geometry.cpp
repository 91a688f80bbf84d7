#include "metrics/object_geometry.h"

#include <cmath>
#include <opencv2/flann.hpp>

#include "metrics/compensated_sum.h"
#include "metrics/error.h"
#include "metrics/valid_depth.h"

namespace hdc::metrics {
namespace {

void check_inputs(const cv::Mat& depth, const cv::Mat& set) {
  if (depth.type() != CV_32FC1 || set.type() != CV_8UC1 || depth.size() != set.size())
    throw MetricsError("3D metrics need CV_32FC1 depth and a CV_8UC1 pixel set of the same size");
}

double mean_mm(const std::vector<double>& metres) {
  CompensatedSum sum;
  for (double d : metres) sum.add(d);
  return metres.empty() ? 0.0 : sum.value() / static_cast<double>(metres.size()) * 1000.0;
}

}  // namespace

bool usable_intrinsics(const io::Intrinsics& k) {
  return std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy) &&
         k.fx > 0 && k.fy > 0 && k.width > 0 && k.height > 0;
}

std::vector<cv::Point3f> back_project(const cv::Mat& depth, const cv::Mat& set,
                                      const io::Intrinsics& k, std::size_t max_points) {
  check_inputs(depth, set);
  std::vector<cv::Point> pixels;
  for (int v = 0; v < depth.rows; ++v) {
    const auto* z = depth.ptr<float>(v);
    const auto* s = set.ptr<std::uint8_t>(v);
    for (int u = 0; u < depth.cols; ++u)
      if (s[u] != 0 && valid_depth(z[u])) pixels.emplace_back(u, v);
  }
  const std::size_t n = pixels.size();
  const std::size_t keep = (max_points == 0 || n <= max_points) ? n : max_points;
  std::vector<cv::Point3f> points;
  points.reserve(keep);
  for (std::size_t j = 0; j < keep; ++j) {
    const cv::Point& p = pixels[keep == n ? j : (j * n) / keep];
    const double z = depth.at<float>(p.y, p.x);
    points.emplace_back(static_cast<float>((p.x - k.cx) * z / k.fx),
                        static_cast<float>((p.y - k.cy) * z / k.fy), static_cast<float>(z));
  }
  return points;
}

std::vector<double> nearest_distances(const std::vector<cv::Point3f>& from,
                                      const std::vector<cv::Point3f>& to) {
  if (to.empty()) throw MetricsError("nearest_distances: the target cloud is empty");
  std::vector<double> distances(from.size(), 0.0);
  if (from.empty()) return distances;
  // FLANN matrix views of the clouds (Point3f is three packed floats). A single k-d tree searched
  // with eps 0 is exact (the randomised forest of cv::flann::Index is not, even with unlimited
  // checks: the unit test caught it).
  cvflann::Matrix<float> target(const_cast<float*>(&to.front().x), to.size(), 3);
  cvflann::Matrix<float> queries(const_cast<float*>(&from.front().x), from.size(), 3);
  cvflann::KDTreeSingleIndex<cvflann::L2_Simple<float>> index(target,
                                                              cvflann::KDTreeSingleIndexParams(10));
  index.buildIndex();
  std::vector<int> found(from.size(), 0);
  std::vector<float> squared(from.size(), 0.0f);
  cvflann::Matrix<int> indices(found.data(), from.size(), 1);
  cvflann::Matrix<float> dists(squared.data(), from.size(), 1);
  index.knnSearch(queries, indices, dists, 1, cvflann::SearchParams(-1, 0.0f));
  for (std::size_t i = 0; i < from.size(); ++i) {
    // Recomputed in double from the neighbour found (FLANN's float squared distance rounds).
    const cv::Point3f& a = from[i];
    const cv::Point3f& b = to[static_cast<std::size_t>(found[i])];
    const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
    distances[i] = std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  return distances;
}

std::optional<ObjectGeometry> object_geometry(const cv::Mat& prediction, const cv::Mat& gt,
                                              const cv::Mat& set, const io::Intrinsics& intrinsics,
                                              const GeometryOptions& options,
                                              std::string* absent_reason) {
  check_inputs(prediction, set);
  check_inputs(gt, set);
  auto absent = [&](const char* why) -> std::optional<ObjectGeometry> {
    if (absent_reason) *absent_reason = why;
    return std::nullopt;
  };
  if (!usable_intrinsics(intrinsics)) return absent("no intrinsics to back-project with");
  if (intrinsics.width != prediction.cols || intrinsics.height != prediction.rows)
    throw MetricsError("3D metrics: intrinsics are not at the depth map's size");

  ObjectGeometry g;
  CompensatedSum bias;
  bool any_set = false;
  cv::Mat predicted_set(set.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < set.rows; ++v) {
    const auto* s = set.ptr<std::uint8_t>(v);
    const auto* d = prediction.ptr<float>(v);
    const auto* r = gt.ptr<float>(v);
    auto* p = predicted_set.ptr<std::uint8_t>(v);
    for (int u = 0; u < set.cols; ++u) {
      if (s[u] == 0 || !valid_depth(r[u])) continue;
      any_set = true;
      if (!valid_depth(d[u])) continue;
      p[u] = 255;
      ++g.bias_pixels;
      bias.add(double(d[u]) - double(r[u]));
    }
  }
  if (!any_set) return absent("empty object set");
  if (g.bias_pixels == 0) return absent("no valid prediction on the object set");
  g.bias_mm = bias.value() / static_cast<double>(g.bias_pixels) * 1000.0;

  const auto gt_cloud = back_project(gt, set, intrinsics, options.max_chamfer_points);
  const auto predicted_cloud =
      back_project(prediction, predicted_set, intrinsics, options.max_chamfer_points);
  g.gt_points = gt_cloud.size();
  g.predicted_points = predicted_cloud.size();
  g.pred_to_gt_mm = mean_mm(nearest_distances(predicted_cloud, gt_cloud));
  g.gt_to_pred_mm = mean_mm(nearest_distances(gt_cloud, predicted_cloud));
  g.chamfer_mm = 0.5 * (g.pred_to_gt_mm + g.gt_to_pred_mm);
  return g;
}

}  // namespace hdc::metrics
