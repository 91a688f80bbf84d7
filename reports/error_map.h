// Error-map panels for the report gallery: RGB | raw depth | prediction | GT | |error| side by
// side, with one shared, stated depth colour scale, a fixed stated error scale, colorbars with
// units, the object mask outlined and invalid pixels in neutral grey; plus the choice of which
// frames to render.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>  // cv::COLORMAP_*
#include <string>
#include <vector>

#include "io/frame.h"
#include "reports/eval_run.h"

namespace hdc::reports {

struct ErrorMapStyle {
  // Depth colour scale shared by raw, prediction and GT (and by every method: keep the style
  // fixed across a gallery). Values outside are clamped.
  double depth_min_m = 0.3;
  double depth_max_m = 1.5;
  // |prediction - GT| colour scale, 0 .. error_max_m, clamped above.
  double error_max_m = 0.1;
  int depth_colormap = cv::COLORMAP_VIRIDIS;
  int error_colormap = cv::COLORMAP_INFERNO;
  cv::Vec3b invalid_bgr{128, 128, 128};  // no GT / no depth / no prediction
  cv::Vec3b outline_bgr{255, 255, 255};  // object mask outline
  std::string caption;                   // drawn in the header, e.g. "HDCNet  scene3/12/d435"
};

// Where each part sits in a panel for frames of `frame_size`.
struct ErrorPanelLayout {
  cv::Size panel;
  std::array<cv::Rect, 5> tiles;  // rgb, raw, prediction, gt, error
  cv::Rect depth_bar;             // gradient of the depth scale
  cv::Rect error_bar;             // gradient of the error scale
};
ErrorPanelLayout error_panel_layout(cv::Size frame_size);

// Colour of a depth / an absolute error under `style` (the exact colours the panel uses).
cv::Vec3b depth_colour(double metres, const ErrorMapStyle& style);
cv::Vec3b error_colour(double abs_error_m, const ErrorMapStyle& style);

// `frame` at the scoring resolution (rgb, raw_depth, gt_depth, mask as in io/frame.h) and the
// prediction (CV_32FC1 metres, same size). Returns a BGR CV_8UC3 panel of
// error_panel_layout(frame size).panel. Error is shown where GT and prediction are both valid
// (finite, > 0), in the whole image; the mask outline marks the scored object pixels.
// Throws ReportsError naming the frame for mismatched sizes or types.
cv::Mat render_error_panel(const io::Frame& frame, const cv::Mat& prediction_metres,
                           const ErrorMapStyle& style);

// PNG, written atomically.
void write_png(const std::filesystem::path& path, const cv::Mat& bgr);

// Which frames to render: per method its `worst` frames by masked RMSE (per_frame.csv, frames with
// an empty mask never count), plus `fixed` frames that are the same for every method, spread
// evenly over the sorted list of frame ids all methods scored. Per method: worst first (highest
// RMSE, ties by id), then the fixed frames not already listed.
struct ErrorMapSelection {
  std::vector<std::string> fixed;
  std::map<std::string, std::vector<std::string>> by_method;
};
ErrorMapSelection select_error_map_frames(const std::vector<PerFrameRow>& per_frame,
                                          std::size_t worst = 5, std::size_t fixed = 3);

// File name of a panel in OUTDIR/error_maps/: "<method>__<frame id with '/' -> '_'>.png", other
// characters outside [A-Za-z0-9._-] replaced by '-'.
std::string error_map_file_name(const std::string& method, const std::string& frame_id);

// What the main job supplies for one (method, frame id): the frame at the scoring size and the
// method's prediction at that size.
struct PanelInput {
  io::Frame frame;
  cv::Mat prediction;
};
using PanelLoader =
    std::function<PanelInput(const std::string& method, const std::string& frame_id)>;

// Renders every selected (method, frame) to dir/error_map_file_name(method, id) (the folder
// report.html embeds when dir is OUTDIR/error_maps), captioned with method, frame id and the
// frame's masked RMSE from `per_frame`. Returns the written files in selection order.
std::vector<std::filesystem::path> write_error_gallery(const ErrorMapSelection& selection,
                                                       const std::vector<PerFrameRow>& per_frame,
                                                       const PanelLoader& load,
                                                       const std::filesystem::path& dir,
                                                       const ErrorMapStyle& style = {});

}  // namespace hdc::reports
