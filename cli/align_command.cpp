// `hdc-eval align`: camera/depth alignment checks over a dataset (lib/calib), parallel over
// frames; writes alignment.csv/.json, flagged.txt and alignment.html into --out. The summary
// line counts the frames with a depth units error (also in alignment.csv's units_factor).
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>

#include "calib/alignment.h"
#include "cli/commands.h"
#include "io/dataset.h"
#include "io/load_policy.h"

namespace hdc::cli {
namespace {

struct AlignArgs {
  io::DatasetOptions dataset;
  std::filesystem::path out;
  calib::AlignmentOptions options;
  int threads = 0;
  int max_overlays = 100;
  std::string on_error = "fail";
};

std::string describe_command(const AlignArgs& a) {
  std::string c = "hdc-eval align --dataset " + a.dataset.dataset + " --root " +
                  a.dataset.root.string() + " --out " + a.out.string();
  if (a.dataset.dataset == "transcg")
    c += " --split " + a.dataset.split + " --camera " + a.dataset.camera;
  for (const auto& s : a.dataset.subsets) c += " --subset " + s;
  const auto& t = a.options.thresholds;
  c += " --threshold-rot-deg " + std::to_string(t.rot_deg) + " --threshold-trans-mm " +
       std::to_string(t.trans_mm) + " --threshold-scale " + std::to_string(t.scale) +
       " --threshold-px " + std::to_string(t.px);
  return c;
}

void run_align(const AlignArgs& args) {
  const io::OnError policy = io::parse_on_error(args.on_error);
  const std::unique_ptr<io::Dataset> dataset = io::open_dataset(args.dataset);
  const std::size_t n = dataset->size();

  calib::AlignmentReport report;
  report.dataset = dataset->name();
  report.root = args.dataset.root.string();
  report.command = describe_command(args);
  report.options = args.options;

  std::vector<std::optional<calib::FrameAlignment>> results(n);
  std::vector<io::Intrinsics> intrinsics(n);
  io::SkipLog skips;
  tbb::task_arena arena(args.threads > 0 ? args.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      const std::optional<io::Frame> frame = io::load_frame(*dataset, i, policy, &skips);
      if (!frame) return;
      results[i] = calib::check_frame(*frame, args.options);
      intrinsics[i] = frame->intrinsics;
    });
  });

  calib::IntrinsicsConsistency consistency(args.options.intrinsics);
  for (std::size_t i = 0; i < n; ++i) {
    if (!results[i]) continue;
    consistency.add(results[i]->frame_id, results[i]->camera, intrinsics[i]);
    report.frames.push_back(std::move(*results[i]));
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
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, flagged.size(), [&](std::size_t k) {
      const calib::FrameAlignment& a = report.frames[flagged[k]];
      const io::Frame frame = dataset->load(a.frame_id);
      overlay_paths[k] = calib::write_overlay_png(
          args.out, a.frame_id, calib::render_alignment_overlay(frame, a, args.options.edge_maps));
    });
  });
  for (std::size_t k = 0; k < flagged.size(); ++k) {
    report.overlays[report.frames[flagged[k]].frame_id] = overlay_paths[k];
  }

  calib::write_alignment_report(report, args.out);

  int counts[4] = {0, 0, 0, 0};
  int units = 0;
  for (const auto& f : report.frames) {
    ++counts[static_cast<int>(f.status)];
    units += f.depth.units.finding;
  }
  std::cout << "aligned " << report.frames.size() << " frames: " << counts[0] << " ok, "
            << counts[1] << " flagged, " << counts[2] << " insufficient, " << counts[3]
            << " not_converged";
  if (units > 0) std::cout << " (" << units << " with a depth units error)";
  if (skips.count() > 0) std::cout << ", " << skips.count() << " skipped (unreadable)";
  std::cout << "; report in " << args.out.string() << "\n";
}

}  // namespace

void add_align_command(CLI::App& app) {
  auto args = std::make_shared<AlignArgs>();
  CLI::App* cmd = app.add_subcommand(
      "align",
      "Check camera/depth alignment per frame (rigid motion, depth scale, RGB offsets, "
      "intrinsics) and flag misaligned frames");
  cmd->add_option("--dataset", args->dataset.dataset, "Dataset reader")
      ->required()
      ->check(CLI::IsMember({"transcg", "cleargrasp"}));
  cmd->add_option("--root", args->dataset.root, "Dataset root folder")->required();
  cmd->add_option("--split", args->dataset.split, "TransCG split: train, test or all")
      ->capture_default_str();
  cmd->add_option("--camera", args->dataset.camera, "TransCG camera: d435, l515 or both")
      ->capture_default_str();
  cmd->add_option("--subset", args->dataset.subsets,
                  "ClearGrasp subset(s), e.g. real-val/d435 (default: every subset present)");
  cmd->add_option("--out", args->out, "Output folder for the alignment report")->required();
  auto& t = args->options.thresholds;
  cmd->add_option("--threshold-rot-deg", t.rot_deg, "Flag rotations above this (degrees)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-trans-mm", t.trans_mm, "Flag translations above this (mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-scale", t.scale, "Flag depth scales with |scale - 1| above this")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-px", t.px, "Flag RGB offsets above this (pixels, x or y)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-overlays", args->max_overlays,
                  "Overlay pictures for at most this many flagged frames")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--on-error", args->on_error, "On an unreadable frame: fail, or skip and count")
      ->capture_default_str()
      ->check(CLI::IsMember({"fail", "skip"}));
  cmd->callback([args] { run_align(*args); });
}

}  // namespace hdc::cli
