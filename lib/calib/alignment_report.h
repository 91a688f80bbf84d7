// The output folder of `hdc-eval align`, every file written atomically:
//   alignment.csv   frame_id,valid_pixels,rot_deg,trans_mm,scale,rms_before_mm,rms_after_mm,
//                   inliers,rgb_dx_px,rgb_dy_px,mask_dx_px,mask_dy_px,status,units_factor
//                   (figures of a check that could not run are empty cells; scale is the total
//                   GT/raw factor, units_factor the units check's part of it: 1 = no units
//                   error, 0.001 = raw in millimetres with GT in metres, 0.25 / 4 = TransCG
//                   L515 vs D435 depth scale, anything else measured)
//   alignment.json  summary, thresholds, options, intrinsics findings, per-frame reasons (the
//                   command and provenance are in the job's alignment_run.json)
//   flagged.txt     ids of flagged frames, one per line (the main job's --exclude FILE)
//   alignment.html  flagged frames with their overlays (PNGs in overlays/)
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include "calib/frame_alignment.h"
#include "calib/intrinsics_check.h"

namespace hdc::calib {

inline constexpr const char* kAlignmentCsvHeader =
    "frame_id,valid_pixels,rot_deg,trans_mm,scale,rms_before_mm,rms_after_mm,inliers,rgb_dx_px,"
    "rgb_dy_px,mask_dx_px,mask_dy_px,status,units_factor";

struct AlignmentReport {
  std::string dataset;
  std::string root;
  AlignmentOptions options;
  std::vector<FrameAlignment> frames;          // dataset order
  std::vector<IntrinsicsFinding> consistency;  // across-dataset intrinsics findings
  std::map<std::string, std::vector<io::Intrinsics>> intrinsics_by_camera;
  std::map<std::string, std::string> overlays;  // frame id -> PNG path relative to the folder
  std::vector<std::pair<std::string, std::string>> skipped;  // unreadable frames: id, message
};

// Writes the four files into out_dir (created if needed). Throws CalibError / io::IoError.
void write_alignment_report(const AlignmentReport& report, const std::filesystem::path& out_dir);

// The CSV text alone (header + one row per frame).
std::string alignment_csv(const std::vector<FrameAlignment>& frames);

// "overlays/<id with '/' -> '__'>.png": where a frame's overlay goes, relative to the folder.
std::string overlay_path(const std::string& frame_id);

// Writes a BGR panel as out_dir/overlay_path(frame_id) atomically; returns that relative path,
// for AlignmentReport::overlays.
std::string write_overlay_png(const std::filesystem::path& out_dir, const std::string& frame_id,
                              const cv::Mat& bgr);

}  // namespace hdc::calib
