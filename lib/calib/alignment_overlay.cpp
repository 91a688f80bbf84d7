#include "calib/alignment_overlay.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

namespace hdc::calib {
namespace {

cv::Mat shifted(const cv::Mat& edges, double dx, double dy) {
  cv::Mat out;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(edges, out, m, edges.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  return out;
}

cv::Mat edge_tile(const cv::Mat& rgb, const cv::Mat& rgb_e, const cv::Mat& depth_e,
                  const cv::Mat& mask_e, const std::string& label) {
  cv::Mat grey, tile;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  grey *= 0.45;
  cv::cvtColor(grey, tile, cv::COLOR_GRAY2BGR);
  tile.setTo(cv::Scalar(0, 200, 0), rgb_e);
  if (!depth_e.empty()) tile.setTo(cv::Scalar(0, 0, 255), depth_e);
  if (!mask_e.empty()) tile.setTo(cv::Scalar(255, 128, 0), mask_e);
  cv::putText(tile, label, {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255, 255, 255), 2);
  return tile;
}

cv::Mat error_tile(const cv::Mat& gt, const cv::Mat& depth, const std::string& label) {
  cv::Mat scaled(gt.size(), CV_8UC1);
  cv::Mat missing(gt.size(), CV_8UC1);
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      const float g = gt.at<float>(y, x);
      const float d = depth.empty() ? 0.0f : depth.at<float>(y, x);
      const bool ok = std::isfinite(g) && g > 0.0f && std::isfinite(d) && d > 0.0f;
      missing.at<unsigned char>(y, x) = ok ? 255 : 0;
      const double mm = ok ? std::abs(g - d) * 1000.0 : 0.0;
      scaled.at<unsigned char>(y, x) = cv::saturate_cast<unsigned char>(mm / 20.0 * 255.0);
    }
  }
  cv::Mat tile;
  cv::applyColorMap(scaled, tile, cv::COLORMAP_INFERNO);
  tile.setTo(cv::Scalar(90, 90, 90), missing == 0);
  cv::putText(tile, label, {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255, 255, 255), 2);
  return tile;
}

cv::Mat fit(const cv::Mat& tile, int width) {
  if (tile.cols <= width) return tile;
  cv::Mat out;
  const double f = static_cast<double>(width) / tile.cols;
  cv::resize(tile, out, {}, f, f, cv::INTER_AREA);
  return out;
}

}  // namespace

cv::Mat render_alignment_overlay(const io::Frame& frame, const FrameAlignment& a,
                                 const EdgeMapOptions& edge_options, int tile_width) {
  const cv::Mat rgb_e = rgb_edges(frame.rgb, edge_options).edges;
  const cv::Mat depth_e =
      frame.raw_depth.empty() ? cv::Mat() : depth_edges(frame.raw_depth, edge_options).edges;
  const cv::Mat mask_e =
      frame.mask.empty() ? cv::Mat() : mask_edges(frame.mask, edge_options).edges;
  const bool depth_ok = a.rgb_to_depth.status == CheckStatus::ok;
  const bool mask_ok = a.rgb_to_mask.status == CheckStatus::ok;
  const cv::Mat depth_after =
      depth_e.empty()
          ? cv::Mat()
          : (depth_ok ? shifted(depth_e, a.rgb_to_depth.dx_px, a.rgb_to_depth.dy_px) : depth_e);
  const cv::Mat mask_after =
      mask_e.empty()
          ? cv::Mat()
          : (mask_ok ? shifted(mask_e, a.rgb_to_mask.dx_px, a.rgb_to_mask.dy_px) : mask_e);

  std::vector<cv::Mat> tiles;
  tiles.push_back(edge_tile(frame.rgb, rgb_e, depth_e, mask_e, "edges as captured"));
  tiles.push_back(edge_tile(frame.rgb, rgb_e, depth_after, mask_after, "edges after offset"));
  const bool have_depth = !frame.raw_depth.empty() && !frame.gt_depth.empty();
  const cv::Mat gt = have_depth ? frame.gt_depth : cv::Mat::zeros(frame.rgb.size(), CV_32FC1);
  const cv::Mat raw = have_depth ? frame.raw_depth : cv::Mat::zeros(frame.rgb.size(), CV_32FC1);
  const cv::Mat corrected = (have_depth && a.depth.status != CheckStatus::insufficient)
                                ? apply_depth_alignment(raw, frame.intrinsics, a.depth)
                                : raw;
  tiles.push_back(error_tile(gt, raw, "|GT - raw| 0..20 mm"));
  tiles.push_back(error_tile(gt, corrected, "|GT - corrected raw|"));
  for (auto& t : tiles) t = fit(t, tile_width);
  cv::Mat top, bottom, panel;
  cv::hconcat(tiles[0], tiles[1], top);
  cv::hconcat(tiles[2], tiles[3], bottom);
  cv::vconcat(top, bottom, panel);
  return panel;
}

}  // namespace hdc::calib
