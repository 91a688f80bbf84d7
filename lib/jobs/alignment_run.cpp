#include "jobs/alignment_run.h"

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "core/for_each_frame.h"
#include "jobs/error.h"

namespace hdc::jobs {

std::string AlignmentRunOptions::invalid_reason() const {
  if (out.empty()) return "--out is required";
  const auto& t = checks.thresholds;
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"--threshold-rot-deg", t.rot_deg},
        {"--threshold-trans-mm", t.trans_mm},
        {"--threshold-scale", t.scale},
        {"--threshold-px", t.px}}) {
    if (!(std::isfinite(value) && value > 0.0))
      return std::string(name) + ": expected a positive number";
  }
  if (threads < 0) return "--threads: expected 0 (all cores) or more";
  if (max_overlays < 0) return "--max-overlays: expected 0 or more";
  return {};
}

AlignmentRunResult run_alignment(const AlignmentRunOptions& args) {
  if (const std::string reason = args.invalid_reason(); !reason.empty()) throw JobError(reason);
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);
  const std::size_t n = dataset->size();

  AlignmentRunResult result;
  calib::AlignmentReport& report = result.report;
  report.dataset = dataset->name();
  report.root = args.dataset.root.string();
  report.command = args.command;
  report.options = args.checks;

  std::vector<std::optional<calib::FrameAlignment>> checked(n);
  std::vector<io::Intrinsics> intrinsics(n);
  io::SkipLog skips;
  core::for_each_frame(n, args.threads, [&](std::size_t i) {
    const std::optional<io::Frame> frame = io::load_frame(*dataset, i, args.on_error, &skips);
    if (!frame) return;
    checked[i] = calib::check_frame(*frame, args.checks);
    intrinsics[i] = frame->intrinsics;
  });

  calib::IntrinsicsConsistency consistency(args.checks.intrinsics);
  for (std::size_t i = 0; i < n; ++i) {
    if (!checked[i]) continue;
    consistency.add(checked[i]->frame_id, checked[i]->camera, intrinsics[i]);
    report.frames.push_back(std::move(*checked[i]));
  }
  report.consistency = consistency.findings();
  report.intrinsics_by_camera = consistency.variants();
  for (const auto& entry : skips.entries())
    report.skipped.push_back({entry.frame_id, entry.message});

  // Overlays for the first flagged frames in dataset order (frames are decoded again: keeping
  // every frame's images in memory would not scale).
  std::vector<std::size_t> flagged;
  for (std::size_t i = 0; i < report.frames.size(); ++i) {
    if (report.frames[i].status == calib::CheckStatus::flagged &&
        static_cast<int>(flagged.size()) < args.max_overlays) {
      flagged.push_back(i);
    }
  }
  std::vector<std::string> overlay_paths(flagged.size());
  core::for_each_frame(flagged.size(), args.threads, [&](std::size_t k) {
    const calib::FrameAlignment& a = report.frames[flagged[k]];
    const io::Frame frame = dataset->load(a.frame_id);
    overlay_paths[k] = calib::write_overlay_png(
        args.out, a.frame_id, calib::render_alignment_overlay(frame, a, args.checks.edge_maps));
  });
  for (std::size_t k = 0; k < flagged.size(); ++k) {
    report.overlays[report.frames[flagged[k]].frame_id] = overlay_paths[k];
  }

  calib::write_alignment_report(report, args.out);

  for (const auto& f : report.frames) {
    ++result.by_status[static_cast<int>(f.status)];
    result.units_errors += f.depth.units.finding ? 1 : 0;
  }
  result.skipped = skips.count();
  return result;
}

}  // namespace hdc::jobs
