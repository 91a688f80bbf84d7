#include "calib/edge_maps.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "calib/error.h"
#include "calib/option_checks.h"

namespace hdc::calib {
namespace {

// Sobel responses of log depth are scaled by this before becoming the int16 input Canny wants.
constexpr double kDepthGradientScale = 1000.0;
// A unit step between two neighbours gives a 3x3 Sobel response of 4.
constexpr double kSobelStepGain = 4.0;

float magnitude_at(const cv::Mat& gx, const cv::Mat& gy, double x, double y) {
  // Bilinear sample of |g| (the caller keeps (x, y) at least one pixel inside the image).
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  auto mag = [&](int xx, int yy) { return std::hypot(gx.at<float>(yy, xx), gy.at<float>(yy, xx)); };
  return static_cast<float>((1 - fy) * ((1 - fx) * mag(x0, y0) + fx * mag(x0 + 1, y0)) +
                            fy * ((1 - fx) * mag(x0, y0 + 1) + fx * mag(x0 + 1, y0 + 1)));
}

void check_options(const EdgeMapOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw CalibError("edge map options: " + reason);
}

}  // namespace

std::string EdgeMapOptions::invalid_reason() const {
  return first_reason(
      {at_least("rgb_low", rgb_low, 0.0, "a gradient magnitude is never negative"),
       at_least("rgb_high", rgb_high, rgb_low, "rgb_low (Canny would swap the two)"),
       at_least("rgb_blur_sigma", rgb_blur_sigma, 0.0, "0 = no blur"),
       positive("depth_low_step", depth_low_step),
       at_least("depth_high_step", depth_high_step, depth_low_step,
                "depth_low_step (Canny would swap the two)")});
}

EdgeMap rgb_edges(const cv::Mat& rgb, const EdgeMapOptions& options) {
  if (rgb.empty() || rgb.type() != CV_8UC3) throw CalibError("rgb_edges: image must be CV_8UC3");
  check_options(options);
  // Colour gradients (Canny keeps, per pixel, the channel with the strongest one): a red box on
  // a brown table has little contrast in grey but plenty in colour.
  // A new buffer for the blur: `blurred = rgb` would share the caller's pixels and blur them.
  cv::Mat blurred;
  if (options.rgb_blur_sigma > 0.0)
    cv::GaussianBlur(rgb, blurred, {0, 0}, options.rgb_blur_sigma);
  else
    blurred = rgb;
  cv::Mat dx, dy;
  cv::Sobel(blurred, dx, CV_16S, 1, 0, 3);
  cv::Sobel(blurred, dy, CV_16S, 0, 1, 3);
  EdgeMap map;
  cv::Canny(dx, dy, map.edges, options.rgb_low, options.rgb_high, true);
  map.gx.create(rgb.size(), CV_32FC1);
  map.gy.create(rgb.size(), CV_32FC1);
  for (int y = 0; y < rgb.rows; ++y) {
    const cv::Vec3s* px = dx.ptr<cv::Vec3s>(y);
    const cv::Vec3s* py = dy.ptr<cv::Vec3s>(y);
    float* gx = map.gx.ptr<float>(y);
    float* gy = map.gy.ptr<float>(y);
    for (int x = 0; x < rgb.cols; ++x) {
      int best = 0;
      int best_m = -1;
      for (int c = 0; c < 3; ++c) {
        const int m = px[x][c] * px[x][c] + py[x][c] * py[x][c];
        if (m > best_m) {
          best_m = m;
          best = c;
        }
      }
      gx[x] = px[x][best];
      gy[x] = py[x][best];
    }
  }
  return map;
}

EdgeMap depth_edges(const cv::Mat& depth, const EdgeMapOptions& options) {
  if (depth.empty() || depth.type() != CV_32FC1) {
    throw CalibError("depth_edges: depth must be CV_32FC1");
  }
  check_options(options);
  cv::Mat log_depth(depth.size(), CV_32FC1);
  cv::Mat missing(depth.size(), CV_8UC1);
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    float* l = log_depth.ptr<float>(y);
    unsigned char* m = missing.ptr<unsigned char>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const bool ok = std::isfinite(d[x]) && d[x] > 0.0f;
      l[x] = ok ? std::log(d[x]) : 0.0f;
      m[x] = ok ? 0 : 255;
    }
  }
  // Gradients touching a missing pixel are meaningless: drop them.
  cv::Mat near_missing;
  cv::dilate(missing, near_missing, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
  EdgeMap map;
  cv::Sobel(log_depth, map.gx, CV_32F, 1, 0, 3);
  cv::Sobel(log_depth, map.gy, CV_32F, 0, 1, 3);
  map.gx.setTo(0.0f, near_missing);
  map.gy.setTo(0.0f, near_missing);
  cv::Mat dx, dy;
  map.gx.convertTo(dx, CV_16SC1, kDepthGradientScale);
  map.gy.convertTo(dy, CV_16SC1, kDepthGradientScale);
  // Canny's L2 magnitude of a relative step s is about 4 * log(1 + s) * scale.
  const double low = std::log1p(options.depth_low_step) * kSobelStepGain * kDepthGradientScale;
  const double high = std::log1p(options.depth_high_step) * kSobelStepGain * kDepthGradientScale;
  cv::Canny(dx, dy, map.edges, low, high, true);
  return map;
}

EdgeMap mask_edges(const cv::Mat& mask, const EdgeMapOptions& options) {
  if (mask.empty() || mask.type() != CV_8UC1) throw CalibError("mask_edges: mask must be CV_8UC1");
  check_options(options);
  // Blurred like the RGB, so that both edge maps see the same staircase on slanted boundaries.
  cv::Mat binary = mask > 0;
  if (options.rgb_blur_sigma > 0.0)
    cv::GaussianBlur(binary, binary, {0, 0}, options.rgb_blur_sigma);
  cv::Mat dx, dy;
  cv::Sobel(binary, dx, CV_16S, 1, 0, 3);
  cv::Sobel(binary, dy, CV_16S, 0, 1, 3);
  EdgeMap map;
  cv::Canny(dx, dy, map.edges, 200, 400, true);
  dx.convertTo(map.gx, CV_32F);
  dy.convertTo(map.gy, CV_32F);
  return map;
}

std::vector<EdgePoint> edge_points(const EdgeMap& map, int margin) {
  margin = std::max(margin, 2);
  std::vector<EdgePoint> points;
  for (int y = margin; y < map.edges.rows - margin; ++y) {
    const unsigned char* row = map.edges.ptr<unsigned char>(y);
    for (int x = margin; x < map.edges.cols - margin; ++x) {
      if (!row[x]) continue;
      const double gx = map.gx.at<float>(y, x);
      const double gy = map.gy.at<float>(y, x);
      const double m0 = std::hypot(gx, gy);
      if (!(m0 > 0.0)) continue;
      const double nx = gx / m0, ny = gy / m0;
      // Parabola through |g| at -1, 0, +1 px along the normal: for a step between two pixels
      // the peak lies exactly half-way, whichever of the two Canny kept.
      const double mm = magnitude_at(map.gx, map.gy, x - nx, y - ny);
      const double mp = magnitude_at(map.gx, map.gy, x + nx, y + ny);
      const double curvature = mm - 2.0 * m0 + mp;
      double offset = curvature < 0.0 ? 0.5 * (mm - mp) / curvature : 0.0;
      offset = std::clamp(offset, -0.5, 0.5);
      points.push_back({x + offset * nx, y + offset * ny, nx, ny, x, y});
    }
  }
  return points;
}

}  // namespace hdc::calib
