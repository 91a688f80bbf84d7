#include "metrics/surface_normals.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "metrics/compensated_sum.h"
#include "metrics/error.h"
#include "metrics/valid_depth.h"

namespace hdc::metrics {
namespace {

bool nonzero(const cv::Vec3f& n) { return n[0] != 0.0f || n[1] != 0.0f || n[2] != 0.0f; }

struct Point {
  double x, y, z;
};

}  // namespace

cv::Mat normals_from_depth(const cv::Mat& depth, const io::Intrinsics& k) {
  if (depth.type() != CV_32FC1) throw MetricsError("normals_from_depth: depth must be CV_32FC1");
  if (!(k.fx > 0 && k.fy > 0)) throw MetricsError("normals_from_depth: no usable intrinsics");
  cv::Mat normals(depth.size(), CV_32FC3, cv::Scalar::all(0));
  const auto point = [&](int u, int v) {
    const double z = depth.at<float>(v, u);
    return Point{(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z};
  };
  for (int v = 1; v + 1 < depth.rows; ++v) {
    const auto* up = depth.ptr<float>(v - 1);
    const auto* row = depth.ptr<float>(v);
    const auto* down = depth.ptr<float>(v + 1);
    auto* out = normals.ptr<cv::Vec3f>(v);
    for (int u = 1; u + 1 < depth.cols; ++u) {
      if (!valid_depth(row[u]) || !valid_depth(row[u - 1]) || !valid_depth(row[u + 1]) ||
          !valid_depth(up[u]) || !valid_depth(down[u]))
        continue;
      const Point l = point(u - 1, v), r = point(u + 1, v), t = point(u, v - 1),
                  b = point(u, v + 1);
      const double ax = r.x - l.x, ay = r.y - l.y, az = r.z - l.z;
      const double bx = b.x - t.x, by = b.y - t.y, bz = b.z - t.z;
      double nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
      const double length = std::sqrt(nx * nx + ny * ny + nz * nz);
      if (!(length > 0.0) || !std::isfinite(length)) continue;
      nx /= length;
      ny /= length;
      nz /= length;
      const Point c = point(u, v);
      if (nx * c.x + ny * c.y + nz * c.z > 0.0) {
        nx = -nx;
        ny = -ny;
        nz = -nz;
      }
      out[u] = {static_cast<float>(nx), static_cast<float>(ny), static_cast<float>(nz)};
    }
  }
  return normals;
}

void orient_towards_camera(cv::Mat& normals, const io::Intrinsics& k) {
  if (normals.type() != CV_32FC3)
    throw MetricsError("orient_towards_camera: normals must be CV_32FC3");
  if (!(k.fx > 0 && k.fy > 0)) throw MetricsError("orient_towards_camera: no usable intrinsics");
  for (int v = 0; v < normals.rows; ++v) {
    auto* n = normals.ptr<cv::Vec3f>(v);
    for (int u = 0; u < normals.cols; ++u) {
      const double dot = n[u][0] * (u - k.cx) / k.fx + n[u][1] * (v - k.cy) / k.fy + n[u][2];
      if (dot > 0.0) n[u] = -n[u];
    }
  }
}

std::optional<NormalScores> score_normals(const cv::Mat& predicted, const cv::Mat& gt,
                                          const cv::Mat& set) {
  if (predicted.type() != CV_32FC3 || gt.type() != CV_32FC3 || set.type() != CV_8UC1 ||
      predicted.size() != gt.size() || gt.size() != set.size())
    throw MetricsError(
        "score_normals: needs two CV_32FC3 normal maps and a CV_8UC1 set of one size");
  NormalScores s;
  std::vector<double> angles;
  for (int v = 0; v < set.rows; ++v) {
    const auto* m = set.ptr<std::uint8_t>(v);
    const auto* p = predicted.ptr<cv::Vec3f>(v);
    const auto* g = gt.ptr<cv::Vec3f>(v);
    for (int u = 0; u < set.cols; ++u) {
      if (m[u] == 0 || !nonzero(g[u])) continue;
      if (!nonzero(p[u])) {
        ++s.undefined;
        continue;
      }
      const double dot =
          double(p[u][0]) * g[u][0] + double(p[u][1]) * g[u][1] + double(p[u][2]) * g[u][2];
      angles.push_back(std::acos(std::clamp(dot, -1.0, 1.0)) * 180.0 / std::numbers::pi);
    }
  }
  if (angles.empty()) return std::nullopt;
  s.pixels = angles.size();
  CompensatedSum sum;
  std::uint64_t a = 0, b = 0, c = 0;
  for (double angle : angles) {
    sum.add(angle);
    a += angle < 11.25;
    b += angle < 22.5;
    c += angle < 30.0;
  }
  const double n = static_cast<double>(angles.size());
  s.mean_deg = sum.value() / n;
  s.within_11_25 = 100.0 * static_cast<double>(a) / n;
  s.within_22_5 = 100.0 * static_cast<double>(b) / n;
  s.within_30 = 100.0 * static_cast<double>(c) / n;
  const std::size_t mid = angles.size() / 2;
  std::nth_element(angles.begin(), angles.begin() + static_cast<std::ptrdiff_t>(mid), angles.end());
  const double upper = angles[mid];
  if (angles.size() % 2 == 1) {
    s.median_deg = upper;
  } else {
    const double lower =
        *std::max_element(angles.begin(), angles.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median_deg = 0.5 * (lower + upper);
  }
  return s;
}

}  // namespace hdc::metrics
