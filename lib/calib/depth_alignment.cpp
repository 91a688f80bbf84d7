#include "calib/depth_alignment.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "calib/error.h"

namespace hdc::calib {
namespace {

constexpr double kPi = 3.14159265358979323846;

using DepthGrid = ceres::Grid2D<float, 1>;
using DepthInterpolator = ceres::BiCubicInterpolator<DepthGrid>;

bool has_depth(float d) { return std::isfinite(d) && d > 0.0f; }

// GT depth with every "no depth" pixel as exactly 0, so the validity tests are simple.
cv::Mat clean_depth(const cv::Mat& depth) {
  cv::Mat out(depth.size(), CV_32FC1);
  for (int y = 0; y < depth.rows; ++y) {
    const float* in = depth.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) o[x] = has_depth(in[x]) ? in[x] : 0.0f;
  }
  return out;
}

struct Camera {
  double fx, fy, cx, cy;
  int width, height;
};

Camera camera_for(const io::Intrinsics& k, const cv::Size& size) {
  if (!(k.fx > 0.0 && k.fy > 0.0 && std::isfinite(k.fx) && std::isfinite(k.fy) &&
        std::isfinite(k.cx) && std::isfinite(k.cy))) {
    throw CalibError("depth alignment: intrinsics have non-positive or non-finite focal length");
  }
  io::Intrinsics at = k;
  if (k.width > 0 && k.height > 0 && (k.width != size.width || k.height != size.height)) {
    at = k.scaled_to(size.width, size.height);
  }
  return {at.fx, at.fy, at.cx, at.cy, size.width, size.height};
}

// The GT surface around a projected point: valid when the whole 4x4 bicubic support has depth
// and no discontinuity (a jump would make the interpolated surface meaningless).
bool support_is_smooth(const cv::Mat& gt, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)) - 1;
  const int y0 = static_cast<int>(std::floor(v)) - 1;
  if (x0 < 0 || y0 < 0 || x0 + 3 >= gt.cols || y0 + 3 >= gt.rows) return false;
  float lo = 1e30f, hi = 0.0f;
  for (int y = y0; y < y0 + 4; ++y) {
    const float* row = gt.ptr<float>(y);
    for (int x = x0; x < x0 + 4; ++x) {
      if (row[x] <= 0.0f) return false;
      lo = std::min(lo, row[x]);
      hi = std::max(hi, row[x]);
    }
  }
  return hi - lo < 0.01f + 0.02f * lo;
}

// GT normal at a pixel from central differences of the GT point map (step 2 px), oriented
// towards the camera. False where a neighbour is missing or across a discontinuity.
bool gt_normal(const cv::Mat& gt, const Camera& cam, int x, int y, Eigen::Vector3d* normal) {
  constexpr int h = 2;
  if (x - h < 0 || y - h < 0 || x + h >= gt.cols || y + h >= gt.rows) return false;
  const float zc = gt.at<float>(y, x);
  auto point = [&](int px, int py, Eigen::Vector3d* p) {
    const double z = gt.at<float>(py, px);
    if (z <= 0.0 || std::abs(z - zc) > 0.01 + 0.05 * zc) return false;
    *p = {(px - cam.cx) / cam.fx * z, (py - cam.cy) / cam.fy * z, z};
    return true;
  };
  Eigen::Vector3d xm, xp, ym, yp;
  if (!point(x - h, y, &xm) || !point(x + h, y, &xp) || !point(x, y - h, &ym) ||
      !point(x, y + h, &yp)) {
    return false;
  }
  Eigen::Vector3d n = (xp - xm).cross(yp - ym);
  const double len = n.norm();
  if (!(len > 0.0)) return false;
  n /= len;
  const Eigen::Vector3d centre((x - cam.cx) / cam.fx * zc, (y - cam.cy) / cam.fy * zc, zc);
  if (n.dot(centre) > 0.0) n = -n;
  *normal = n;
  return true;
}

struct Parameters {
  double angle_axis[3] = {0.0, 0.0, 0.0};
  double translation[3] = {0.0, 0.0, 0.0};
  double scale = 1.0;
};

Eigen::Vector3d transform(const Parameters& p, const Eigen::Vector3d& raw_point) {
  const double scaled[3] = {p.scale * raw_point.x(), p.scale * raw_point.y(),
                            p.scale * raw_point.z()};
  double q[3];
  ceres::AngleAxisRotatePoint(p.angle_axis, scaled, q);
  return {q[0] + p.translation[0], q[1] + p.translation[1], q[2] + p.translation[2]};
}

// Point-to-plane residual through the interpolated GT depth: the corrected raw point q is
// projected into the GT image; the GT point there is z_gt * q / q_z, so the residual along the
// GT normal n is (n . q) * (1 - z_gt / q_z).
struct PointToPlaneResidual {
  PointToPlaneResidual(const DepthInterpolator& gt, const Camera& cam, const Eigen::Vector3d& p,
                       const Eigen::Vector3d& n)
      : gt_(gt), cam_(cam), p_(p), n_(n) {}

  template <typename T>
  bool operator()(const T* angle_axis, const T* translation, const T* scale, T* residual) const {
    const T scaled[3] = {scale[0] * p_.x(), scale[0] * p_.y(), scale[0] * p_.z()};
    T q[3];
    ceres::AngleAxisRotatePoint(angle_axis, scaled, q);
    for (int i = 0; i < 3; ++i) q[i] += translation[i];
    if (q[2] < T(1e-3)) return false;
    const T u = T(cam_.fx) * q[0] / q[2] + T(cam_.cx);
    const T v = T(cam_.fy) * q[1] / q[2] + T(cam_.cy);
    T z;
    gt_.Evaluate(v, u, &z);
    const T along_normal = T(n_.x()) * q[0] + T(n_.y()) * q[1] + T(n_.z()) * q[2];
    residual[0] = along_normal * (T(1.0) - z / q[2]);
    return true;
  }

  const DepthInterpolator& gt_;
  Camera cam_;
  Eigen::Vector3d p_;
  Eigen::Vector3d n_;
};

struct Correspondence {
  int sample;
  Eigen::Vector3d normal;
};

// Residual of one sample under `p` with a fresh correspondence; false where the projection
// leaves the image or lands on an unusable part of the GT.
bool evaluate_sample(const cv::Mat& gt, const DepthInterpolator& interp, const Camera& cam,
                     const Parameters& p, const Eigen::Vector3d& raw_point, Eigen::Vector3d* normal,
                     double* residual) {
  const Eigen::Vector3d q = transform(p, raw_point);
  if (q.z() < 1e-3) return false;
  const double u = cam.fx * q.x() / q.z() + cam.cx;
  const double v = cam.fy * q.y() / q.z() + cam.cy;
  if (!(u >= 2.0 && v >= 2.0 && u < cam.width - 3.0 && v < cam.height - 3.0)) return false;
  if (!support_is_smooth(gt, u, v)) return false;
  Eigen::Vector3d n;
  if (!gt_normal(gt, cam, static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)), &n)) {
    return false;
  }
  double z;
  interp.Evaluate(v, u, &z);
  *residual = n.dot(q) * (1.0 - z / q.z());
  if (normal) *normal = n;
  return true;
}

struct ResidualStats {
  int matched = 0;
  int inliers = 0;
  double rms = 0.0;
};

ResidualStats residual_stats(const cv::Mat& gt, const DepthInterpolator& interp, const Camera& cam,
                             const Parameters& p, const std::vector<Eigen::Vector3d>& points,
                             double inlier_m) {
  ResidualStats stats;
  double sum = 0.0;
  for (const auto& point : points) {
    double r;
    if (!evaluate_sample(gt, interp, cam, p, point, nullptr, &r)) continue;
    ++stats.matched;
    sum += r * r;
    if (std::abs(r) < inlier_m) ++stats.inliers;
  }
  if (stats.matched > 0) stats.rms = std::sqrt(sum / stats.matched);
  return stats;
}

// Smallest over largest eigenvalue of the Jacobi-normalised Gauss-Newton matrix: near zero when
// some direction of the parameters is not observed by the geometry.
double information_ratio(ceres::Problem& problem) {
  ceres::CRSMatrix jacobian;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &jacobian);
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(jacobian.num_cols, jacobian.num_cols);
  for (int row = 0; row < jacobian.num_rows; ++row) {
    for (int a = jacobian.rows[row]; a < jacobian.rows[row + 1]; ++a) {
      for (int b = jacobian.rows[row]; b < jacobian.rows[row + 1]; ++b) {
        jtj(jacobian.cols[a], jacobian.cols[b]) += jacobian.values[a] * jacobian.values[b];
      }
    }
  }
  std::vector<int> used;
  for (int i = 0; i < jtj.rows(); ++i) {
    if (jtj(i, i) > 0.0) used.push_back(i);
  }
  if (used.empty()) return 0.0;
  Eigen::MatrixXd normalised(used.size(), used.size());
  for (std::size_t i = 0; i < used.size(); ++i) {
    for (std::size_t j = 0; j < used.size(); ++j) {
      normalised(i, j) =
          jtj(used[i], used[j]) / std::sqrt(jtj(used[i], used[i]) * jtj(used[j], used[j]));
    }
  }
  const Eigen::VectorXd eig =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(normalised).eigenvalues();
  return eig.maxCoeff() > 0.0 ? eig.minCoeff() / eig.maxCoeff() : 0.0;
}

double median(std::vector<double> values) {
  const auto mid = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

void check_inputs(const cv::Mat& raw, const cv::Mat& gt, const cv::Mat& mask) {
  if (raw.empty() || gt.empty()) throw CalibError("depth alignment: raw or GT depth is empty");
  if (raw.type() != CV_32FC1 || gt.type() != CV_32FC1) {
    throw CalibError("depth alignment: depth images must be CV_32FC1 metres");
  }
  if (raw.size() != gt.size()) {
    throw CalibError("depth alignment: raw depth " + std::to_string(raw.cols) + "x" +
                     std::to_string(raw.rows) + " and GT depth " + std::to_string(gt.cols) + "x" +
                     std::to_string(gt.rows) + " differ in size");
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != raw.size())) {
    throw CalibError("depth alignment: mask must be CV_8UC1 at the depth's size");
  }
}

}  // namespace

DepthAlignment align_depth_to_depth(const cv::Mat& raw, const cv::Mat& gt_in, const cv::Mat& mask,
                                    const io::Intrinsics& intrinsics,
                                    const DepthAlignmentOptions& options) {
  check_inputs(raw, gt_in, mask);
  const Camera cam = camera_for(intrinsics, raw.size());
  const cv::Mat gt = clean_depth(gt_in);

  cv::Mat excluded = cv::Mat::zeros(raw.size(), CV_8UC1);
  if (!mask.empty()) {
    excluded = mask > 0;
    if (options.mask_dilation_px > 0) {
      const int k = 2 * options.mask_dilation_px + 1;
      cv::dilate(excluded, excluded, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    }
  }

  DepthAlignment result;
  std::vector<cv::Point> valid;
  for (int y = 0; y < raw.rows; ++y) {
    const float* r = raw.ptr<float>(y);
    const float* g = gt.ptr<float>(y);
    const unsigned char* e = excluded.ptr<unsigned char>(y);
    for (int x = 0; x < raw.cols; ++x) {
      if (has_depth(r[x]) && g[x] > 0.0f && e[x] == 0) valid.emplace_back(x, y);
    }
  }
  result.valid_pixels = static_cast<int>(valid.size());
  const int min_points = std::max(options.min_points, 8);
  if (result.valid_pixels < min_points) {
    result.reason = "only " + std::to_string(result.valid_pixels) +
                    " pixels have depth in both raw and GT outside the mask";
    return result;
  }

  // Evenly spread samples; the scale starts from the median GT/raw ratio so that unit errors of
  // any size (x4, x0.25, x1000) start inside the solver's basin.
  const std::size_t count = std::min<std::size_t>(valid.size(), std::max(options.max_points, 1));
  std::vector<Eigen::Vector3d> points;
  std::vector<double> ratios;
  points.reserve(count);
  ratios.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const cv::Point px = valid[(i * valid.size()) / count];
    const double d = raw.at<float>(px);
    points.emplace_back((px.x - cam.cx) / cam.fx * d, (px.y - cam.cy) / cam.fy * d, d);
    ratios.push_back(gt.at<float>(px) / d);
  }

  const DepthGrid grid(gt.ptr<float>(0), 0, gt.rows, 0, gt.cols);
  const DepthInterpolator interp(grid);

  const Parameters identity;
  result.rms_before_mm =
      residual_stats(gt, interp, cam, identity, points, options.inlier_m).rms * 1000.0;

  Parameters p;
  p.scale = options.estimate_scale ? median(ratios) : 1.0;
  result.initial_scale = p.scale;

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.solver_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  solver_options.function_tolerance = 1e-10;
  solver_options.parameter_tolerance = 1e-10;

  bool converged = false;
  std::array<double, 3> last_change{0.0, 0.0, 0.0};
  bool last_solve_converged = false;
  double information = 0.0;
  for (int round = 0; round < options.outer_iterations && !converged; ++round) {
    result.rounds = round + 1;
    std::vector<Correspondence> matches;
    for (std::size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector3d n;
      double r;
      if (evaluate_sample(gt, interp, cam, p, points[i], &n, &r) && std::abs(r) < options.gate_m) {
        matches.push_back({static_cast<int>(i), n});
      }
    }
    if (static_cast<int>(matches.size()) < min_points) {
      result.status = CheckStatus::insufficient;
      result.reason =
          "only " + std::to_string(matches.size()) + " points found a usable GT correspondence";
      return result;
    }

    const Parameters before = p;
    ceres::Problem problem;
    ceres::LossFunction* loss = new ceres::HuberLoss(options.huber_m);
    for (const auto& m : matches) {
      auto* cost = new ceres::AutoDiffCostFunction<PointToPlaneResidual, 1, 3, 3, 1>(
          new PointToPlaneResidual(interp, cam, points[m.sample], m.normal));
      problem.AddResidualBlock(cost, loss, p.angle_axis, p.translation, &p.scale);
    }
    if (options.estimate_scale) {
      problem.SetParameterLowerBound(&p.scale, 0, 1e-6);
    } else {
      problem.SetParameterBlockConstant(&p.scale);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable()) {
      result.status = CheckStatus::not_converged;
      result.reason = "Ceres failed: " + summary.message;
      return result;
    }
    last_solve_converged = summary.termination_type == ceres::CONVERGENCE;

    double change_rot = 0.0, change_t = 0.0;
    for (int i = 0; i < 3; ++i) {
      change_rot = std::max(change_rot, std::abs(p.angle_axis[i] - before.angle_axis[i]));
      change_t = std::max(change_t, std::abs(p.translation[i] - before.translation[i]));
    }
    const double change_s = std::abs(p.scale - before.scale) / std::max(before.scale, 1e-9);
    converged = last_solve_converged && change_rot < 1e-6 && change_t < 1e-6 && change_s < 1e-6;
    if (!converged && round + 1 == options.outer_iterations) {
      // Out of rounds: on real data the correspondence set flickers between rounds; accept
      // movement far below any flagging threshold (0.006 deg, 0.1 mm, 1e-4 in scale).
      converged = last_solve_converged && change_rot < 1e-4 && change_t < 1e-4 && change_s < 1e-4;
      last_change = {change_rot, change_t, change_s};
    }
    if (converged) information = information_ratio(problem);
  }

  result.angle_axis = {p.angle_axis[0], p.angle_axis[1], p.angle_axis[2]};
  result.translation_m = {p.translation[0], p.translation[1], p.translation[2]};
  result.scale = p.scale;
  result.conditioning = information;
  result.rotation_deg =
      std::sqrt(p.angle_axis[0] * p.angle_axis[0] + p.angle_axis[1] * p.angle_axis[1] +
                p.angle_axis[2] * p.angle_axis[2]) *
      180.0 / kPi;
  result.translation_mm =
      std::sqrt(p.translation[0] * p.translation[0] + p.translation[1] * p.translation[1] +
                p.translation[2] * p.translation[2]) *
      1000.0;
  const ResidualStats after = residual_stats(gt, interp, cam, p, points, options.inlier_m);
  result.points = after.matched;
  result.rms_after_mm = after.rms * 1000.0;
  result.inlier_share = static_cast<double>(after.inliers) / static_cast<double>(points.size());

  if (!converged) {
    result.status = CheckStatus::not_converged;
    result.reason = "parameters still moving after " + std::to_string(result.rounds) +
                    " correspondence rounds (last change " +
                    std::to_string(last_change[0] * 180.0 / kPi) + " deg, " +
                    std::to_string(last_change[1] * 1000.0) + " mm, scale " +
                    std::to_string(last_change[2]) + ")";
  } else if (information < options.min_information_ratio) {
    result.status = CheckStatus::insufficient;
    result.reason = "geometry outside the mask does not constrain every parameter (e.g. one plane)";
  } else {
    result.status = CheckStatus::ok;
  }
  return result;
}

cv::Mat apply_depth_alignment(const cv::Mat& raw, const io::Intrinsics& intrinsics,
                              const DepthAlignment& alignment) {
  if (raw.type() != CV_32FC1) throw CalibError("apply_depth_alignment: raw must be CV_32FC1");
  const Camera cam = camera_for(intrinsics, raw.size());
  Parameters p;
  for (int i = 0; i < 3; ++i) {
    p.angle_axis[i] = alignment.angle_axis[i];
    p.translation[i] = alignment.translation_m[i];
  }
  p.scale = alignment.scale;
  cv::Mat out = cv::Mat::zeros(raw.size(), CV_32FC1);
  for (int y = 0; y < raw.rows; ++y) {
    const float* row = raw.ptr<float>(y);
    for (int x = 0; x < raw.cols; ++x) {
      if (!has_depth(row[x])) continue;
      const double d = row[x];
      const Eigen::Vector3d q =
          transform(p, {(x - cam.cx) / cam.fx * d, (y - cam.cy) / cam.fy * d, d});
      if (q.z() <= 0.0) continue;
      const long u = std::lround(cam.fx * q.x() / q.z() + cam.cx);
      const long v = std::lround(cam.fy * q.y() / q.z() + cam.cy);
      if (u < 0 || v < 0 || u >= raw.cols || v >= raw.rows) continue;
      float& cell = out.at<float>(static_cast<int>(v), static_cast<int>(u));
      if (cell == 0.0f || q.z() < cell) cell = static_cast<float>(q.z());
    }
  }
  return out;
}

}  // namespace hdc::calib
