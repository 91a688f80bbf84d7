#include "jobs/info.h"

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/for_each_frame.h"
#include "io/dataset_registry.h"
#include "jobs/error.h"

namespace hdc::jobs {
namespace {

using nlohmann::json;

struct DepthStats {
  long long valid = 0;
  double min = 0, max = 0;
};

// Valid = finite and > 0 (the readers already turned non-finite values into 0).
DepthStats depth_stats(const cv::Mat& depth) {
  DepthStats s;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int y = 0; y < depth.rows; ++y) {
    const float* p = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x)
      if (std::isfinite(p[x]) && p[x] > 0) {
        ++s.valid;
        lo = std::min(lo, static_cast<double>(p[x]));
        hi = std::max(hi, static_cast<double>(p[x]));
      }
  }
  if (s.valid) {
    s.min = lo;
    s.max = hi;
  }
  return s;
}

json frame_facts(const io::Frame& f) {
  const DepthStats raw = depth_stats(f.raw_depth), gt = depth_stats(f.gt_depth);
  auto range = [](const DepthStats& s, bool max) -> json {
    if (!s.valid) return nullptr;
    return max ? s.max : s.min;
  };
  return {{"id", f.id},
          {"camera", f.camera},
          {"scene_type", f.scene_type},
          {"width", f.width()},
          {"height", f.height()},
          {"fx", f.intrinsics.fx},
          {"fy", f.intrinsics.fy},
          {"cx", f.intrinsics.cx},
          {"cy", f.intrinsics.cy},
          {"raw_valid", raw.valid},
          {"raw_nan", f.raw_non_finite},
          {"gt_valid", gt.valid},
          {"gt_nan", f.gt_non_finite},
          {"mask_pixels", cv::countNonZero(f.mask)},
          {"raw_min", range(raw, false)},
          {"raw_max", range(raw, true)},
          {"gt_min", range(gt, false)},
          {"gt_max", range(gt, true)}};
}

}  // namespace

std::string InfoOptions::invalid_reason() const {
  if (threads < 0) return "--threads: expected 0 (all cores) or more";
  return "";
}

json dataset_info(const InfoOptions& options) {
  if (const std::string reason = options.invalid_reason(); !reason.empty()) throw JobError(reason);
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(options.dataset);
  const std::size_t n = dataset->size();
  std::vector<json> facts(n);
  io::SkipLog skips;
  // An unreadable frame (OnError::kFail): the first in dataset order is reported.
  core::for_each_frame(n, options.threads, [&](std::size_t i) {
    const std::optional<io::Frame> frame = io::load_frame(*dataset, i, options.on_error, &skips);
    if (frame) facts[i] = frame_facts(*frame);
  });

  json report = {{"dataset", dataset->name()}, {"root", options.dataset.root.string()}};
  report["frames"] = json::array();
  std::map<std::string, int> by_split, by_camera, by_scene_type;
  for (std::size_t i = 0; i < n; ++i) {
    const io::FrameRecord& r = dataset->record(i);
    ++by_split[r.split];
    ++by_camera[r.camera];
    ++by_scene_type[r.scene_type];
    if (!facts[i].is_null()) report["frames"].push_back(std::move(facts[i]));
  }
  report["skipped"] = json::array();
  for (const auto& entry : skips.entries())
    report["skipped"].push_back({{"id", entry.frame_id}, {"error", entry.message}});
  report["summary"] = {{"frames_indexed", n},      {"frames_read", report["frames"].size()},
                       {"skipped", skips.count()}, {"by_split", by_split},
                       {"by_camera", by_camera},   {"by_scene_type", by_scene_type}};
  return report;
}

json dataset_readers_info() {
  json readers = json::array();
  for (const io::DatasetReaderInfo& r : io::dataset_readers()) {
    json options = json::array();
    for (const io::ReaderOption& o : r.options)
      options.push_back({{"flag", io::option_name(o.option, io::OptionSpelling::kCommandLine)},
                         {"keyword", io::option_name(o.option, io::OptionSpelling::kPython)},
                         {"help", o.help},
                         {"values", o.values},
                         {"default", o.default_value}});
    const io::FrameContents& f = r.frames;
    readers.push_back({{"name", r.name},
                       {"display_name", r.display_name},
                       {"description", r.description},
                       {"default_protocol", r.default_protocol},
                       {"options", options},
                       {"frames",
                        {{"rgb", f.rgb},
                         {"raw_depth", f.raw_depth},
                         {"gt_depth", f.gt_depth},
                         {"mask", f.mask},
                         {"intrinsics", f.intrinsics},
                         {"gt_normals", r.gt_normals.path != nullptr},
                         {"objects", f.objects},
                         {"note", f.note}}}});
  }
  return readers;
}

}  // namespace hdc::jobs
