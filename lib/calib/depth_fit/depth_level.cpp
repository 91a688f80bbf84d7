#include "depth_fit/depth_level.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <vector>

namespace hdc::calib::depth_fit {
namespace {

cv::Mat half_depth(const cv::Mat& d) {
  cv::Mat out(d.rows / 2, d.cols / 2, CV_32FC1);
  for (int y = 0; y < out.rows; ++y) {
    const float* a = d.ptr<float>(2 * y);
    const float* b = d.ptr<float>(2 * y + 1);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      const float v[4] = {a[2 * x], a[2 * x + 1], b[2 * x], b[2 * x + 1]};
      const float lo = std::min({v[0], v[1], v[2], v[3]});
      const float hi = std::max({v[0], v[1], v[2], v[3]});
      o[x] = lo > 0.0f && hi - lo <= 0.02f * lo ? 0.25f * (v[0] + v[1] + v[2] + v[3]) : 0.0f;
    }
  }
  return out;
}

cv::Mat half_mask(const cv::Mat& m) {
  cv::Mat out(m.rows / 2, m.cols / 2, CV_8UC1);
  for (int y = 0; y < out.rows; ++y) {
    const unsigned char* a = m.ptr<unsigned char>(2 * y);
    const unsigned char* b = m.ptr<unsigned char>(2 * y + 1);
    unsigned char* o = out.ptr<unsigned char>(y);
    for (int x = 0; x < out.cols; ++x) {
      o[x] = a[2 * x] && a[2 * x + 1] && b[2 * x] && b[2 * x + 1] ? 255 : 0;
    }
  }
  return out;
}

}  // namespace

cv::Mat clean_depth(const cv::Mat& depth, double factor) {
  cv::Mat out(depth.size(), CV_32FC1);
  for (int y = 0; y < depth.rows; ++y) {
    const float* in = depth.ptr<float>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      o[x] = has_depth(in[x]) ? static_cast<float>(in[x] * factor) : 0.0f;
    }
  }
  return out;
}

Level half_level(const Level& l) {
  Level h;
  h.raw = half_depth(l.raw);
  h.gt = half_depth(l.gt);
  h.usable = half_mask(l.usable);
  h.cam = {l.cam.fx / 2, l.cam.fy / 2, (l.cam.cx + 0.5) / 2 - 0.5, (l.cam.cy + 0.5) / 2 - 0.5,
           h.raw.cols,   h.raw.rows};
  return h;
}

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

bool gt_normal(const cv::Mat& gt, const Camera& cam, int x, int y, Eigen::Vector3d* normal) {
  const int h = std::max(2, (cam.width + 160) / 320);
  if (x - h < 0 || y - h < 0 || x + h >= gt.cols || y + h >= gt.rows) return false;
  const float zc = gt.at<float>(y, x);
  if (zc <= 0.0f) return false;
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

double pixels_at_median_depth(const Level& l, double metres) {
  std::vector<float> z;
  for (int y = 0; y < l.raw.rows; y += 4) {
    const float* r = l.raw.ptr<float>(y);
    const unsigned char* u = l.usable.ptr<unsigned char>(y);
    for (int x = 0; x < l.raw.cols; x += 4) {
      if (r[x] > 0.0f && u[x]) z.push_back(r[x]);
    }
  }
  if (z.empty()) return 0.0;
  const auto mid = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
  std::nth_element(z.begin(), mid, z.end());
  return l.cam.fx * metres / *mid;
}

}  // namespace hdc::calib::depth_fit
