// `hdc-eval info`: opens a dataset, decodes every selected frame (in parallel,
// core/for_each_frame.h) and gathers per-frame facts (size, intrinsics, valid/non-finite depth
// counts, value ranges) plus a summary by split, camera and scene type; or lists the dataset
// readers.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "io/dataset.h"
#include "io/load_policy.h"

namespace hdc::jobs {

struct InfoOptions {
  io::DatasetOptions dataset;
  io::OnError on_error = io::OnError::kFail;
  int threads = 0;  // 0 = all cores

  // "" when valid, else the option at fault (the dataset selection is the registry's to check).
  std::string invalid_reason() const;
};

// {"dataset", "root", "frames": [{id, camera, scene_type, width, height, fx, fy, cx, cy,
// raw_valid, raw_nan, gt_valid, gt_nan, mask_pixels, raw_min, raw_max, gt_min, gt_max}],
// "skipped": [{id, error}], "summary": {frames_indexed, frames_read, skipped, by_split,
// by_camera, by_scene_type}} (`hdc-eval info --format json` prints it). Ranges are null for a
// frame without valid depth. Throws JobError for invalid options, io::IoError for the first
// unreadable frame in dataset order with OnError::kFail.
nlohmann::json dataset_info(const InfoOptions& options);

// The registered dataset readers (io/dataset_registry.h), for `hdc-eval info` without
// --dataset: [{name, display_name, description, default_protocol, options: [{flag, keyword,
// help, values, default}], frames: {rgb, raw_depth, gt_depth, mask, intrinsics, gt_normals,
// objects, note}}], in registration order.
nlohmann::json dataset_readers_info();

}  // namespace hdc::jobs
