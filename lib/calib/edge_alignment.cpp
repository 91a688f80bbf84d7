#include "calib/edge_alignment.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "calib/error.h"
#include "calib/solver_options.h"

namespace hdc::calib {
namespace {

using DistanceGrid = ceres::Grid2D<float, 1>;
using DistanceInterpolator = ceres::BiCubicInterpolator<DistanceGrid>;

// Distance from a moving edge pixel, mapped by the offset model, to the nearest RGB edge.
struct EdgeDistanceResidual {
  EdgeDistanceResidual(const DistanceInterpolator& field, double x, double y, double cx, double cy)
      : field_(field), x_(x), y_(y), cx_(cx), cy_(cy) {}

  template <typename T>
  bool operator()(const T* offset, const T* scale_minus_one, T* residual) const {
    const T s = T(1.0) + scale_minus_one[0];
    const T u = T(cx_) + s * T(x_ - cx_) + offset[0];
    const T v = T(cy_) + s * T(y_ - cy_) + offset[1];
    field_.Evaluate(v, u, residual);
    return true;
  }

  const DistanceInterpolator& field_;
  double x_, y_, cx_, cy_;
};

double rms_distance(const cv::Mat& field, const std::vector<cv::Point2d>& points, double dx,
                    double dy, double scale, double cx, double cy, double match_px,
                    double* matched_share) {
  const DistanceGrid grid(field.ptr<float>(0), 0, field.rows, 0, field.cols);
  const DistanceInterpolator interp(grid);
  double sum = 0.0;
  int matched = 0;
  for (const auto& p : points) {
    double d;
    interp.Evaluate(cy + scale * (p.y - cy) + dy, cx + scale * (p.x - cx) + dx, &d);
    sum += d * d;
    if (std::abs(d) <= match_px) ++matched;
  }
  if (matched_share) *matched_share = points.empty() ? 0.0 : double(matched) / points.size();
  return points.empty() ? 0.0 : std::sqrt(sum / points.size());
}

// Distance from every pixel to the nearest reference edge, as the distance to a short segment
// (along the edge) through that edge's sub-pixel point; capped at `truncation`.
cv::Mat distance_field(const cv::Size& size, const std::vector<EdgePoint>& points,
                       double truncation) {
  cv::Mat not_edge(size, CV_8UC1, cv::Scalar(255));
  for (const auto& p : points) not_edge.at<unsigned char>(p.py, p.px) = 0;
  // Label of the nearest edge pixel for every pixel (each edge pixel has its own label).
  cv::Mat approx, labels;
  cv::distanceTransform(not_edge, approx, labels, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  double max_label = 0.0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  std::vector<int> point_of_label(static_cast<std::size_t>(max_label) + 1, -1);
  for (std::size_t i = 0; i < points.size(); ++i) {
    point_of_label[labels.at<int>(points[i].py, points[i].px)] = static_cast<int>(i);
  }
  constexpr double kHalfSegment = 0.75;  // edge pixels stand for short pieces of the edge line
  cv::Mat field(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y) {
    const int* label = labels.ptr<int>(y);
    float* out = field.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const int i = point_of_label[label[x]];
      if (i < 0) {
        out[x] = static_cast<float>(truncation);
        continue;
      }
      const EdgePoint& p = points[i];
      const double rx = x - p.x, ry = y - p.y;
      const double across = rx * p.nx + ry * p.ny;
      const double along = std::max(0.0, std::abs(-rx * p.ny + ry * p.nx) - kHalfSegment);
      out[x] = static_cast<float>(std::min(truncation, std::hypot(across, along)));
    }
  }
  return field;
}

}  // namespace

EdgeAlignment align_edge_maps(const EdgeMap& reference, const EdgeMap& moving,
                              const EdgeAlignmentOptions& options) {
  if (reference.edges.type() != CV_8UC1 || moving.edges.type() != CV_8UC1 ||
      reference.edges.size() != moving.edges.size() || reference.edges.empty()) {
    throw CalibError("edge alignment: edge maps must be non-empty CV_8UC1 images of one size");
  }
  EdgeAlignment result;
  const int margin = options.search_radius_px + 3;
  const std::vector<EdgePoint> reference_points = edge_points(reference, 2);
  const std::vector<EdgePoint> all = edge_points(moving, margin);
  result.reference_edges = static_cast<int>(reference_points.size());
  result.moving_edges = static_cast<int>(all.size());
  const int min_points = std::max(options.min_points, 3);
  if (result.reference_edges < min_points || result.moving_edges < min_points) {
    result.reason = "too few edges: " + std::to_string(result.reference_edges) + " RGB, " +
                    std::to_string(result.moving_edges) + " depth/mask edge points";
    return result;
  }
  const std::size_t count = std::min<std::size_t>(all.size(), std::max(options.max_points, 1));
  std::vector<cv::Point2d> points;
  points.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const EdgePoint& e = all[(i * all.size()) / count];
    points.emplace_back(e.x, e.y);
  }
  result.points = static_cast<int>(points.size());

  const cv::Mat field =
      distance_field(reference.edges.size(), reference_points, options.truncation_px);
  const double cx = 0.5 * (field.cols - 1);
  const double cy = 0.5 * (field.rows - 1);

  // Integer grid search for the basin (chamfer cost has local minima at texture edges).
  const int r = options.search_radius_px;
  double best_cost = std::numeric_limits<double>::infinity();
  int best_dx = 0, best_dy = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      double cost = 0.0;
      for (const auto& p : points) {
        const float d = field.at<float>(static_cast<int>(std::lround(p.y)) + dy,
                                        static_cast<int>(std::lround(p.x)) + dx);
        cost += static_cast<double>(d) * d;
      }
      const bool better =
          cost < best_cost - 1e-9 || (std::abs(cost - best_cost) <= 1e-9 &&
                                      dx * dx + dy * dy < best_dx * best_dx + best_dy * best_dy);
      if (better) {
        best_cost = cost;
        best_dx = dx;
        best_dy = dy;
      }
    }
  }

  const DistanceGrid grid(field.ptr<float>(0), 0, field.rows, 0, field.cols);
  const DistanceInterpolator interp(grid);
  double offset[2] = {static_cast<double>(best_dx), static_cast<double>(best_dy)};
  double scale_minus_one = 0.0;
  ceres::Problem problem;
  ceres::LossFunction* loss = new ceres::HuberLoss(options.huber_px);
  for (const auto& p : points) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EdgeDistanceResidual, 1, 2, 1>(
                                 new EdgeDistanceResidual(interp, p.x, p.y, cx, cy)),
                             loss, offset, &scale_minus_one);
  }
  if (options.estimate_scale) {
    problem.SetParameterLowerBound(&scale_minus_one, 0, -0.1);
    problem.SetParameterUpperBound(&scale_minus_one, 0, 0.1);
  } else {
    problem.SetParameterBlockConstant(&scale_minus_one);
  }
  for (int i = 0; i < 2; ++i) {
    problem.SetParameterLowerBound(offset, i, -r - 1.0);
    problem.SetParameterUpperBound(offset, i, r + 1.0);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(small_dense_solver_options(options.solver_iterations), &problem, &summary);

  result.dx_px = offset[0];
  result.dy_px = offset[1];
  result.scale = 1.0 + scale_minus_one;
  result.rms_before_px = rms_distance(field, points, 0.0, 0.0, 1.0, cx, cy, 1.5, nullptr);
  result.rms_after_px = rms_distance(field, points, result.dx_px, result.dy_px, result.scale, cx,
                                     cy, 1.5, &result.matched_share);
  if (result.matched_share < options.min_matched_share) {
    result.status = CheckStatus::insufficient;
    result.reason = "only " + std::to_string(static_cast<int>(100.0 * result.matched_share)) +
                    " % of the depth/mask edges lie on an RGB edge at the best offset (the colour "
                    "image does not show this boundary)";
  } else if (summary.termination_type == ceres::CONVERGENCE) {
    result.status = CheckStatus::ok;
  } else {
    result.status = CheckStatus::not_converged;
    result.reason = "Ceres: " + summary.message;
  }
  return result;
}

}  // namespace hdc::calib
