#include "depth_fit/prepared_frame.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "calib/error.h"
#include "calib/local_planes.h"
#include "depth_fit/point_sample.h"

namespace hdc::calib::depth_fit {
namespace {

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

// The GT's planes as a guide for the raw depth's where each raw pixel lands under `pose` (at
// the same pixel, after a motion, the GT says whether a different surface is planar).
LocalPlanes guide_where_raw_lands(const LocalPlanes& gt, const cv::Mat& raw, const Camera& cam,
                                  const Pose& pose) {
  LocalPlanes guide{cv::Mat::zeros(raw.size(), CV_32FC1), cv::Mat::zeros(raw.size(), CV_32FC1)};
  for (int y = 0; y < raw.rows; ++y) {
    const float* r = raw.ptr<float>(y);
    for (int x = 0; x < raw.cols; ++x) {
      cv::Point g_px;
      if (!(r[x] > 0.0f) || !lands_at(cam, pose, x, y, r[x], &g_px)) continue;
      guide.value.at<float>(y, x) = gt.value.at<float>(g_px);
      guide.rms.at<float>(y, x) = gt.rms.at<float>(g_px);
    }
  }
  return guide;
}

}  // namespace

PreparedFrame prepare_frame(const cv::Mat& raw_in, const cv::Mat& gt_in, const cv::Mat& mask,
                            const io::Intrinsics& intrinsics, const DepthAlignmentOptions& options,
                            double reach_m, const Pose* sample_pose) {
  check_inputs(raw_in, gt_in, mask);
  const Camera cam = camera_for(intrinsics, raw_in.size());
  PreparedFrame frame;
  DepthAlignment& result = frame.result;

  // (1) Units, before any geometry.
  DepthUnitsOptions units_options = options.units;
  units_options.mask_dilation_px = options.mask_dilation_px;
  units_options.min_pixels = options.min_points;
  result.units = check_depth_units(raw_in, gt_in, mask, units_options);
  result.valid_pixels = result.units.pixels;
  result.initial_scale = result.units.ratio;
  if (result.units.status != CheckStatus::ok) {
    result.reason = result.units.reason;
    return frame;
  }
  // The fit works in metres: a GT whose median depth is beyond any depth camera's range in
  // metres is taken to be in millimetres.
  result.gt_unit_m = result.units.gt_median > 20.0 ? 0.001 : 1.0;

  // (2) Pyramid of the units-corrected depths.
  std::vector<LevelData>& levels = frame.levels;
  levels.resize(1);
  levels[0].level.raw = clean_depth(raw_in, result.units.factor * result.gt_unit_m);
  levels[0].level.gt = clean_depth(gt_in, result.gt_unit_m);
  if (options.plane_radius_px > 0) {
    // The GT without its quantisation, the raw depth without most of its noise, both where the
    // GT says the surface is locally planar (calib/local_planes.h).
    const LocalPlanes gt_planes = fit_local_planes(levels[0].level.gt, options.plane_radius_px);
    const LocalPlanes raw_planes = fit_local_planes(levels[0].level.raw, options.plane_radius_px);
    levels[0].level.raw = replace_by_planes_where_planar(
        levels[0].level.raw, raw_planes,
        sample_pose ? guide_where_raw_lands(gt_planes, levels[0].level.raw, cam, *sample_pose)
                    : gt_planes,
        options.planar_rms_m);
    levels[0].level.gt = replace_by_planes_where_planar(levels[0].level.gt, gt_planes, gt_planes,
                                                        options.planar_rms_m);
  }
  levels[0].level.usable = usable_depth_region(mask, raw_in.size(), options.mask_dilation_px);
  levels[0].level.cam = cam;
  while (static_cast<int>(levels.size()) < options.pyramid_levels &&
         levels.back().level.cam.width / 2 >= options.min_level_width) {
    LevelData next;
    next.level = half_level(levels.back().level);
    levels.push_back(std::move(next));
  }
  for (auto& d : levels) {
    d.grid = std::make_unique<DepthGrid>(d.level.gt.ptr<float>(0), 0, d.level.gt.rows, 0,
                                         d.level.gt.cols);
    d.interp = std::make_unique<DepthInterpolator>(*d.grid);
    const double reach_px = reach_m > 0.0 ? pixels_at_median_depth(d.level, reach_m) : 0.0;
    sample_points(d.level, options.max_points, options.normal_bins, reach_px, sample_pose,
                  &d.points, &d.normals);
    if (reach_m > 0.0) d.surface = gt_surface(d.level, &d == &levels.front() ? 2 : 1);
  }
  const LevelData& finest = levels[0];
  if (static_cast<int>(finest.points.size()) < options.min_points) {
    result.reason = "only " + std::to_string(finest.points.size()) +
                    " pixels with a GT normal have depth in both raw and GT outside the mask";
    return frame;
  }

  Gauge& gauge = frame.gauge;
  for (const auto& p : finest.points) gauge.c += p;
  gauge.c /= static_cast<double>(finest.points.size());
  double spread = 0.0;
  for (const auto& p : finest.points) spread += (p - gauge.c).squaredNorm();
  gauge.rot_unit = std::max(std::sqrt(spread / finest.points.size()), 1e-3);
  gauge.scale_unit = std::max(gauge.c.norm(), 1e-3);
  frame.at_start = residuals_at(finest, Pose{}, options.gate_m);
  frame.ready = true;
  return frame;
}

}  // namespace hdc::calib::depth_fit
