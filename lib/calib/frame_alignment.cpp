#include "calib/frame_alignment.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "calib/error.h"

namespace hdc::calib {
namespace {

std::string figure(double value, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << std::fixed << value;
  return s.str();
}

void check_sizes(const io::Frame& f) {
  const cv::Size size = f.rgb.size();
  auto same = [&](const cv::Mat& m) { return m.empty() || m.size() == size; };
  if (f.rgb.empty() || !same(f.raw_depth) || !same(f.gt_depth) || !same(f.mask)) {
    throw CalibError("frame " + f.id + ": rgb, raw depth, GT depth and mask differ in size");
  }
}

}  // namespace

void apply_thresholds(FrameAlignment& a, const AlignmentThresholds& t) {
  a.reasons.clear();
  bool flagged = false;
  bool not_converged = false;
  bool depth_missing = false;

  const DepthAlignment& d = a.depth;
  // A units error is its own finding, whatever the geometric fit says.
  if (d.units.finding) {
    flagged = true;
    a.reasons.push_back("units " + d.units.cause + ": " + d.units.description);
  }
  if (d.status == CheckStatus::ok) {
    if (d.rotation_deg > t.rot_deg) {
      flagged = true;
      a.reasons.push_back("rotation " + figure(d.rotation_deg) + " deg > " + figure(t.rot_deg));
    }
    if (d.translation_mm > t.trans_mm) {
      flagged = true;
      a.reasons.push_back("translation " + figure(d.translation_mm, 2) + " mm > " +
                          figure(t.trans_mm, 2));
    }
    if (std::abs(d.fit_scale - 1.0) > t.scale) {
      flagged = true;
      a.reasons.push_back("depth scale " + figure(d.fit_scale, 4) +
                          (d.units.finding ? " after the units correction" : "") + " (|s-1| > " +
                          figure(t.scale, 4) + ")");
    }
    // Where the scale is not separable from the offset along the normal, the fit's split of the
    // two is arbitrary (a 1.2 % scale error may show as 3 mm of translation and a 0.8 % scale):
    // their joint effect, the depth change, is what the data measure and what is judged.
    if (!d.scale_separable && std::abs(d.depth_change_mm) > t.trans_mm) {
      flagged = true;
      a.reasons.push_back("depth change along the view ray " + figure(d.depth_change_mm, 2) +
                          " mm (median) > " + figure(t.trans_mm, 2) +
                          " (scale not separable from an offset along the surface normal: a "
                          "depth scale error or a translation along the normal)");
    }
    if (!d.reason.empty()) a.reasons.push_back("depth-to-depth: " + d.reason);
  } else {
    depth_missing = d.status == CheckStatus::insufficient;
    not_converged = d.status == CheckStatus::not_converged;
    a.reasons.push_back("depth-to-depth " + std::string(to_string(d.status)) + ": " + d.reason);
  }

  auto colour = [&](const EdgeAlignment& e, const char* name) {
    if (e.status == CheckStatus::ok) {
      if (std::abs(e.dx_px) > t.px || std::abs(e.dy_px) > t.px) {
        flagged = true;
        a.reasons.push_back(std::string(name) + " offset (" + figure(e.dx_px, 2) + ", " +
                            figure(e.dy_px, 2) + ") px > " + figure(t.px, 2));
      }
    } else {
      not_converged = not_converged || e.status == CheckStatus::not_converged;
      a.reasons.push_back(std::string(name) + " " + std::string(to_string(e.status)) + ": " +
                          e.reason);
    }
  };
  colour(a.rgb_to_depth, "rgb-to-depth");
  colour(a.rgb_to_mask, "rgb-to-mask");
  const bool no_colour = a.rgb_to_depth.status == CheckStatus::insufficient &&
                         a.rgb_to_mask.status == CheckStatus::insufficient;

  for (const auto& finding : a.intrinsics) {
    flagged = true;
    a.reasons.push_back("intrinsics " + finding.check + ": " + finding.message);
  }

  if (flagged) {
    a.status = CheckStatus::flagged;
  } else if (not_converged) {
    a.status = CheckStatus::not_converged;
  } else if (depth_missing || no_colour) {
    a.status = CheckStatus::insufficient;
  } else {
    a.status = CheckStatus::ok;
  }
}

std::string AlignmentOptions::invalid_reason() const {
  for (const auto& [field, value] : {std::pair{"thresholds.rot_deg", thresholds.rot_deg},
                                     {"thresholds.trans_mm", thresholds.trans_mm},
                                     {"thresholds.scale", thresholds.scale},
                                     {"thresholds.px", thresholds.px}})
    if (!(std::isfinite(value) && value > 0.0))
      return std::string(field) + ": " + std::to_string(value) + " is not a positive number";
  if (std::string r = depth.invalid_reason(); !r.empty()) return "depth." + r;
  if (std::string r = edge_maps.invalid_reason(); !r.empty()) return "edge_maps." + r;
  if (std::string r = edges.invalid_reason(); !r.empty()) return "edges." + r;
  if (std::string r = intrinsics.invalid_reason(); !r.empty()) return "intrinsics." + r;
  return "";
}

FrameAlignment check_frame(const io::Frame& frame, const AlignmentOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty())
    throw CalibError("alignment options: " + reason);
  check_sizes(frame);
  FrameAlignment a;
  a.frame_id = frame.id;
  a.camera = frame.camera;
  a.intrinsics = check_frame_intrinsics(frame.id, frame.camera, frame.intrinsics, frame.width(),
                                        frame.height(), options.intrinsics);
  const bool usable_intrinsics = a.intrinsics.empty() || a.intrinsics.front().check != "finite";

  if (frame.raw_depth.empty() || frame.gt_depth.empty()) {
    a.depth.reason = "frame has no raw or no GT depth";
  } else if (!usable_intrinsics) {
    a.depth.reason = "intrinsics unusable";
  } else {
    a.depth = align_depth_to_depth(frame.raw_depth, frame.gt_depth, frame.mask, frame.intrinsics,
                                   options.depth);
  }

  const EdgeMap rgb_edge_map = rgb_edges(frame.rgb, options.edge_maps);
  if (frame.raw_depth.empty()) {
    a.rgb_to_depth.reason = "frame has no raw depth";
  } else {
    a.rgb_to_depth = align_edge_maps(rgb_edge_map, depth_edges(frame.raw_depth, options.edge_maps),
                                     options.edges);
  }
  if (frame.mask.empty()) {
    a.rgb_to_mask.reason = "frame has no mask";
  } else {
    // The agreement test is for the depth boundary only: a depth step is another quantity than
    // a colour edge, and where the two lie apart on one rim that is a limit of the comparison.
    // The mask is drawn on (or projected into) the colour image: its boundary is meant to be the
    // colour edge itself, and edges that disagree are a distorted mask, a finding to report.
    EdgeAlignmentOptions mask_options = options.edges;
    mask_options.max_offset_error_px = std::numeric_limits<double>::infinity();
    a.rgb_to_mask =
        align_edge_maps(rgb_edge_map, mask_edges(frame.mask, options.edge_maps), mask_options);
  }
  apply_thresholds(a, options.thresholds);
  return a;
}

}  // namespace hdc::calib
