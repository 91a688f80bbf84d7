#include "reports/error_map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/file_names.h"
#include "io/error.h"
#include "io/png_libpng.h"
#include "reports/atomic_file.h"
#include "reports/error.h"

namespace hdc::reports {
namespace {

constexpr int kHeader = 34;  // caption line + tile titles
constexpr int kFooter = 44;  // colorbars with tick labels
constexpr int kBarHeight = 12;
constexpr double kFontScale = 0.4;
const cv::Scalar kText(0, 0, 0);
const cv::Scalar kBackground(255, 255, 255);

bool valid_depth(float v) { return std::isfinite(v) && v > 0.0f; }

// The 256-entry BGR lookup table of an OpenCV colormap.
cv::Mat colormap_lut(int colormap) {
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
  cv::Mat lut;
  cv::applyColorMap(ramp, lut, colormap);
  return lut;
}

int level(double value, double lo, double hi) {
  if (!(hi > lo)) return 0;
  const double t = std::clamp((value - lo) / (hi - lo), 0.0, 1.0);
  return static_cast<int>(std::lround(t * 255.0));
}

void check_style(const ErrorMapStyle& style) {
  if (!(style.depth_max_m > style.depth_min_m))
    throw ReportsError("error map style: depth_max_m must exceed depth_min_m");
  if (!(style.error_max_m > 0.0)) throw ReportsError("error map style: error_max_m must be > 0");
}

// A depth-like CV_32F map drawn with a colormap over [lo, hi], invalid pixels grey.
cv::Mat colourise(const cv::Mat& values, const cv::Mat& valid, double lo, double hi,
                  const cv::Mat& lut, const cv::Vec3b& invalid) {
  cv::Mat out(values.size(), CV_8UC3);
  for (int y = 0; y < values.rows; ++y) {
    const float* v = values.ptr<float>(y);
    const std::uint8_t* ok = valid.ptr<std::uint8_t>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < values.cols; ++x)
      o[x] = ok[x] ? lut.at<cv::Vec3b>(0, level(v[x], lo, hi)) : invalid;
  }
  return out;
}

cv::Mat valid_mask(const cv::Mat& depth) {
  cv::Mat valid(depth.size(), CV_8UC1);
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    std::uint8_t* o = valid.ptr<std::uint8_t>(y);
    for (int x = 0; x < depth.cols; ++x) o[x] = valid_depth(d[x]) ? 1 : 0;
  }
  return valid;
}

std::string fixed_text(double value, int decimals) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

void put_text(cv::Mat& image, const std::string& text, cv::Point origin) {
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, kFontScale, kText, 1, cv::LINE_AA);
}

void draw_colorbar(cv::Mat& panel, const cv::Rect& bar, const cv::Mat& lut, double lo, double hi,
                   const std::string& unit_label, int decimals) {
  for (int x = 0; x < bar.width; ++x) {
    const int l = bar.width > 1 ? static_cast<int>(std::lround(255.0 * x / (bar.width - 1))) : 0;
    panel(cv::Rect(bar.x + x, bar.y, 1, bar.height)).setTo(lut.at<cv::Vec3b>(0, l));
  }
  // Frame drawn just outside the bar, so the end columns keep the scale's end colours.
  cv::rectangle(panel, cv::Rect(bar.x - 1, bar.y - 1, bar.width + 2, bar.height + 2), kText, 1);
  const int text_y = bar.y + bar.height + 13;
  put_text(panel, fixed_text(lo, decimals), {bar.x, text_y});
  const std::string hi_text = fixed_text(hi, decimals);
  int baseline = 0;
  const cv::Size hi_size =
      cv::getTextSize(hi_text, cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline);
  put_text(panel, hi_text, {bar.x + bar.width - hi_size.width, text_y});
  const cv::Size label_size =
      cv::getTextSize(unit_label, cv::FONT_HERSHEY_SIMPLEX, kFontScale, 1, &baseline);
  put_text(panel, unit_label, {bar.x + (bar.width - label_size.width) / 2, text_y});
}

}  // namespace

ErrorPanelLayout error_panel_layout(cv::Size frame_size) {
  ErrorPanelLayout layout;
  const int w = frame_size.width, h = frame_size.height;
  layout.panel = {5 * w, kHeader + h + kFooter};
  for (int i = 0; i < 5; ++i) layout.tiles[i] = {i * w, kHeader, w, h};
  const int bar_y = kHeader + h + 6;
  const int margin = std::min(10, w / 10);
  // The depth bar spans the three depth tiles (raw, prediction, GT); the error bar its tile.
  layout.depth_bar = {w + margin, bar_y, 3 * w - 2 * margin, kBarHeight};
  layout.error_bar = {4 * w + margin, bar_y, w - 2 * margin, kBarHeight};
  return layout;
}

cv::Vec3b depth_colour(double metres, const ErrorMapStyle& style) {
  check_style(style);
  return colormap_lut(style.depth_colormap)
      .at<cv::Vec3b>(0, level(metres, style.depth_min_m, style.depth_max_m));
}

cv::Vec3b error_colour(double abs_error_m, const ErrorMapStyle& style) {
  check_style(style);
  return colormap_lut(style.error_colormap)
      .at<cv::Vec3b>(0, level(abs_error_m, 0.0, style.error_max_m));
}

cv::Mat render_error_panel(const io::Frame& frame, const cv::Mat& prediction_metres,
                           const ErrorMapStyle& style) {
  check_style(style);
  const std::string who = frame.id.empty() ? std::string("<frame>") : frame.id;
  const cv::Size size = frame.gt_depth.size();
  if (frame.gt_depth.empty() || frame.gt_depth.type() != CV_32FC1)
    throw ReportsError(who, "error map needs a CV_32FC1 GT depth");
  auto same = [&](const cv::Mat& m, int type, const char* what) {
    if (m.size() != size || m.type() != type)
      throw ReportsError(who, std::string("error map: ") + what + " must be " +
                                  (type == CV_32FC1  ? "CV_32FC1"
                                   : type == CV_8UC1 ? "CV_8UC1"
                                                     : "CV_8UC3") +
                                  " of the GT size " + std::to_string(size.width) + "x" +
                                  std::to_string(size.height));
  };
  same(frame.rgb, CV_8UC3, "rgb");
  same(frame.raw_depth, CV_32FC1, "raw depth");
  same(frame.mask, CV_8UC1, "mask");
  same(prediction_metres, CV_32FC1, "prediction");

  const cv::Mat depth_lut = colormap_lut(style.depth_colormap);
  const cv::Mat error_lut = colormap_lut(style.error_colormap);
  const ErrorPanelLayout layout = error_panel_layout(size);
  cv::Mat panel(layout.panel, CV_8UC3, kBackground);

  cv::Mat rgb_bgr;
  cv::cvtColor(frame.rgb, rgb_bgr, cv::COLOR_RGB2BGR);
  const cv::Mat gt_valid = valid_mask(frame.gt_depth);
  const cv::Mat pred_valid = valid_mask(prediction_metres);
  cv::Mat error_valid;
  cv::bitwise_and(gt_valid, pred_valid, error_valid);
  cv::Mat error;
  cv::absdiff(prediction_metres, frame.gt_depth, error);

  const double lo = style.depth_min_m, hi = style.depth_max_m;
  const std::array<cv::Mat, 5> tiles = {
      rgb_bgr,
      colourise(frame.raw_depth, valid_mask(frame.raw_depth), lo, hi, depth_lut, style.invalid_bgr),
      colourise(prediction_metres, pred_valid, lo, hi, depth_lut, style.invalid_bgr),
      colourise(frame.gt_depth, gt_valid, lo, hi, depth_lut, style.invalid_bgr),
      colourise(error, error_valid, 0.0, style.error_max_m, error_lut, style.invalid_bgr)};

  std::vector<std::vector<cv::Point>> contours;
  cv::Mat object = frame.mask > 0;
  cv::findContours(object, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  static const std::array<const char*, 5> kTitles = {"RGB", "raw depth", "prediction", "GT depth",
                                                     "|error|"};
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    cv::Mat target = panel(layout.tiles[i]);
    tiles[i].copyTo(target);
    cv::drawContours(target, contours, -1, cv::Scalar(style.outline_bgr), 1, cv::LINE_8);
    put_text(panel, kTitles[i], {layout.tiles[i].x + 4, kHeader - 6});
  }
  if (!style.caption.empty()) put_text(panel, style.caption, {4, 13});
  // Legend under the RGB tile: what grey means and that errors saturate.
  put_text(panel, "grey: no depth / GT / pred", {4, layout.depth_bar.y + 9});
  put_text(panel, "outline: object mask", {4, layout.depth_bar.y + 24});
  draw_colorbar(panel, layout.depth_bar, depth_lut, lo, hi, "depth [m]", 2);
  draw_colorbar(panel, layout.error_bar, error_lut, 0.0, style.error_max_m, "|err| [m], clamped",
                2);
  return panel;
}

void write_png(const std::filesystem::path& path, const cv::Mat& bgr) {
  std::vector<unsigned char> bytes;
  try {
    bytes = io::encode_png(bgr, io::PngOrder::bgr, path.string());
  } catch (const io::IoError&) {
    throw ReportsError(path.string(), "PNG encoding failed");
  }
  write_file_atomic(path,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

ErrorMapSelection select_error_map_frames(const std::vector<PerFrameRow>& per_frame,
                                          std::size_t worst, std::size_t fixed) {
  ErrorMapSelection selection;
  std::map<std::string, std::vector<const PerFrameRow*>> rows;
  std::vector<std::string> methods;  // first-seen order
  for (const auto& row : per_frame) {
    if (!rows.count(row.method)) methods.push_back(row.method);
    auto& list = rows[row.method];
    if (row.pixels > 0 && std::isfinite(row.values[0])) list.push_back(&row);
  }
  // Fixed frames: among ids every method scored, evenly spaced in sorted order.
  std::set<std::string> common;
  bool first = true;
  for (const auto& method : methods) {
    std::set<std::string> ids;
    for (const auto* row : rows[method]) ids.insert(row->frame_id);
    if (first) {
      common = std::move(ids);
      first = false;
    } else {
      std::set<std::string> both;
      std::set_intersection(common.begin(), common.end(), ids.begin(), ids.end(),
                            std::inserter(both, both.end()));
      common = std::move(both);
    }
  }
  const std::vector<std::string> sorted(common.begin(), common.end());
  const std::size_t count = std::min(fixed, sorted.size());
  for (std::size_t k = 0; k < count; ++k) {
    // Centres of `count` equal slices of the list: deterministic and spread out.
    const std::size_t index = (2 * k + 1) * sorted.size() / (2 * count);
    selection.fixed.push_back(sorted[index]);
  }
  for (const auto& method : methods) {
    auto list = rows[method];
    std::sort(list.begin(), list.end(), [](const PerFrameRow* a, const PerFrameRow* b) {
      if (a->values[0] != b->values[0]) return a->values[0] > b->values[0];
      return a->frame_id < b->frame_id;
    });
    std::vector<std::string>& chosen = selection.by_method[method];
    for (std::size_t i = 0; i < list.size() && chosen.size() < worst; ++i)
      chosen.push_back(list[i]->frame_id);
    for (const auto& id : selection.fixed)
      if (std::find(chosen.begin(), chosen.end(), id) == chosen.end()) chosen.push_back(id);
  }
  return selection;
}

std::string error_map_file_name(const std::string& method, const std::string& frame_id) {
  return core::file_name_part(method, '-', "") + "__" + core::file_name_part(frame_id, '_', "") +
         ".png";
}

std::vector<std::filesystem::path> write_error_gallery(const ErrorMapSelection& selection,
                                                       const std::vector<PerFrameRow>& per_frame,
                                                       const PanelLoader& load,
                                                       const std::filesystem::path& dir,
                                                       const ErrorMapStyle& style) {
  std::map<std::pair<std::string, std::string>, double> rmse;
  for (const auto& row : per_frame) rmse[{row.method, row.frame_id}] = row.values[0];
  std::vector<std::filesystem::path> written;
  for (const auto& [method, ids] : selection.by_method) {
    for (const auto& id : ids) {
      PanelInput input = load(method, id);
      ErrorMapStyle captioned = style;
      captioned.caption = method + "  " + id;
      if (auto it = rmse.find({method, id}); it != rmse.end() && std::isfinite(it->second))
        captioned.caption += "  masked RMSE " + fixed_text(it->second, 4) + " m";
      const auto path = dir / error_map_file_name(method, id);
      write_png(path, render_error_panel(input.frame, input.prediction, captioned));
      written.push_back(path);
    }
  }
  return written;
}

}  // namespace hdc::reports
